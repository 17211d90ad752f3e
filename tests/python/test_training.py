"""test_training.py: Baum-Welch options (pseudocounts, freezing, weights, threads), training from
scratch and model selection, checked against expected counts summed over every state path here,
and the hmmlearn-shaped class's training and sampling."""
import itertools
import math

import numpy as np
import pytest

import augur

PI = np.array([0.6, 0.4])
A = np.array([[0.7, 0.3], [0.4, 0.6]])
B = np.array([[0.5, 0.4, 0.1], [0.1, 0.3, 0.6]])
SEQUENCES = [[0, 1, 2], [2, 2, 1, 0], [1], [0, 0, 2, 1, 1]]


def expected_counts(sequence):
    """γ_1, Σ_t ξ_t and Σ_t γ_t per symbol, by enumerating every state path."""
    start, transitions, emissions = np.zeros(2), np.zeros((2, 2)), np.zeros((2, 3))
    total = 0.0
    for path in itertools.product(range(2), repeat=len(sequence)):
        p = PI[path[0]] * B[path[0], sequence[0]]
        for t in range(1, len(sequence)):
            p *= A[path[t - 1], path[t]] * B[path[t], sequence[t]]
        total += p
        start[path[0]] += p
        for t in range(1, len(sequence)):
            transitions[path[t - 1], path[t]] += p
        for t, state in enumerate(path):
            emissions[state, sequence[t]] += p
    return start / total, transitions / total, emissions / total


def one_iteration(weights, pseudocounts):
    """One Baum-Welch re-estimation as baum_welch.hpp documents it: weighted expected counts plus
    a pseudocount per parameter, each row normalised."""
    start, transitions, emissions = np.zeros(2), np.zeros((2, 2)), np.zeros((2, 3))
    for weight, sequence in zip(weights, SEQUENCES):
        s, a, b = expected_counts(sequence)
        start += weight * s
        transitions += weight * a
        emissions += weight * b
    start += pseudocounts[0]
    transitions += pseudocounts[1]
    emissions += pseudocounts[2]
    return (start / start.sum(), transitions / transitions.sum(axis=1, keepdims=True),
            emissions / emissions.sum(axis=1, keepdims=True))


@pytest.mark.parametrize("weights,pseudocounts", [
    ([1, 1, 1, 1], (0, 0, 0)),
    ([2, 1, 0.5, 1], (0, 0, 0)),
    ([1, 1, 1, 1], (0.5, 0.25, 1.0)),
])
def test_one_iteration_is_the_expected_counts(weights, pseudocounts):
    result = augur.HMM(PI, A, B).fit(SEQUENCES, max_iterations=1, weights=weights,
                                     pi_pseudocount=pseudocounts[0],
                                     A_pseudocount=pseudocounts[1], B_pseudocount=pseudocounts[2])
    pi, a, b = one_iteration(weights, pseudocounts)
    np.testing.assert_allclose(result.model.pi, pi, rtol=0, atol=1e-12)
    np.testing.assert_allclose(result.model.A, a, rtol=0, atol=1e-12)
    np.testing.assert_allclose(result.model.B, b, rtol=0, atol=1e-12)


def test_loglik_history_starts_at_the_initial_models_weighted_score():
    hmm = augur.HMM(PI, A, B)
    weights = [2, 1, 0.5, 1]
    result = hmm.fit(SEQUENCES, max_iterations=3, weights=weights)
    assert result.loglik_history[0] == pytest.approx(
        sum(w * hmm.score(s) for w, s in zip(weights, SEQUENCES)), abs=1e-12)
    assert np.all(np.diff(result.loglik_history) >= -1e-12)  # Baum-Welch never loses


def test_frozen_matrices_keep_their_values():
    result = augur.HMM(PI, A, B).fit(SEQUENCES, max_iterations=4, freeze=["pi", "B"])
    assert np.array_equal(result.model.pi, PI)
    assert np.array_equal(result.model.B, B)
    assert not np.allclose(result.model.A, A)


def test_threads_do_not_change_the_result():
    rng = np.random.default_rng(5)
    sequences = rng.integers(0, 3, size=(200, 12))
    one = augur.HMM(PI, A, B).fit(sequences, max_iterations=5)
    four = augur.HMM(PI, A, B).fit(sequences, max_iterations=5, threads=4)
    assert np.array_equal(one.model.A, four.model.A)
    assert np.array_equal(one.loglik_history, four.loglik_history)


def test_callbacks_see_every_iteration_and_restart():
    seen, restarts = [], []
    result = augur.train(3, SEQUENCES, states=2, restarts=3, seed=4, max_iterations=6,
                         on_iteration=lambda k, loglik: seen.append(k),
                         on_restart=lambda r, loglik: restarts.append((r, loglik)))
    assert len(seen) == 3 * 6
    assert [r for r, _ in restarts] == [0, 1, 2]
    assert result.best_restart == int(np.argmax([loglik for _, loglik in restarts]))
    assert result.restart_logliks == [loglik for _, loglik in restarts]
    assert isinstance(result.model, augur.HMM) and result.model.num_states == 2


def test_selection_by_bic_follows_its_formula():
    sequences = augur.HMM(PI, A, B).sample(100, 20, seed=3)[0]
    selected = augur.select_model(3, sequences, states=range(1, 4), restarts=2, seed=1,
                                  max_iterations=50, tolerance=1e-6)
    observations = sequences.size
    bics = []
    for candidate in selected.candidates:
        assert candidate.bic == pytest.approx(
            -2 * candidate.loglik + candidate.parameters * math.log(observations), abs=1e-9)
        bics.append(candidate.bic)
    assert [c.states for c in selected.candidates] == [1, 2, 3]
    assert selected.best_states == selected.candidates[int(np.argmin(bics))].states
    assert selected.model.num_states == selected.best_states
    heldout = augur.select_model(3, sequences, states=(1, 2), criterion="heldout",
                                 heldout_every=4, max_iterations=20)
    assert heldout.heldout == list(range(3, 100, 4))


def test_categorical_hmm_from_scratch():
    truth = augur.HMM(PI, A, B)
    symbols = truth.sample(50, 30, seed=11)[0]
    X = symbols.reshape(-1, 1)
    lengths = [30] * 50
    model = augur.CategoricalHMM(n_components=2, n_iter=100, tol=1e-4, random_state=3)
    model.fit(X, lengths)
    assert model.n_features == 3
    assert model.monitor_.iter <= 100
    history = model.monitor_.history
    assert history[0] <= history[-1]
    proba = model.predict_proba(X, lengths)
    assert proba.shape == (1500, 2)
    np.testing.assert_allclose(proba.sum(axis=1), 1.0, rtol=0, atol=1e-12)
    score = model.score(X, lengths)
    assert model.bic(X, lengths) == pytest.approx(
        -2 * score + model.to_hmm().free_parameters * math.log(1500), abs=1e-9)
    assert model.aic(X, lengths) == pytest.approx(
        -2 * score + 2 * model.to_hmm().free_parameters, abs=1e-9)
    same = augur.CategoricalHMM(n_components=2, n_iter=100, tol=1e-4, random_state=3)
    assert np.array_equal(same.fit(X, lengths).emissionprob_, model.emissionprob_)
    sampled, sampled_states = model.sample(40, random_state=2)
    assert sampled.shape == (40, 1) and sampled_states.shape == (40,)
    assert sampled.max() < 3


def test_categorical_hmm_params_and_priors():
    X = np.array([0, 1, 2, 2, 1, 0, 0, 1]).reshape(-1, 1)
    model = augur.CategoricalHMM(n_components=2, params="e", init_params="", n_iter=3, tol=0)
    model.startprob_, model.transmat_, model.emissionprob_ = PI.copy(), A.copy(), B.copy()
    model.fit(X)
    assert np.array_equal(model.startprob_, PI) and np.array_equal(model.transmat_, A)
    assert not np.allclose(model.emissionprob_, B)
    with pytest.raises(ValueError):
        augur.CategoricalHMM(n_components=2, transmat_prior=0.5).fit(X)
    # A Dirichlet concentration c is a pseudocount of c - 1.
    prior = augur.CategoricalHMM(n_components=2, emissionprob_prior=3.0, init_params="",
                                 n_iter=1, tol=0)
    prior.startprob_, prior.transmat_, prior.emissionprob_ = PI.copy(), A.copy(), B.copy()
    prior.fit(X)
    direct = augur.HMM(PI, A, B).fit([X[:, 0]], max_iterations=1, B_pseudocount=2.0)
    assert np.array_equal(prior.emissionprob_, np.asarray(direct.model.B))
