#!/usr/bin/python3
"""Writes the reference results for density HMMs (tests/data/density/*.json).

Each case is scored by pomegranate 0.14 (Debian's python3-pomegranate) and by an independent
numpy implementation of the log-space forward, backward and Viterbi recursions written here; the
script stops unless both agree (log-likelihoods to 1e-11 relative, the same Viterbi paths), so
the files hold numbers two implementations agree on. Run it from anywhere:

    /usr/bin/python3 tests/data/density/generate.py
"""
import json
import math
import os

import numpy as np
from pomegranate import (GeneralMixtureModel, HiddenMarkovModel,
                         IndependentComponentsDistribution, NormalDistribution)

HERE = os.path.dirname(os.path.abspath(__file__))

# (name, N states, K components, D features, number of sequences, seed)
CASES = [
    ("gauss_n2_d1", 2, 1, 1, 12, 1),
    ("gauss_n3_d2", 3, 1, 2, 12, 2),
    ("gauss_n8_d3", 8, 1, 3, 10, 3),
    ("mix_n2_k2_d2", 2, 2, 2, 12, 4),
    ("mix_n4_k3_d3", 4, 3, 3, 10, 5),
    ("sparse_n5_k2_d2", 5, 2, 2, 10, 6),
]


def random_model(n, k, d, rng, sparse):
    def row(size):
        values = rng.uniform(0.05, 1.05, size)
        return values / values.sum()
    pi = row(n)
    A = np.array([row(n) for _ in range(n)])
    if sparse:  # a left-right chain with skips: structural zeros below the diagonal
        A = np.triu(A)
        A /= A.sum(axis=1, keepdims=True)
        pi = np.zeros(n)
        pi[0] = 1.0
    emissions = []
    for _ in range(n):
        emissions.append({
            "weights": row(k).tolist(),
            "means": rng.uniform(-4.0, 4.0, (k, d)).tolist(),
            "variances": rng.uniform(0.05, 3.0, (k, d)).tolist(),
        })
    return {"pi": pi.tolist(), "A": A.tolist(), "emissions": emissions}


def sample(model, length, rng):
    n = len(model["pi"])
    state = rng.choice(n, p=model["pi"])
    rows = []
    for t in range(length):
        if t > 0:
            state = rng.choice(n, p=model["A"][state])
        b = model["emissions"][state]
        c = rng.choice(len(b["weights"]), p=b["weights"])
        mean = np.array(b["means"][c])
        std = np.sqrt(np.array(b["variances"][c]))
        rows.append((mean + std * rng.standard_normal(len(mean))).tolist())
    return rows


def pomegranate_model(model):
    names = ["s%03d" % j for j in range(len(model["pi"]))]
    distributions = []
    for b in model["emissions"]:
        components = [IndependentComponentsDistribution(
            [NormalDistribution(m, math.sqrt(v)) for m, v in zip(mean, variance)])
            for mean, variance in zip(b["means"], b["variances"])]
        if len(components) == 1:
            distributions.append(components[0])
        else:
            distributions.append(GeneralMixtureModel(components, weights=np.array(b["weights"])))
    hmm = HiddenMarkovModel.from_matrix(np.array(model["A"]), distributions,
                                        np.array(model["pi"]), state_names=names)
    index = {name: j for j, name in enumerate(names)}
    return hmm, index


def log_densities(model, x):
    """log b_j(x_t), T × N, by numpy."""
    x = np.asarray(x)
    out = np.empty((len(x), len(model["pi"])))
    for j, b in enumerate(model["emissions"]):
        terms = []
        for w, mean, variance in zip(b["weights"], b["means"], b["variances"]):
            mean, variance = np.array(mean), np.array(variance)
            terms.append(math.log(w) - 0.5 * np.sum(np.log(2 * np.pi * variance)
                                                    + (x - mean) ** 2 / variance, axis=1))
        out[:, j] = np.logaddexp.reduce(np.array(terms), axis=0)
    return out


def numpy_reference(model, x):
    with np.errstate(divide="ignore"):
        log_pi, log_A = np.log(model["pi"]), np.log(model["A"])
    log_b = log_densities(model, x)
    T = len(x)
    alpha = np.empty_like(log_b)
    alpha[0] = log_pi + log_b[0]
    for t in range(1, T):
        alpha[t] = np.logaddexp.reduce(alpha[t - 1][:, None] + log_A, axis=0) + log_b[t]
    beta = np.zeros_like(log_b)
    for t in range(T - 2, -1, -1):
        beta[t] = np.logaddexp.reduce(log_A + (log_b[t + 1] + beta[t + 1])[None, :], axis=1)
    loglik = np.logaddexp.reduce(alpha[-1])
    delta = log_pi + log_b[0]
    back = []
    for t in range(1, T):
        scores = delta[:, None] + log_A
        back.append(np.argmax(scores, axis=0))
        delta = scores.max(axis=0) + log_b[t]
    path = [int(np.argmax(delta))]
    for pointers in reversed(back):
        path.append(int(pointers[path[-1]]))
    return loglik, float(delta.max()), path[::-1], np.exp(alpha + beta - loglik)


def main():
    for name, n, k, d, count, seed in CASES:
        rng = np.random.default_rng(seed)
        model = random_model(n, k, d, rng, sparse=name.startswith("sparse"))
        sequences = [sample(model, int(rng.integers(1, 61)), rng) for _ in range(count)]
        sequences[-1][0] = [value + 25.0 for value in sequences[-1][0]]  # a far outlier
        hmm, index = pomegranate_model(model)
        expected = {"loglik": [], "viterbi": [], "posteriors": []}
        for x in sequences:
            array = np.array(x)
            loglik = hmm.log_probability(array)
            viterbi_logp, viterbi_path = hmm.viterbi(array)
            path = [index[state.name] for _, state in viterbi_path if state.name in index]
            posteriors = hmm.predict_proba(array)
            ours_loglik, ours_vlogp, ours_path, ours_posteriors = numpy_reference(model, x)
            assert abs(loglik - ours_loglik) <= 1e-11 * abs(loglik), (name, loglik, ours_loglik)
            assert abs(viterbi_logp - ours_vlogp) <= 1e-11 * abs(viterbi_logp), name
            assert path == ours_path, (name, path, ours_path)
            assert np.max(np.abs(posteriors - ours_posteriors)) < 1e-9, name
            expected["loglik"].append(loglik)
            expected["viterbi"].append({"path": path, "logp": viterbi_logp})
            expected["posteriors"].append(posteriors.tolist())
        with open(os.path.join(HERE, name + ".json"), "w") as out:
            json.dump({"model": model, "sequences": sequences, "expected": expected}, out)
            out.write("\n")
        print("%s: %d sequences, pomegranate and numpy agree" % (name, count))


if __name__ == "__main__":
    main()
