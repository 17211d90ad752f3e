#!/usr/bin/env python3
"""bench.py: the Python package against pomegranate 0.14 (Debian's) in the same run, and its call
overhead over the C++ core.

  PYTHONPATH=build/release/python /usr/bin/python3 bench/python/bench.py [--build build/release]

Work (N=8 states, M=16 symbols, as bench/core's BM_ForwardBatch and BM_BaumWelch20):
  - score: log P of 10,000 sequences of 50 symbols (one score_many call on a 2-D array; also
    from a list of 1-D arrays; pomegranate: log_probability per sequence);
  - fit: Baum-Welch, exactly 20 iterations on 1,000 sequences of 50, from the same start.
The C++ side (augur_python_core_timing) times log_likelihoods and baum_welch on the same model
and sequences; the overhead is (Python time - C++ time) / C++ time. For scoring, the C++ time is
log_likelihoods on a flat SequenceBatch (the entry point score_many hands NumPy memory to); the
overhead against the std::vector-per-sequence overload is printed too. Every time is the best of
--repeats runs in each of --rounds turns taken by Python and C++ (as timeit does: on a shared
machine noise only adds), one thread each, as wall time and as the CPU time of the thread (which
leaves out the waits for a core when other processes load the machine). Results are checked to agree (1e-9 on log-likelihoods and parameters).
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
    """The shortest wall time and the shortest CPU time of this thread over `repeats` runs of
    work(). The core scores on the calling thread (threads=1) with the GIL released, so its
    time is this thread's; CPU time leaves out the waits for a core that other processes hold."""
    walls, cpus = [], []
    for _ in range(repeats):
        start, cpu_start = time.perf_counter(), time.thread_time()
        work()
        cpus.append(time.thread_time() - cpu_start)
        walls.append(time.perf_counter() - start)
    return min(walls), min(cpus)


def overhead(python_s, cpp_s):
    return 100 * (python_s - cpp_s) / cpp_s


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
        [theirs.log_probability(sequence) for sequence in as_lists]))[0]
    fit_lists = [list(map(int, row)) for row in fit_batch]
    fitted = []

    def pomegranate_fit():
        model = pomegranate_model(start)
        # pomegranate 0.14 runs max_iterations + 1 re-estimations (tests/python/test_pomegranate.py).
        model.fit(fit_lists, algorithm="baum-welch", min_iterations=ITERATIONS - 1,
                  max_iterations=ITERATIONS - 1, stop_threshold=1e-300, verbose=False, n_jobs=1)
        fitted.append(model)

    pomegranate_fit_s = best_seconds(args.pomegranate_repeats, pomegranate_fit)[0]
    loglik_difference = float(np.max(np.abs(ours - np.array(theirs_logliks[0]))))
    pi, A, B = pomegranate_parameters(fitted[0], STATES)
    parameter_difference = float(max(np.max(np.abs(trained.pi - pi)),
                                     np.max(np.abs(trained.A - A)), np.max(np.abs(trained.B - B))))

    # Python and C++ take turns, --rounds times, and each keeps its best: a neighbour's build
    # that slows one of them down for a while does not bias the comparison.
    timing = pathlib.Path(args.build) / "bench" / "python" / "augur_python_core_timing"
    infinity = (float("inf"), float("inf"))
    augur_score = augur_score_list = augur_fit = infinity  # (wall, CPU) seconds
    core = {key: float("inf") for key in ("score_s", "score_vectors_s", "fit_s", "score_cpu_s",
                                          "score_vectors_cpu_s", "fit_cpu_s")}

    def best(so_far, measured):
        return tuple(min(a, b) for a, b in zip(so_far, measured))

    with tempfile.TemporaryDirectory() as scratch:
        model_path = os.path.join(scratch, "model.json")
        start.save(model_path)
        for name, batch in (("score.json", score_batch), ("fit.json", fit_batch)):
            with open(os.path.join(scratch, name), "w") as file:
                json.dump(batch.tolist(), file)
        for _ in range(args.rounds):
            augur_score = best(augur_score, best_seconds(
                args.repeats, lambda: start.score_many(score_batch)))
            augur_score_list = best(augur_score_list, best_seconds(
                args.repeats, lambda: start.score_many(rows)))
            augur_fit = best(augur_fit, best_seconds(
                args.repeats, lambda: start.fit(fit_batch, max_iterations=ITERATIONS)))
            measured = json.loads(subprocess.run(
                [str(timing), model_path, os.path.join(scratch, "score.json"),
                 os.path.join(scratch, "fit.json"), str(ITERATIONS), str(args.repeats)],
                capture_output=True, text=True, check=True).stdout)
            core = {key: min(core[key], measured[key]) for key in core}

    # What score_many does in Python before the core runs: turning the batch into the core's
    # SequenceBatch (SymbolBatch, the same code as score_many's), for the 2-D int32 array (read in
    # place), an int64 copy of it and the list of rows (each converted once). Microseconds of
    # work: its minimum stays put however loaded the machine is, unlike the whole call's.
    as_int64 = score_batch.astype(np.int64)
    conversion = {name: best_seconds(args.repeats * args.rounds,
                                     lambda batch=batch: augur._augur._batch_is_view(batch))[1]
                  for name, batch in (("int32", score_batch), ("int64", as_int64),
                                      ("list", rows))}

    results = {
        "score_10000x50": {"augur_s": augur_score[0], "augur_cpu_s": augur_score[1],
                           "augur_list_s": augur_score_list[0],
                           "cpp_s": core["score_s"], "cpp_cpu_s": core["score_cpu_s"],
                           "cpp_vectors_s": core["score_vectors_s"],
                           "cpp_vectors_cpu_s": core["score_vectors_cpu_s"],
                           "pomegranate_s": pomegranate_score,
                           "speedup_vs_pomegranate": pomegranate_score / augur_score[0],
                           "overhead_percent": overhead(augur_score[0], core["score_s"]),
                           "overhead_percent_cpu": overhead(augur_score[1], core["score_cpu_s"]),
                           "overhead_percent_vs_vectors_cpu": overhead(
                               augur_score[1], core["score_vectors_cpu_s"]),
                           "overhead_percent_list": overhead(augur_score_list[0], core["score_s"]),
                           "conversion_s": conversion,
                           "conversion_percent_of_cpp_cpu": {
                               name: 100 * seconds / core["score_cpu_s"]
                               for name, seconds in conversion.items()},
                           "max_loglik_difference": loglik_difference},
        "baum_welch_20_on_1000x50": {"augur_s": augur_fit[0], "augur_cpu_s": augur_fit[1],
                                     "cpp_s": core["fit_s"], "cpp_cpu_s": core["fit_cpu_s"],
                                     "pomegranate_s": pomegranate_fit_s,
                                     "speedup_vs_pomegranate": pomegranate_fit_s / augur_fit[0],
                                     "overhead_percent": overhead(augur_fit[0], core["fit_s"]),
                                     "overhead_percent_cpu": overhead(augur_fit[1],
                                                                      core["fit_cpu_s"]),
                                     "max_parameter_difference": parameter_difference},
    }
    print("| work | augur (Python) | C++ core | overhead | overhead, CPU time | "
          "pomegranate 0.14 | augur faster by |")
    print("|---|---|---|---|---|---|---|")
    for name, r in results.items():
        print(f"| {name} | {r['augur_s'] * 1e3:.2f} ms | {r['cpp_s'] * 1e3:.2f} ms | "
              f"{r['overhead_percent']:.1f} % | {r['overhead_percent_cpu']:.1f} % | "
              f"{r['pomegranate_s'] * 1e3:.0f} ms | {r['speedup_vs_pomegranate']:.0f}x |")
    score = results["score_10000x50"]
    print(f"CPU time, score: Python {score['augur_cpu_s'] * 1e3:.2f} ms, C++ on the flat batch "
          f"{score['cpp_cpu_s'] * 1e3:.2f} ms, C++ on a std::vector per sequence "
          f"{score['cpp_vectors_cpu_s'] * 1e3:.2f} ms (Python's overhead against it "
          f"{score['overhead_percent_vs_vectors_cpu']:.1f} %)")
    print("conversion of the batch before the core runs (CPU time): " + ", ".join(
        f"{name} {seconds * 1e6:.0f} us ({100 * seconds / core['score_cpu_s']:.2f} % of C++)"
        for name, seconds in conversion.items()))
    print(f"score from a list of 10,000 arrays: {augur_score_list[0] * 1e3:.1f} ms "
          f"(overhead {score['overhead_percent_list']:.1f} %)")
    print(f"agreement: log-likelihoods {loglik_difference:.1e}, parameters after 20 iterations "
          f"{parameter_difference:.1e}")
    print(json.dumps(results))
    ok = loglik_difference < 1e-9 and parameter_difference < 1e-9
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
