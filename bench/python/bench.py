#!/usr/bin/env python3
"""bench.py: the Python package against pomegranate 0.14 (Debian's) in the same run, and its call
overhead over the C++ core.

  PYTHONPATH=build/release/python /usr/bin/python3 bench/python/bench.py [--build build/release]

Work (N=8 states, M=16 symbols, as bench/core's BM_ForwardBatch and BM_BaumWelch20):
  - score: log P of 10,000 sequences of 50 symbols (one score_many call on a 2-D array; also
    from a list of 1-D arrays; pomegranate: log_probability per sequence);
  - fit: Baum-Welch, exactly 20 iterations on 1,000 sequences of 50, from the same start.
The C++ side (augur_python_core_timing) times log_likelihoods and baum_welch on the same model
and sequences; the overhead is (Python time - C++ time) / C++ time. Every time is the best of
--repeats runs in each of --rounds turns taken by Python and C++ (as timeit does: on a shared
machine noise only adds), one thread each. Results are checked to agree (1e-9 on log-likelihoods and parameters).
"""
import argparse
import json
import os
import pathlib
import subprocess
import sys
import tempfile
import time

import numpy as np

import augur

STATES, SYMBOLS, LENGTH = 8, 16, 50
SCORE_SEQUENCES, FIT_SEQUENCES, ITERATIONS = 10_000, 1_000, 20


def best_seconds(repeats, work):
    """The shortest wall time of `repeats` runs of work()."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        work()
        times.append(time.perf_counter() - start)
    return min(times)


def pomegranate_model(hmm):
    """The same HMM in pomegranate 0.14 (no end state; states named so that baking keeps their
    order)."""
    import pomegranate
    model = pomegranate.HiddenMarkovModel("bench")
    states = [pomegranate.State(pomegranate.DiscreteDistribution(
        {k: float(hmm.B[i, k]) for k in range(hmm.num_symbols)}), name=f"s{i:03d}")
        for i in range(hmm.num_states)]
    model.add_states(states)
    for i, state in enumerate(states):
        model.add_transition(model.start, state, float(hmm.pi[i]))
        for j, other in enumerate(states):
            model.add_transition(state, other, float(hmm.A[i, j]))
    model.bake(merge="None")
    return model


def pomegranate_parameters(model, states):
    names = [state.name for state in model.states]
    order = [names.index(f"s{i:03d}") for i in range(states)]
    dense = model.dense_transition_matrix()
    emissions = np.array([[model.states[k].distribution.parameters[0].get(symbol, 0.0)
                           for symbol in range(SYMBOLS)] for k in order])
    return dense[names.index(model.start.name), order], dense[np.ix_(order, order)], emissions


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--build", default="build/release", help="the CMake build directory")
    parser.add_argument("--repeats", type=int, default=10, help="runs per round")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--pomegranate-repeats", type=int, default=3)
    args = parser.parse_args()

    truth = augur.random_hmm(STATES, SYMBOLS, seed=1)
    score_batch = truth.sample(SCORE_SEQUENCES, LENGTH, seed=2)[0]
    fit_batch = truth.sample(FIT_SEQUENCES, LENGTH, seed=3)[0]
    start = augur.random_hmm(STATES, SYMBOLS, seed=4)
    rows = list(score_batch)

    ours = start.score_many(score_batch)
    trained = start.fit(fit_batch, max_iterations=ITERATIONS).model

    theirs = pomegranate_model(start)
    as_lists = [list(map(int, row)) for row in score_batch]
    theirs_logliks = []
    pomegranate_score = best_seconds(args.pomegranate_repeats, lambda: theirs_logliks.append(
        [theirs.log_probability(sequence) for sequence in as_lists]))
    fit_lists = [list(map(int, row)) for row in fit_batch]
    fitted = []

    def pomegranate_fit():
        model = pomegranate_model(start)
        # pomegranate 0.14 runs max_iterations + 1 re-estimations (tests/python/test_pomegranate.py).
        model.fit(fit_lists, algorithm="baum-welch", min_iterations=ITERATIONS - 1,
                  max_iterations=ITERATIONS - 1, stop_threshold=1e-300, verbose=False, n_jobs=1)
        fitted.append(model)

    pomegranate_fit_s = best_seconds(args.pomegranate_repeats, pomegranate_fit)
    loglik_difference = float(np.max(np.abs(ours - np.array(theirs_logliks[0]))))
    pi, A, B = pomegranate_parameters(fitted[0], STATES)
    parameter_difference = float(max(np.max(np.abs(trained.pi - pi)),
                                     np.max(np.abs(trained.A - A)), np.max(np.abs(trained.B - B))))

    # Python and C++ take turns, --rounds times, and each keeps its best: a neighbour's build
    # that slows one of them down for a while does not bias the comparison.
    timing = pathlib.Path(args.build) / "bench" / "python" / "augur_python_core_timing"
    augur_score = augur_score_list = augur_fit = float("inf")
    core = {"score_s": float("inf"), "fit_s": float("inf")}
    with tempfile.TemporaryDirectory() as scratch:
        model_path = os.path.join(scratch, "model.json")
        start.save(model_path)
        for name, batch in (("score.json", score_batch), ("fit.json", fit_batch)):
            with open(os.path.join(scratch, name), "w") as file:
                json.dump(batch.tolist(), file)
        for _ in range(args.rounds):
            augur_score = min(augur_score, best_seconds(
                args.repeats, lambda: start.score_many(score_batch)))
            augur_score_list = min(augur_score_list, best_seconds(
                args.repeats, lambda: start.score_many(rows)))
            augur_fit = min(augur_fit, best_seconds(
                args.repeats, lambda: start.fit(fit_batch, max_iterations=ITERATIONS)))
            measured = json.loads(subprocess.run(
                [str(timing), model_path, os.path.join(scratch, "score.json"),
                 os.path.join(scratch, "fit.json"), str(ITERATIONS), str(args.repeats)],
                capture_output=True, text=True, check=True).stdout)
            core = {key: min(core[key], measured[key]) for key in core}

    results = {
        "score_10000x50": {"augur_s": augur_score, "augur_list_s": augur_score_list,
                           "cpp_s": core["score_s"], "pomegranate_s": pomegranate_score,
                           "speedup_vs_pomegranate": pomegranate_score / augur_score,
                           "overhead_percent": 100 * (augur_score - core["score_s"]) / core["score_s"],
                           "overhead_percent_list": 100 * (augur_score_list - core["score_s"]) /
                           core["score_s"],
                           "max_loglik_difference": loglik_difference},
        "baum_welch_20_on_1000x50": {"augur_s": augur_fit, "cpp_s": core["fit_s"],
                                     "pomegranate_s": pomegranate_fit_s,
                                     "speedup_vs_pomegranate": pomegranate_fit_s / augur_fit,
                                     "overhead_percent": 100 * (augur_fit - core["fit_s"]) /
                                     core["fit_s"],
                                     "max_parameter_difference": parameter_difference},
    }
    print("| work | augur (Python) | C++ core | overhead | pomegranate 0.14 | augur faster by |")
    print("|---|---|---|---|---|---|")
    for name, r in results.items():
        print(f"| {name} | {r['augur_s'] * 1e3:.1f} ms | {r['cpp_s'] * 1e3:.1f} ms | "
              f"{r['overhead_percent']:.1f} % | {r['pomegranate_s'] * 1e3:.0f} ms | "
              f"{r['speedup_vs_pomegranate']:.0f}x |")
    print(f"score from a list of 10,000 arrays: {augur_score_list * 1e3:.1f} ms "
          f"(overhead {results['score_10000x50']['overhead_percent_list']:.1f} %)")
    print(f"agreement: log-likelihoods {loglik_difference:.1e}, parameters after 20 iterations "
          f"{parameter_difference:.1e}")
    print(json.dumps(results))
    ok = loglik_difference < 1e-9 and parameter_difference < 1e-9
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
