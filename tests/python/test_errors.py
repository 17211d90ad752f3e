"""test_errors.py: bad input raises Python exceptions; the core's carry its error id and the JSON
pointer of what is wrong."""
import json
import re

import numpy as np
import pytest

import augur


def test_malformed_model_file_names_id_and_path(data_dir):
    path = str(data_dir / "models" / "invalid" / "negative.json")
    with pytest.raises(augur.Error) as raised:
        augur.load(path)
    error = raised.value
    assert error.id == "augur.model.203"
    assert error.path == error.location == "/hmm/A/0/1"
    assert error.source == path
    assert "is negative" in error.rule
    assert str(error).endswith("[augur.model.203]")
    assert isinstance(error, ValueError)


@pytest.mark.parametrize("name", ["bad_name", "bad_threshold", "missing_hmm", "unknown_key",
                                  "unknown_encoder", "wrong_format", "nan_string"])
def test_every_invalid_file_raises_with_an_id(data_dir, name):
    with pytest.raises(augur.Error) as raised:
        augur.load(str(data_dir / "models" / "invalid" / f"{name}.json"))
    assert raised.value.id.startswith("augur.")


def test_text_that_is_not_json(tmp_path):
    path = tmp_path / "broken.json"
    path.write_text('{"broken')
    with pytest.raises(augur.Error) as raised:
        augur.load(str(path))
    assert raised.value.id.startswith("augur.json.")


def test_a_row_that_does_not_sum_to_one():
    with pytest.raises(augur.Error) as raised:
        augur.HMM([0.5, 0.5], [[0.9, 0.1], [0.5, 0.7]], [[1.0], [1.0]])
    assert raised.value.path == "/A/1"
    assert raised.value.id == "augur.model.204"


def test_dicts_are_validated_like_files():
    with pytest.raises(augur.Error) as raised:
        augur.HMM.from_dict({"pi": [1.0], "A": [[1.0]], "B": [[1.0]], "extra": 1})
    assert raised.value.path == "/extra"
    with pytest.raises(augur.Error) as raised:
        augur.BehaviorModel("bad name!", augur.HMM([1.0], [[1.0]], [[1.0]]),
                            {"name": "external", "channel": "c", "alphabet_size": 1}, 2.0, 0.5)
    assert raised.value.path == "/name"


def test_symbols_outside_the_alphabet_and_of_the_wrong_type():
    hmm = augur.HMM([1.0], [[1.0]], [[0.5, 0.5]])
    with pytest.raises(IndexError):
        hmm.score([0, 2])
    with pytest.raises(IndexError):
        hmm.score([-1])
    with pytest.raises(TypeError):
        hmm.score(np.array([0.0, 1.0]))
    with pytest.raises(ValueError):
        hmm.score(np.array([[0, 1]]))
    with pytest.raises(ValueError):
        hmm.score(np.array([2**40], dtype=np.int64))
    with pytest.raises(ValueError):
        hmm.score_many(np.array([0, 1]))  # one sequence where many are expected
    with pytest.raises(ValueError):
        hmm.score_many([0, 1, 1], lengths=[2, 2])



def test_a_batch_symbol_outside_the_alphabet_names_its_sequence_in_every_layout():
    hmm = augur.HMM([1.0], [[1.0]], [[0.5, 0.5]])
    message = "sequence 1, position 1: symbol 3 is out of range, expected 0..1 (M = 2)"
    rows = np.array([[0, 1], [1, 3]], dtype=np.intc)
    for sequences, lengths in [(rows, None), (rows.astype(np.int64), None),
                               (rows.reshape(-1), [2, 2]), ([[0, 1], [1, 3]], None)]:
        with pytest.raises(IndexError, match=re.escape(message)):
            hmm.score_many(sequences, lengths, threads=2)
    with pytest.raises(IndexError, match=re.escape("sequence 0, position 0: symbol -1")):
        hmm.score_many(np.array([[-1]], dtype=np.intc))
    with pytest.raises(ValueError):
        hmm.score_many(np.array([[2**40]], dtype=np.int64))


def test_bad_training_options_carry_the_cores_id():
    hmm = augur.HMM([1.0], [[1.0]], [[0.5, 0.5]])
    with pytest.raises(augur.Error) as raised:
        hmm.fit([[0, 1]], max_iterations=-1)
    assert raised.value.id == "augur.train.302"
    with pytest.raises(augur.Error):
        hmm.fit([[0, 1]], weights=[1.0, 2.0])  # two weights, one sequence
    with pytest.raises(TypeError):
        hmm.fit([[0, 1]], iterations=3)
    with pytest.raises(ValueError):
        hmm.fit([[0, 1]], freeze=["C"])


def test_a_python_callback_error_propagates():
    hmm = augur.HMM([0.5, 0.5], [[0.5, 0.5], [0.5, 0.5]], [[0.4, 0.6], [0.7, 0.3]])

    def stop(iteration, loglik):
        raise KeyError("stop")

    with pytest.raises(KeyError):
        hmm.fit([[0, 1, 1]], max_iterations=3, on_iteration=stop)


def test_json_without_nan():
    with pytest.raises(ValueError):
        augur.Encoder({"name": "heading_change", "min_speed": float("nan")})
    spec = json.loads('{"name": "heading_change", "bin_width_deg": 7}')
    with pytest.raises(augur.Error) as raised:
        augur.Encoder(spec)
    assert raised.value.path == "/encoder/bin_width_deg"
