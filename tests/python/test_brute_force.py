"""test_brute_force.py: augur.HMM on a small model against sums and maxima over every state path
(and, for the normaliser, over every observation sequence), written out here in plain NumPy."""
import itertools
import math

import numpy as np
import pytest

import augur

PI = np.array([0.5, 0.3, 0.2])
A = np.array([[0.6, 0.3, 0.1], [0.2, 0.5, 0.3], [0.25, 0.25, 0.5]])
B = np.array([[0.7, 0.2, 0.1], [0.1, 0.6, 0.3], [0.2, 0.25, 0.55]])
SEQUENCES = [[0], [2, 1], [0, 0, 2, 1], [1, 2, 2, 0, 1], [2, 2, 2, 2, 2, 0]]


def path_probability(path, symbols):
    p = PI[path[0]] * B[path[0], symbols[0]]
    for t in range(1, len(symbols)):
        p *= A[path[t - 1], path[t]] * B[path[t], symbols[t]]
    return p


def every_path(length):
    return itertools.product(range(len(PI)), repeat=length)


def sequence_probability(symbols):
    return sum(path_probability(path, symbols) for path in every_path(len(symbols)))


@pytest.fixture
def hmm():
    return augur.HMM(PI, A, B)


@pytest.mark.parametrize("symbols", SEQUENCES)
def test_score_is_the_sum_over_paths(hmm, symbols):
    assert hmm.score(symbols) == pytest.approx(math.log(sequence_probability(symbols)), abs=1e-12)


@pytest.mark.parametrize("symbols", SEQUENCES)
def test_viterbi_is_the_best_path(hmm, symbols):
    best = max(every_path(len(symbols)), key=lambda path: path_probability(path, symbols))
    log_p, path = hmm.viterbi(symbols)
    assert tuple(path.tolist()) == best
    assert log_p == pytest.approx(math.log(path_probability(best, symbols)), abs=1e-12)


@pytest.mark.parametrize("symbols", SEQUENCES)
def test_posteriors_are_path_marginals(hmm, symbols):
    total = sequence_probability(symbols)
    expected = np.zeros((len(symbols), len(PI)))
    for path in every_path(len(symbols)):
        p = path_probability(path, symbols)
        for t, state in enumerate(path):
            expected[t, state] += p / total
    np.testing.assert_allclose(hmm.posteriors(symbols), expected, rtol=0, atol=1e-12)
    log_p, gamma = hmm.score_samples(symbols)
    assert log_p == pytest.approx(math.log(total), abs=1e-12)
    np.testing.assert_allclose(gamma, expected, rtol=0, atol=1e-12)
    top_two = np.sort(expected, axis=1)[:, -2:]
    assert np.all(top_two[:, 1] - top_two[:, 0] > 1e-9)  # no ties, which rounding would decide
    assert hmm.posterior_decode(symbols).tolist() == expected.argmax(axis=1).tolist()


@pytest.mark.parametrize("symbols", SEQUENCES)
def test_prediction_is_a_ratio_of_sequence_probabilities(hmm, symbols):
    predicted = hmm.predict(symbols, steps=2)
    assert predicted.shape == (2, 3)
    base = sequence_probability(symbols)
    for k in (1, 2):
        for o in range(3):
            # P(O_{t+k} = o | O_1..t) = Σ over the k-1 symbols between of P(O, ..., o) / P(O).
            joint = sum(sequence_probability(symbols + list(middle) + [o])
                        for middle in itertools.product(range(3), repeat=k - 1))
            assert predicted[k - 1, o] == pytest.approx(joint / base, abs=1e-12)


def test_normalizer_is_the_best_sequence(hmm):
    bounds = augur.normalizer(hmm, 4)
    for t, bound in enumerate(bounds, start=1):
        best = max(sequence_probability(list(symbols))
                   for symbols in itertools.product(range(3), repeat=t))
        assert bound.exact
        assert bound.log_lower == pytest.approx(math.log(best), abs=1e-12)
        assert bound.log_upper == pytest.approx(math.log(best), abs=1e-12)


def test_nonexclusive_likelihood_is_the_papers_ratio(hmm):
    model = augur.BehaviorModel("brute", hmm, {"name": "external", "channel": "test",
                                               "alphabet_size": 3}, expected_length=3.0,
                                threshold=0.5)
    for symbols in SEQUENCES:
        t = len(symbols)
        best = max(sequence_probability(list(other))
                   for other in itertools.product(range(3), repeat=min(t, 6)))
        value, exact = augur.nonexclusive_likelihood(model, symbols)
        assert exact
        expected = sequence_probability(symbols) / best * min(t, 3.0) / 3.0
        assert value == pytest.approx(expected, abs=1e-12)
    # The recogniser reports the same L after each symbol, and the exclusive posterior of two
    # models is a ratio of their sequence probabilities.
    other = augur.BehaviorModel("uniform", augur.HMM([1.0], [[1.0]], [[1 / 3, 1 / 3, 1 / 3]]),
                                model.encoder, expected_length=3.0, threshold=0.5)
    recognizer = augur.Recognizer([model, other])
    symbols = SEQUENCES[3]
    run = recognizer.run(symbols)
    for t in range(1, len(symbols) + 1):
        p = sequence_probability(symbols[:t])
        q = (1 / 3) ** t
        assert run["posterior"][t - 1, 0] == pytest.approx(p / (p + q), abs=1e-12)
        assert run["likelihood"][t - 1, 0] == pytest.approx(
            augur.nonexclusive_likelihood(model, symbols[:t])[0], abs=1e-15)
        assert run["fraction"][t - 1, 0] == pytest.approx(t / 3.0, abs=1e-15)
        assert run["most_likely"][t - 1] == (0 if p > q else 1)
    assert recognizer.length == len(symbols)
    assert recognizer.model_names == ["brute", "uniform"]


def test_sampling_is_seeded_and_follows_the_model(hmm):
    symbols, states = hmm.sample(20000, 2, seed=7)
    again, _ = hmm.sample(20000, 2, seed=7)
    assert np.array_equal(symbols, again)
    assert symbols.shape == states.shape == (20000, 2)
    # First states follow π, second states π A, first symbols π B (4 sigma of binomial noise).
    for observed, expected in ((np.bincount(states[:, 0], minlength=3), PI),
                               (np.bincount(states[:, 1], minlength=3), PI @ A),
                               (np.bincount(symbols[:, 0], minlength=3), PI @ B)):
        frequency = observed / 20000
        assert np.all(np.abs(frequency - expected) < 4 * np.sqrt(expected * (1 - expected) / 20000))


def test_free_parameters_count_positive_entries(hmm):
    assert hmm.free_parameters == 2 + 3 * 2 + 3 * 2
