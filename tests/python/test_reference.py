"""test_reference.py: augur.HMM against the reference vectors of tests/data/hmm (GHMM, pomegranate
and numpy agree on them): log-likelihoods, Viterbi paths, Baum-Welch after n iterations, and
the bare-HMM file codec. The hmmlearn-shaped class is checked against the same numbers."""
import numpy as np
import pytest

import augur
from conftest import neg_inf_for_null


def test_load_gives_the_file_parameters(reference_case):
    hmm = augur.load(reference_case["model_path"])
    assert isinstance(hmm, augur.HMM)
    model = reference_case["model"]
    np.testing.assert_allclose(hmm.pi, model["pi"], rtol=0, atol=1e-15)
    np.testing.assert_allclose(hmm.A, model["A"], rtol=0, atol=1e-15)
    np.testing.assert_allclose(hmm.B, model["B"], rtol=0, atol=1e-15)
    assert hmm.num_states == len(model["pi"])
    assert hmm.num_symbols == len(model["B"][0])
    assert not hmm.A.flags.writeable  # a view of the immutable model


def test_log_likelihoods_match(reference_case):
    hmm = augur.load(reference_case["model_path"])
    expected = neg_inf_for_null(reference_case["expected"]["loglik"])
    for sequence, log_p in zip(reference_case["sequences"], expected):
        assert hmm.score(np.array(sequence, dtype=np.int64)) == pytest.approx(log_p, abs=1e-9)
    batch = hmm.score_many([np.array(s, dtype=np.int32) for s in reference_case["sequences"]])
    np.testing.assert_allclose(batch, expected, rtol=0, atol=1e-9)


def test_batch_forms_and_threads_agree_bit_for_bit(reference_case):
    hmm = augur.load(reference_case["model_path"])
    sequences = reference_case["sequences"]
    one_by_one = np.array([hmm.score(s) for s in sequences])
    X = np.concatenate([np.array(s, dtype=np.uint8) for s in sequences])
    lengths = [len(s) for s in sequences]
    assert np.array_equal(hmm.score_many(sequences), one_by_one)
    assert np.array_equal(hmm.score_many(X, lengths), one_by_one)
    assert np.array_equal(hmm.score_many(X.reshape(-1, 1), lengths, threads=3), one_by_one)


def test_every_batch_layout_scores_as_score_does_and_int32_is_read_in_place():
    hmm = augur.random_hmm(5, 7, seed=3)
    rows = hmm.sample(40, 25, seed=4)[0]  # 2-D int32 (np.intc), C-contiguous
    one_by_one = np.array([hmm.score(row) for row in rows])
    lengths = [25] * 40
    X = rows.reshape(-1)
    in_place = [(rows, None), (X, lengths), (X.reshape(-1, 1), lengths),
                (X, np.array(lengths, dtype=np.int32))]
    copied = [(rows.astype(np.int64), None), (np.asfortranarray(rows), None),
              (np.repeat(rows, 2, axis=1)[:, ::2], None), (X.astype(np.uint8), lengths),
              (np.repeat(X, 2)[::2], lengths), (list(rows), None), (rows.tolist(), None),
              (np.frombuffer(b"\0" + X.tobytes(), dtype=np.intc, offset=1), lengths)]
    for sequences, given_lengths in in_place + copied:
        expected_view = any(sequences is form for form, _ in in_place)
        assert augur._augur._batch_is_view(sequences, given_lengths) == expected_view
        for threads in (1, 3):
            assert np.array_equal(hmm.score_many(sequences, given_lengths, threads), one_by_one)
    # Sequences of other lengths, empty ones among them, in place and from a list.
    sequences = [row[:k % 9] for k, row in enumerate(rows)]
    expected = np.array([hmm.score(s) for s in sequences])
    concatenated = np.concatenate(sequences)
    assert augur._augur._batch_is_view(concatenated, [len(s) for s in sequences])
    assert np.array_equal(hmm.score_many(concatenated, [len(s) for s in sequences]), expected)
    assert np.array_equal(hmm.score_many(sequences), expected)
    assert expected[0] == 0.0
    # Empty batches.
    assert hmm.score_many(np.zeros((0, 5), dtype=np.intc)).shape == (0,)
    assert hmm.score_many([]).shape == (0,)
    assert hmm.score_many(np.zeros(0, dtype=np.intc), []).shape == (0,)


def test_viterbi_matches(reference_case):
    hmm = augur.load(reference_case["model_path"])
    for sequence, expected in zip(reference_case["sequences"],
                                  reference_case["expected"]["viterbi"]):
        log_p, path = hmm.viterbi(sequence)
        if expected["logp"] is None:
            assert log_p == float("-inf") and len(path) == 0
        else:
            assert log_p == pytest.approx(expected["logp"], abs=1e-9)
            assert path.tolist() == expected["path"]


def test_baum_welch_matches_each_iteration_count(reference_case):
    initial = augur.load(reference_case["model_path"])
    for iterations, expected in reference_case["expected"]["bw"].items():
        result = initial.fit(reference_case["sequences"], max_iterations=int(iterations))
        assert result.iterations == int(iterations)
        np.testing.assert_allclose(result.model.pi, expected["pi"], rtol=0, atol=1e-9)
        np.testing.assert_allclose(result.model.A, expected["A"], rtol=0, atol=1e-9)
        np.testing.assert_allclose(result.model.B, expected["B"], rtol=0, atol=1e-9)
        np.testing.assert_allclose(result.loglik_history,
                                   neg_inf_for_null(expected["loglik_history"]), rtol=0, atol=1e-9)
        # baum_welch() is the same call.
        again = augur.baum_welch(initial, reference_case["sequences"],
                                 max_iterations=int(iterations))
        assert np.array_equal(again.model.B, result.model.B)


def test_hmmlearn_shape_matches_the_reference(reference_case):
    sequences = reference_case["sequences"]
    X = np.concatenate([np.array(s, dtype=np.int64) for s in sequences]).reshape(-1, 1)
    lengths = [len(s) for s in sequences]
    model = reference_case["model"]
    hmm = augur.CategoricalHMM(n_components=len(model["pi"]), init_params="", n_iter=5, tol=0)
    hmm.startprob_ = np.array(model["pi"])
    hmm.transmat_ = np.array(model["A"])
    hmm.emissionprob_ = np.array(model["B"])
    expected_logliks = neg_inf_for_null(reference_case["expected"]["loglik"])
    assert hmm.score(X, lengths) == pytest.approx(sum(expected_logliks), abs=1e-9)
    viterbi = reference_case["expected"]["viterbi"]
    if all(v["logp"] is not None for v in viterbi):
        logprob, states = hmm.decode(X, lengths)
        assert logprob == pytest.approx(sum(v["logp"] for v in viterbi), abs=1e-9)
        assert states.tolist() == [state for v in viterbi for state in v["path"]]
        assert hmm.predict(X, lengths).tolist() == states.tolist()
    if "5" in reference_case["expected"]["bw"]:
        expected = reference_case["expected"]["bw"]["5"]
        hmm.fit(X, lengths)
        np.testing.assert_allclose(hmm.startprob_, expected["pi"], rtol=0, atol=1e-9)
        np.testing.assert_allclose(hmm.transmat_, expected["A"], rtol=0, atol=1e-9)
        np.testing.assert_allclose(hmm.emissionprob_, expected["B"], rtol=0, atol=1e-9)
        assert hmm.monitor_.iter == 5


def test_dicts_and_files_round_trip(reference_case, tmp_path):
    hmm = augur.load(reference_case["model_path"])
    as_dict = hmm.to_dict()
    assert set(as_dict) == {"pi", "A", "B"}
    again = augur.HMM.from_dict(as_dict)
    assert np.array_equal(again.A, hmm.A) and np.array_equal(again.B, hmm.B)
    path = tmp_path / "model.json"
    hmm.save(str(path))
    reloaded = augur.load(str(path))
    assert np.array_equal(reloaded.pi, hmm.pi) and np.array_equal(reloaded.B, hmm.B)
    built = augur.HMM(reference_case["model"]["pi"], reference_case["model"]["A"],
                      reference_case["model"]["B"])
    assert np.array_equal(built.A, hmm.A)
