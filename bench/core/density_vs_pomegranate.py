#!/usr/bin/python3
"""density_vs_pomegranate.py: augur's density HMM against pomegranate 0.14 on the same model and
sequences, in the same run.

Usage: bench/core/density_vs_pomegranate.py [BUILD_DIR]   (default build/release; build the
target augur_density_timing first). Needs Debian's python3-pomegranate.

The model: N = 8 states, D = 3 features, K = 1 (diagonal Gaussians), seeded; 2,000 sequences of
50 observations sampled from it. pomegranate: HiddenMarkovModel.log_probability per sequence (its
batch forward), best of 5. augur: the online step (DensityForwardFilter, log p formed after every
observation) and log_likelihoods() over the batch, best of 5 (augur_density_timing). The summed
log-likelihoods must agree to 1e-9 relative, or nothing is reported.
"""
import json
import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
from pomegranate import HiddenMarkovModel, IndependentComponentsDistribution, NormalDistribution

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "build", "release")
N, D, SEQUENCES, LENGTH = 8, 3, 2000, 50


def main():
    rng = np.random.default_rng(7)
    row = lambda size: (lambda v: v / v.sum())(rng.uniform(0.05, 1.05, size))
    model = {"pi": row(N).tolist(), "A": [row(N).tolist() for _ in range(N)],
             "emissions": [{"weights": [1.0], "means": [rng.uniform(-3, 3, D).tolist()],
                            "variances": [rng.uniform(0.2, 2.2, D).tolist()]} for _ in range(N)]}
    sequences = []
    for _ in range(SEQUENCES):
        state, rows = rng.choice(N, p=model["pi"]), []
        for t in range(LENGTH):
            if t:
                state = rng.choice(N, p=model["A"][state])
            b = model["emissions"][state]
            rows.append((np.array(b["means"][0]) + np.sqrt(b["variances"][0]) * rng.standard_normal(D)).tolist())
        sequences.append(rows)
    with tempfile.TemporaryDirectory() as tmp:
        model_path, data_path = os.path.join(tmp, "model.json"), os.path.join(tmp, "seqs.json")
        json.dump(model, open(model_path, "w"))
        json.dump(sequences, open(data_path, "w"))
        augur = json.loads(subprocess.run([os.path.join(BUILD, "bench", "core", "augur_density_timing"),
                                           model_path, data_path], check=True, capture_output=True,
                                          text=True).stdout)
    distributions = [IndependentComponentsDistribution(
        [NormalDistribution(m, math.sqrt(v)) for m, v in zip(b["means"][0], b["variances"][0])])
        for b in model["emissions"]]
    hmm = HiddenMarkovModel.from_matrix(np.array(model["A"]), distributions, np.array(model["pi"]),
                                        state_names=["s%03d" % j for j in range(N)])
    arrays = [np.array(x) for x in sequences]
    best, total = math.inf, 0.0
    for _ in range(5):
        start = time.perf_counter()
        total = sum(hmm.log_probability(x) for x in arrays)
        best = min(best, time.perf_counter() - start)
    assert abs(total - augur["loglik_sum"]) <= 1e-9 * abs(total), (total, augur["loglik_sum"])
    per_obs = 1e9 * best / (SEQUENCES * LENGTH)
    print(f"N={N}, D={D}, K=1; {SEQUENCES} sequences of {LENGTH}; log-likelihoods agree to "
          f"{abs(total - augur['loglik_sum']) / abs(total):.1e}")
    print("| | ns per observation | pomegranate / augur |")
    print("|---|---|---|")
    print(f"| augur online step | {augur['online_ns']:.1f} | {per_obs / augur['online_ns']:.1f} |")
    print(f"| augur batch (log_likelihoods) | {augur['batch_ns_per_obs']:.1f} | {per_obs / augur['batch_ns_per_obs']:.1f} |")
    print(f"| pomegranate 0.14 log_probability | {per_obs:.1f} | 1 |")


if __name__ == "__main__":
    main()
