#!/usr/bin/python3
"""density_vs_pomegranate.py: augur's density HMM against pomegranate 0.14 on the same model and
sequences, in the same run.

Usage: bench/core/density_vs_pomegranate.py [BUILD_DIR] [--turns 3] [--components 1,2]
(default build/release; build the target augur_density_timing first). Needs Debian's
python3-pomegranate; run it with /usr/bin/python3.

For each K in --components: one seeded model with N = 8 states, D = 3 features and K diagonal
Gaussians per state, and 2,000 sequences of 50 observations sampled from it. In each of --turns
turns, augur (augur_density_timing: the online step, DensityForwardFilter with log p formed after
every observation, and log_likelihoods() over the batch, the lane kernel; best of 5 each) and then
pomegranate (HiddenMarkovModel.log_probability per sequence, its forward algorithm; best of 5)
score the same files, so every ratio compares times taken minutes apart at most, under the same
load. Reports each turn and the medians, with the host's load average before and after. The summed
log-likelihoods must agree to 1e-9 relative, or nothing is reported.
"""
import argparse
import json
import math
import os
import statistics
import subprocess
import tempfile
import time

import numpy as np
from pomegranate import (GeneralMixtureModel, HiddenMarkovModel, IndependentComponentsDistribution,
                         NormalDistribution)

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
N, D, SEQUENCES, LENGTH = 8, 3, 2000, 50


def make_data(components):
    rng = np.random.default_rng(7)
    row = lambda size: (lambda v: v / v.sum())(rng.uniform(0.05, 1.05, size))
    model = {"pi": row(N).tolist(), "A": [row(N).tolist() for _ in range(N)],
             "emissions": [{"weights": row(components).tolist() if components > 1 else [1.0],
                            "means": [rng.uniform(-3, 3, D).tolist() for _ in range(components)],
                            "variances": [rng.uniform(0.2, 2.2, D).tolist()
                                          for _ in range(components)]}
                           for _ in range(N)]}
    sequences = []
    for _ in range(SEQUENCES):
        state, rows = rng.choice(N, p=model["pi"]), []
        for t in range(LENGTH):
            if t:
                state = rng.choice(N, p=model["A"][state])
            b = model["emissions"][state]
            k = rng.choice(components, p=b["weights"])
            rows.append((np.array(b["means"][k]) +
                         np.sqrt(b["variances"][k]) * rng.standard_normal(D)).tolist())
        sequences.append(rows)
    return model, sequences


def pomegranate_model(model, components):
    def gaussians(b, k):
        return IndependentComponentsDistribution(
            [NormalDistribution(m, math.sqrt(v)) for m, v in zip(b["means"][k], b["variances"][k])])
    distributions = [gaussians(b, 0) if components == 1 else
                     GeneralMixtureModel([gaussians(b, k) for k in range(components)],
                                         weights=np.array(b["weights"]))
                     for b in model["emissions"]]
    return HiddenMarkovModel.from_matrix(np.array(model["A"]), distributions, np.array(model["pi"]),
                                         state_names=["s%03d" % j for j in range(N)])


def time_pomegranate(hmm, arrays):
    best, total = math.inf, 0.0
    for _ in range(5):
        start = time.perf_counter()
        total = sum(hmm.log_probability(x) for x in arrays)
        best = min(best, time.perf_counter() - start)
    return 1e9 * best / (SEQUENCES * LENGTH), total


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("build", nargs="?", default=os.path.join(ROOT, "build", "release"))
    parser.add_argument("--turns", type=int, default=3)
    parser.add_argument("--components", default="1,2")
    args = parser.parse_args()
    timing = os.path.join(args.build, "bench", "core", "augur_density_timing")
    load_before = os.getloadavg()
    rows = []
    for components in [int(k) for k in args.components.split(",")]:
        model, sequences = make_data(components)
        hmm = pomegranate_model(model, components)
        arrays = [np.array(x) for x in sequences]
        turns = []
        with tempfile.TemporaryDirectory() as tmp:
            model_path, data_path = os.path.join(tmp, "model.json"), os.path.join(tmp, "seqs.json")
            with open(model_path, "w") as out:
                json.dump(model, out)
            with open(data_path, "w") as out:
                json.dump(sequences, out)
            for _ in range(args.turns):
                augur = json.loads(subprocess.run([timing, model_path, data_path], check=True,
                                                  capture_output=True, text=True).stdout)
                pomegranate_ns, total = time_pomegranate(hmm, arrays)
                agreement = abs(total - augur["loglik_sum"]) / abs(total)
                assert agreement <= 1e-9, (total, augur["loglik_sum"])
                turns.append((augur["online_ns"], augur["batch_ns_per_obs"], pomegranate_ns,
                              agreement))
        rows.append((components, turns))
    load_after = os.getloadavg()
    print(f"N={N}, D={D}; {SEQUENCES} sequences of {LENGTH}; {args.turns} turns; load average "
          f"{load_before[0]:.2f} before, {load_after[0]:.2f} after")
    print("| K | ns per observation: augur online | augur batch (lanes) | pomegranate 0.14 | "
          "pomegranate / online | pomegranate / batch | batch / online | agreement |")
    print("|---|---|---|---|---|---|---|---|")
    for components, turns in rows:
        def cell(values, digits=1):
            each = " / ".join(f"{v:.{digits}f}" for v in values)
            return f"{statistics.median(values):.{digits}f} ({each})"
        online = [t[0] for t in turns]
        batch = [t[1] for t in turns]
        pomegranate = [t[2] for t in turns]
        print(f"| {components} | {cell(online)} | {cell(batch)} | {cell(pomegranate, 0)} | "
              f"{cell([p / o for p, o in zip(pomegranate, online)])} | "
              f"{cell([p / b for p, b in zip(pomegranate, batch)])} | "
              f"{cell([b / o for b, o in zip(batch, online)], 2)} | "
              f"{max(t[3] for t in turns):.1e} |")
    print("medians of the turns, each turn in brackets; every time is the best of 5 within its turn")


if __name__ == "__main__":
    main()
