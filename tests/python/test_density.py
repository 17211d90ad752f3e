"""test_density.py: augur's density models (HMMs over feature vectors) from Python: augur.load of
density files, and every algorithm checked against the reference cases of tests/data/density
(pomegranate 0.14 and numpy agree on them), brute force over state paths in numpy, and the C++
core behind the `augur` CLI (sampling, scoring, training: the same numbers, bit for bit)."""
import itertools
import json
import math
import os
import pathlib
import subprocess

import numpy as np
import pytest

import augur
from conftest import DATA_DIR, SOURCE_DIR, neg_inf_for_null, read_json

DENSITY_CASES = sorted(p.stem for p in (DATA_DIR / "density").glob("*.json"))
SHIPPED = SOURCE_DIR / "plugins" / "models" / "track_features"
CLI = os.environ.get("AUGUR_CLI", str(SOURCE_DIR / "build" / "release" / "clients" / "augur"))


@pytest.fixture(params=DENSITY_CASES)
def density_case(request, tmp_path):
    """One case of tests/data/density: its model written as a bare file, sequences, expected."""
    case = read_json(DATA_DIR / "density" / f"{request.param}.json")
    path = tmp_path / f"{request.param}.json"
    path.write_text(json.dumps(case["model"]))
    case["path"] = str(path)
    case["name"] = request.param
    return case


def cli(*args):
    if not os.access(CLI, os.X_OK):
        pytest.skip(f"augur CLI not built ({CLI})")
    return subprocess.run([CLI, *map(str, args)], capture_output=True, text=True, check=True).stdout


def log_gaussian_mixture(weights, means, variances, o):
    """log b(o) of one state, written out: log Σ_k w_k Π_d N(o_d; μ_kd, σ²_kd)."""
    terms = [math.log(w) - 0.5 * np.sum(np.log(2 * np.pi * v) + (o - m) ** 2 / v)
             if w > 0 else -math.inf for w, m, v in zip(weights, means, variances)]
    return np.logaddexp.reduce(terms)


def brute_force(hmm, features):
    """(log p(O), Viterbi path, log p(O, path), posteriors) over every state path."""
    n, length = hmm.num_states, len(features)
    log_b = np.array([[log_gaussian_mixture(hmm.weights[j], hmm.means[j], hmm.variances[j], o)
                       for j in range(n)] for o in features])
    with np.errstate(divide="ignore"):
        log_pi, log_a = np.log(hmm.pi), np.log(hmm.A)
    paths = list(itertools.product(range(n), repeat=length))
    scores = np.array([log_pi[q[0]] + log_b[0, q[0]] +
                       sum(log_a[q[t - 1], q[t]] + log_b[t, q[t]] for t in range(1, length))
                       for q in paths])
    total = np.logaddexp.reduce(scores)
    gamma = np.zeros((length, n))
    for q, score in zip(paths, scores):
        for t, state in enumerate(q):
            gamma[t, state] += math.exp(score - total)
    best = int(np.argmax(scores))
    return total, list(paths[best]), scores[best], gamma


def test_load_reads_a_bare_density_hmm_with_the_files_parameters(density_case):
    hmm = augur.load(density_case["path"])
    assert isinstance(hmm, augur.DensityHMM)
    model = density_case["model"]
    np.testing.assert_allclose(hmm.pi, model["pi"], rtol=0, atol=1e-15)
    np.testing.assert_allclose(hmm.A, model["A"], rtol=0, atol=1e-15)
    for j, state in enumerate(model["emissions"]):
        np.testing.assert_allclose(hmm.weights[j], state["weights"], rtol=0, atol=1e-15)
        np.testing.assert_array_equal(hmm.means[j], state["means"])
        np.testing.assert_array_equal(hmm.variances[j], state["variances"])
    assert (hmm.num_states, hmm.num_components, hmm.num_dimensions) == (
        len(model["pi"]), len(model["emissions"][0]["weights"]),
        len(model["emissions"][0]["means"][0]))
    assert not hmm.A.flags.writeable and not hmm.means.flags.writeable
    assert augur.loads(json.dumps(model)).score(density_case["sequences"][0]) == hmm.score(
        density_case["sequences"][0])


def test_log_likelihoods_viterbi_and_posteriors_match_the_reference(density_case):
    hmm = augur.load(density_case["path"])
    expected = density_case["expected"]
    for s, sequence in enumerate(density_case["sequences"]):
        features = np.array(sequence)
        assert hmm.score(features) == pytest.approx(expected["loglik"][s], rel=1e-10)
        log_p, path = hmm.viterbi(features)
        assert list(path) == expected["viterbi"][s]["path"]
        assert log_p == pytest.approx(expected["viterbi"][s]["logp"], rel=1e-10)
        np.testing.assert_allclose(hmm.posteriors(features), expected["posteriors"][s],
                                   rtol=0, atol=1e-9)
    scores = hmm.score_many([np.array(s) for s in density_case["sequences"]], threads=2)
    np.testing.assert_allclose(scores, expected["loglik"], rtol=1e-10)


def test_algorithms_match_brute_force_over_state_paths():
    hmm = augur.loads(json.dumps(read_json(DATA_DIR / "density" / "mix_n2_k2_d2.json")["model"]))
    features, _ = hmm.sample(6, 5, seed=11)
    features[2, 1] += 40.0  # an outlier: some states' densities e^-700 below the best one's
    for sequence in features:
        total, path, path_log_p, gamma = brute_force(hmm, sequence)
        assert hmm.score(sequence) == pytest.approx(total, rel=1e-12)
        log_p, best = hmm.viterbi(sequence)
        assert list(best) == path
        assert log_p == pytest.approx(path_log_p, rel=1e-12)
        np.testing.assert_allclose(hmm.posteriors(sequence), gamma, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(hmm.posterior_decode(sequence), np.argmax(gamma, axis=1))
        np.testing.assert_allclose(hmm.log_densities(sequence)[0],
                                   [log_gaussian_mixture(hmm.weights[j], hmm.means[j],
                                                         hmm.variances[j], sequence[0])
                                    for j in range(hmm.num_states)], rtol=1e-13)


def test_a_density_behavior_model_loads_with_its_file():
    path = SHIPPED / "rectangle.json"
    model = augur.load(str(path))
    document = read_json(path)
    assert isinstance(model, augur.DensityBehaviorModel)
    assert model.name == "rectangle"
    assert model.encoder["name"] == "track_features"
    assert model.encoder["features"] == document["encoder"]["features"]
    assert model.expected_length == document["expected_length"]
    assert [b.log_upper for b in model.normalizer] == [
        b["log_upper"] for b in document["normalizer"]]
    assert model.to_dict()["hmm"]["emissions"][0]["means"] == document["hmm"]["emissions"][0][
        "means"]
    assert isinstance(model.hmm, augur.DensityHMM)
    features, _ = model.sample(1, 4, seed=3)
    assert model.score(features[0]) == model.hmm.score(features[0])


def test_save_and_load_round_trip_and_bad_files_name_the_cell(tmp_path):
    model = augur.load(str(SHIPPED / "triangle.json"))
    model.save(str(tmp_path / "copy.json"))
    copy = augur.load(str(tmp_path / "copy.json"))
    features, _ = model.sample(3, 6, seed=5)
    assert np.array_equal(copy.score_many(features), model.score_many(features))
    document = model.to_dict()
    document["hmm"]["emissions"][1]["variances"][0][1] = 0.0
    with pytest.raises(augur.Error) as error:
        augur.DensityBehaviorModel.from_dict(document, "bad.json")
    assert error.value.id == "augur.model.205"
    assert error.value.location == "/hmm/emissions/1/variances/0/1"
    with pytest.raises(augur.Error) as error:
        augur.DensityHMM([1.0], [[1.0]], [[0.5]], [[[0.0]]], [[[1.0]]])
    assert error.value.id == "augur.model.204"


def test_every_batch_form_and_the_filter_give_the_same_bits():
    model = augur.load(str(SHIPPED / "rectangle.json"))
    features, _ = model.sample(12, 7, seed=9)
    features[3, 2, 0] += 500.0  # into log-space steps
    one_by_one = np.array([model.score(f) for f in features])
    lengths = [7] * 12
    assert np.array_equal(model.score_many(features), one_by_one)
    assert np.array_equal(model.score_many(list(features), threads=3), one_by_one)
    assert np.array_equal(model.score_many(features.reshape(-1, 2), lengths), one_by_one)
    for sequence in features:
        log_p, states = model.filter(sequence)
        assert np.array_equal(log_p, [model.score(sequence[:t + 1]) for t in range(7)])
        online = augur.DensityForwardFilter(model)
        for t, vector in enumerate(sequence):
            assert online.observe(vector) == log_p[t]
            assert np.array_equal(online.state_probabilities, states[t])
        # The filtered distribution at the end is the posterior of the last step.
        np.testing.assert_allclose(states[-1], model.posteriors(sequence)[-1], rtol=0, atol=1e-12)


def test_bad_feature_vectors_are_refused():
    model = augur.load(str(SHIPPED / "rectangle.json"))
    with pytest.raises(ValueError, match="step 1, feature 1 is NaN"):
        model.score(np.array([[90.0, 0.0], [90.0, np.nan]]))
    with pytest.raises(ValueError, match="3 features, expected 2"):
        model.score(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="dimensions"):
        model.score(np.zeros(4))
    with pytest.raises(TypeError):
        model.score(np.array([["a", "b"]]))
    with pytest.raises(ValueError, match="lengths"):
        model.score_many(np.zeros((5, 2)), [2, 2])
    online = augur.DensityForwardFilter(model)
    with pytest.raises(ValueError):
        online.observe(np.array([np.inf, 0.0]))
    assert online.length == 0
    assert model.score(np.zeros((0, 2))) == 0.0


def test_prediction_is_the_filtered_state_pushed_through_a():
    model = augur.load(str(SHIPPED / "triangle.json"))
    features, _ = model.sample(1, 3, seed=2)
    _, states = model.filter(features[0])
    prediction = model.predict(features[0], steps=2)
    hmm = model.hmm
    state_mean = np.einsum("jk,jkd->jd", hmm.weights, hmm.means)
    state_second = np.einsum("jk,jkd->jd", hmm.weights, hmm.variances + hmm.means ** 2)
    expected = states[-1]
    for k in range(2):
        expected = expected @ hmm.A
        np.testing.assert_allclose(prediction["states"][k], expected, rtol=0, atol=1e-12)
        mean = expected @ state_mean
        np.testing.assert_allclose(prediction["mean"][k], mean, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(prediction["variance"][k], expected @ state_second - mean ** 2,
                                   rtol=1e-9, atol=1e-9)


def test_nonexclusive_likelihood_uses_the_normaliser_and_its_growth_past_the_table():
    model = augur.load(str(SHIPPED / "triangle.json"))
    hmm = model.hmm
    growth = max(math.log(sum(w * math.exp(-0.5 * np.sum(np.log(2 * np.pi * v)))
                              for w, v in zip(hmm.weights[j], hmm.variances[j])))
                 for j in range(hmm.num_states))
    table = model.normalizer
    features, _ = model.sample(1, len(table) + 3, seed=4)
    for t in (1, len(table), len(table) + 3):
        prefix = features[0][:t]
        log_upper = table[min(t, len(table)) - 1].log_upper + max(0, t - len(table)) * growth
        expected = math.exp(model.score(prefix) - log_upper) * min(t, model.expected_length) / \
            model.expected_length
        value, exact = augur.nonexclusive_likelihood(model, prefix)
        assert value == pytest.approx(min(expected, 1.0), rel=1e-12)
        assert exact == (table[t - 1].exact if t <= len(table) else False)


def test_normalizer_bounds_every_sequence_of_its_length():
    hmm = augur.loads(json.dumps(read_json(DATA_DIR / "density" / "gauss_n2_d1.json")["model"]))
    bounds = augur.normalizer(hmm, 3)
    assert len(bounds) == 3
    features, _ = hmm.sample(200, 3, seed=8)
    for t in range(1, 4):
        assert max(hmm.score(f[:t]) for f in features) <= bounds[t - 1].log_upper
        assert bounds[t - 1].log_lower <= bounds[t - 1].log_upper


def test_sampling_and_scoring_are_the_cores_bit_for_bit(tmp_path):
    path = SHIPPED / "rectangle.json"
    model = augur.load(str(path))
    features, states = model.sample(3, 5, seed=7)
    assert states.shape == (3, 5) and features.shape == (3, 5, 2)
    from_cli = np.array(json.loads(cli("sample", path, "--count", 3, "--length", 5, "--seed", 7)))
    assert np.array_equal(features, from_cli)
    (tmp_path / "features.json").write_text(json.dumps(features.tolist()))
    scored = json.loads(cli("score", path, tmp_path / "features.json"))["loglik"]
    assert np.array_equal(model.score_many(features), neg_inf_for_null(scored))


def test_baum_welch_never_loses_and_freezes_what_it_is_told():
    hmm = augur.loads(json.dumps(read_json(DATA_DIR / "density" / "mix_n2_k2_d2.json")["model"]))
    data, _ = hmm.sample(30, 12, seed=1)
    seen = []
    result = hmm.fit(data, max_iterations=8, on_iteration=lambda k, loglik: seen.append(loglik))
    assert result.iterations == 8 and len(result.loglik_history) == 9
    assert np.all(np.diff(result.loglik_history) >= -1e-9)
    assert seen == list(result.loglik_history[:8])
    assert result.loglik_history[0] == pytest.approx(np.sum(hmm.score_many(data)), rel=1e-12)
    assert result.loglik_history[-1] == pytest.approx(np.sum(result.model.score_many(data)),
                                                      rel=1e-12)
    frozen = augur.density_baum_welch(hmm, data, max_iterations=3, freeze=["emissions"],
                                      variance_floor={"absolute": 1e-6, "relative": 0.0})
    assert np.array_equal(frozen.model.means, hmm.means)
    assert not np.array_equal(frozen.model.A, hmm.A)
    with pytest.raises(ValueError):
        hmm.fit(data, freeze="B")
    with pytest.raises(TypeError):
        hmm.fit(data, B_pseudocount=1.0)
    with pytest.raises(augur.Error) as error:
        hmm.fit(data, max_iterations=-1)
    assert error.value.id == "augur.train.302"


def test_training_from_scratch_is_the_clis(tmp_path):
    hmm = augur.loads(json.dumps(read_json(DATA_DIR / "density" / "gauss_n3_d2.json")["model"]))
    data, _ = hmm.sample(40, 10, seed=3)
    trained = augur.train_density(data, states=3, components=2, restarts=2, seed=5,
                                  max_iterations=30, tolerance=1e-7)
    assert len(trained.restart_logliks) == 2
    assert trained.best.loglik_history[-1] == max(trained.restart_logliks)
    (tmp_path / "data.json").write_text(json.dumps(data.tolist()))
    cli("train", "--states", 3, "--components", 2, "--restarts", 2, "--seed", 5,
        "--max-iterations", 30, "--tolerance", 1e-7, tmp_path / "data.json",
        "-o", tmp_path / "out.json")
    from_cli = augur.load(str(tmp_path / "out.json"))
    assert np.array_equal(trained.model.A, from_cli.A)
    assert np.array_equal(trained.model.means, from_cli.means)
    assert np.array_equal(trained.model.variances, from_cli.variances)
    selected = augur.select_density_model(data, states=(2, 3), components=(1, 2), seed=5,
                                          max_iterations=20)
    assert [(c.states, c.components) for c in selected.candidates] == [(2, 1), (2, 2), (3, 1),
                                                                         (3, 2)]
    best = min(selected.candidates, key=lambda c: c.bic)
    assert (selected.best_states, selected.best_components) == (best.states, best.components)
    for candidate in selected.candidates:
        assert candidate.bic == pytest.approx(
            -2 * candidate.loglik + candidate.parameters * math.log(400), rel=1e-12)


def test_a_density_behavior_model_is_built_and_validated_like_a_file():
    hmm = augur.load(str(SHIPPED / "triangle.json")).hmm
    encoder = {"name": "track_features", "features": ["turn_deg", "log_leg_ratio"]}
    model = augur.DensityBehaviorModel("tri", hmm, encoder, expected_length=3.0, threshold=0.4)
    assert model.normalizer == [] and model.free_parameters == hmm.free_parameters
    assert len(model.with_normalizer().normalizer) == 6
    with pytest.raises(augur.Error) as error:
        augur.DensityBehaviorModel("tri", hmm, {"name": "track_features",
                                                "features": ["turn_deg"]}, 3.0, 0.4)
    assert error.value.id == "augur.model.303"
