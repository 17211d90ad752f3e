"""test_pomegranate.py: augur against Debian's pomegranate 0.14 on the same discrete models: the
reference models and seeded random ones. Log-likelihoods agree to 1e-9, Viterbi paths are
identical, and Baum-Welch from the same start gives the same parameters."""
import numpy as np
import pytest

import augur

pomegranate = pytest.importorskip("pomegranate")


def state_name(index):
    # pomegranate sorts states by name when it bakes a model: zero-padded names keep the order.
    return f"s{index:03d}"


def pomegranate_model(pi, A, B):
    """The same HMM in pomegranate: no explicit end state, so a sequence may end anywhere."""
    pi, A, B = np.asarray(pi), np.asarray(A), np.asarray(B)
    model = pomegranate.HiddenMarkovModel("model")
    states = [pomegranate.State(pomegranate.DiscreteDistribution(
        {symbol: float(B[i, symbol]) for symbol in range(B.shape[1])}), name=state_name(i))
        for i in range(len(pi))]
    model.add_states(states)
    for i, state in enumerate(states):
        if pi[i] > 0:
            model.add_transition(model.start, state, float(pi[i]))
        for j, other in enumerate(states):
            if A[i, j] > 0:
                model.add_transition(state, other, float(A[i, j]))
    model.bake(merge="None")
    return model


def pomegranate_viterbi(model, sequence):
    log_p, path = model.viterbi(list(sequence))
    states = [int(state.name[1:]) for _, state in path if not state.is_silent()]
    return log_p, states


def random_case(seed, states, symbols, count, max_length):
    rng = np.random.default_rng(seed)
    pi = rng.dirichlet(np.ones(states))
    A = rng.dirichlet(np.ones(states), size=states)
    B = rng.dirichlet(np.ones(symbols), size=states)
    sequences = [rng.integers(0, symbols, size=rng.integers(1, max_length + 1))
                 for _ in range(count)]
    return pi, A, B, sequences


def cases(reference_case):
    model = reference_case["model"]
    yield model["pi"], model["A"], model["B"], reference_case["sequences"]
    for seed in (1, 2, 3):
        yield random_case(seed + 100 * len(reference_case["name"]), 3 + seed, 5, 40, 30)


def test_log_likelihoods_agree(reference_case):
    for pi, A, B, sequences in cases(reference_case):
        ours = augur.HMM(pi, A, B).score_many(sequences)
        theirs = pomegranate_model(pi, A, B)
        for log_p, sequence in zip(ours, sequences):
            expected = theirs.log_probability(list(sequence))
            if expected == float("-inf"):
                assert log_p == float("-inf")
            else:
                assert log_p == pytest.approx(expected, abs=1e-9)


def test_viterbi_paths_are_identical(reference_case):
    for pi, A, B, sequences in cases(reference_case):
        ours = augur.HMM(pi, A, B)
        theirs = pomegranate_model(pi, A, B)
        for sequence in sequences:
            log_p, path = ours.viterbi(sequence)
            expected_log_p, expected_path = pomegranate_viterbi(theirs, sequence)
            if expected_log_p == float("-inf"):
                assert log_p == float("-inf")
                continue
            assert log_p == pytest.approx(expected_log_p, abs=1e-9)
            assert path.tolist() == expected_path


def test_posteriors_agree(reference_case):
    for pi, A, B, sequences in cases(reference_case):
        ours = augur.HMM(pi, A, B)
        theirs = pomegranate_model(pi, A, B)
        for sequence in sequences[:10]:
            if ours.score(sequence) == float("-inf"):
                continue
            np.testing.assert_allclose(ours.posteriors(sequence),
                                       theirs.predict_proba(list(sequence)), rtol=0, atol=1e-9)


@pytest.mark.parametrize("iterations", [2, 5])
def test_baum_welch_agrees(reference_case, iterations):
    pi, A, B, sequences = next(iter(cases(reference_case)))
    ours = augur.HMM(pi, A, B).fit(sequences, max_iterations=iterations).model
    theirs = pomegranate_model(pi, A, B)
    # pomegranate 0.14 re-estimates once more than max_iterations says (it checks the count after
    # an iteration), so max_iterations=n-1 runs n iterations.
    theirs.fit([list(s) for s in sequences], algorithm="baum-welch", min_iterations=iterations - 1,
               max_iterations=iterations - 1, stop_threshold=1e-300, verbose=False)
    # The trained pomegranate model's matrices, in our state order.
    transitions = theirs.dense_transition_matrix()
    names = [state.name for state in theirs.states]
    order = [names.index(state_name(i)) for i in range(len(pi))]
    start = names.index(theirs.start.name)
    np.testing.assert_allclose(ours.pi, transitions[start, order], rtol=0, atol=1e-9)
    np.testing.assert_allclose(ours.A, transitions[np.ix_(order, order)], rtol=0, atol=1e-9)
    emissions = np.array([[theirs.states[k].distribution.parameters[0].get(symbol, 0.0)
                           for symbol in range(len(B[0]))] for k in order])
    np.testing.assert_allclose(ours.B, emissions, rtol=0, atol=1e-9)
