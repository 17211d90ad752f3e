#!/usr/bin/python3
"""density_cli_test.py: the offline `augur` commands on density models and feature sequences.

Usage: density_cli_test.py AUGUR_BINARY TEST_DATA_DIR
Real processes on real files. Expected values come from tests/data/density (pomegranate 0.14 and
numpy agree) or from brute force and plain-Python recursions computed here, never from augur.
"""
import glob
import itertools
import json
import math
import os
import subprocess
import sys
import tempfile
import unittest

AUGUR = sys.argv[1]
DATA = sys.argv[2]
CASES = sorted(glob.glob(os.path.join(DATA, "density", "*.json")))
CORNERS = os.path.join(DATA, "models", "valid", "square_corners.json")
CORNER_FEATURES = {"name": "track_features", "features": ["turn_deg", "log_leg_ratio"]}

# A well separated two-state model over D = 2 features, as a bare density HMM.
TWO_STATES = {
    "pi": [0.6, 0.4],
    "A": [[0.8, 0.2], [0.3, 0.7]],
    "emissions": [
        {"weights": [1.0], "means": [[-5.0, 0.0]], "variances": [[1.0, 0.25]]},
        {"weights": [1.0], "means": [[5.0, 2.0]], "variances": [[2.0, 0.5]]},
    ],
}
# Two components per state, for prediction's moments.
MIXTURE = {
    "pi": [0.3, 0.7],
    "A": [[0.6, 0.4], [0.1, 0.9]],
    "emissions": [
        {"weights": [0.25, 0.75], "means": [[1.0, -2.0], [3.0, 0.5]],
         "variances": [[0.5, 1.5], [2.0, 0.3]]},
        {"weights": [0.6, 0.4], "means": [[-1.0, 4.0], [0.0, 1.0]],
         "variances": [[1.2, 0.7], [0.4, 2.5]]},
    ],
}


def run(*args, check=True):
    result = subprocess.run([AUGUR, *args], capture_output=True, text=True, timeout=120)
    if check and result.returncode != 0:
        raise AssertionError(f"augur {' '.join(args)} failed ({result.returncode}): {result.stderr}")
    return result


def load(path):
    with open(path) as f:
        return json.load(f)


def write(tmp, name, value):
    path = os.path.join(tmp, name)
    with open(path, "w") as f:
        json.dump(value, f)
    return path


def close(actual, expected, rel=1e-9):
    if expected is None:
        return actual is None
    return actual is not None and abs(actual - expected) <= rel * abs(expected) + 1e-12


def log_density(mixture, o):
    """log b(o) of a mixture of diagonal Gaussians, by log-sum-exp over its components."""
    terms = []
    for w, mu, var in zip(mixture["weights"], mixture["means"], mixture["variances"]):
        if w == 0:
            continue
        t = math.log(w)
        for x, m, v in zip(o, mu, var):
            t += -0.5 * (math.log(2 * math.pi * v) + (x - m) ** 2 / v)
        terms.append(t)
    top = max(terms)
    return top + math.log(sum(math.exp(t - top) for t in terms))


def logsumexp(values):
    values = [v for v in values if v != -math.inf]
    if not values:
        return -math.inf
    top = max(values)
    return top + math.log(sum(math.exp(v - top) for v in values))


def log(x):
    return math.log(x) if x > 0 else -math.inf


def forward_log(model, seq):
    """log α_T(i), by the forward recursion in log space."""
    n = len(model["pi"])
    alpha = [log(model["pi"][i]) + log_density(model["emissions"][i], seq[0]) for i in range(n)]
    for o in seq[1:]:
        alpha = [logsumexp([alpha[i] + log(model["A"][i][j]) for i in range(n)])
                 + log_density(model["emissions"][j], o) for j in range(n)]
    return alpha


def loglik(model, seq):
    return logsumexp(forward_log(model, seq)) if seq else 0.0


def path_log_probabilities(model, seq):
    """{path: log p(path, O)} for every state path (brute force)."""
    n = len(model["pi"])
    out = {}
    for path in itertools.product(range(n), repeat=len(seq)):
        lp = log(model["pi"][path[0]]) + log_density(model["emissions"][path[0]], seq[0])
        for t in range(1, len(seq)):
            lp += log(model["A"][path[t - 1]][path[t]]) + log_density(model["emissions"][path[t]], seq[t])
        out[path] = lp
    return out


def free_parameters(model):
    """Per row of π and A its positive entries minus one; per state its positive weights minus
    one, plus 2·D per component of positive weight."""
    count = sum(1 for p in model["pi"] if p > 0) - 1
    count += sum(sum(1 for a in row if a > 0) - 1 for row in model["A"])
    for b in model["emissions"]:
        positive = [k for k, w in enumerate(b["weights"]) if w > 0]
        count += len(positive) - 1 + 2 * len(b["means"][0]) * len(positive)
    return count


class ReferenceCases(unittest.TestCase):
    """score, decode and posterior equal tests/data/density within 1e-9."""

    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.addCleanup(self.tmp.cleanup)
        self.assertGreaterEqual(len(CASES), 6)

    def files(self, path):
        case = load(path)
        name = os.path.basename(path)
        return (case, write(self.tmp.name, "m_" + name, case["model"]),
                write(self.tmp.name, "s_" + name, case["sequences"]))

    def test_score_matches_reference(self):
        for path in CASES:
            case, model, seqs = self.files(path)
            out = json.loads(run("score", model, seqs).stdout)
            self.assertEqual(list(out.keys()), ["loglik"])
            self.assertEqual(len(out["loglik"]), len(case["expected"]["loglik"]))
            for a, e in zip(out["loglik"], case["expected"]["loglik"]):
                self.assertTrue(close(a, e), f"{path}: {a} vs {e}")

    def test_decode_matches_reference(self):
        for path in CASES:
            case, model, seqs = self.files(path)
            out = json.loads(run("decode", model, seqs).stdout)["viterbi"]
            self.assertEqual(len(out), len(case["expected"]["viterbi"]))
            for a, e in zip(out, case["expected"]["viterbi"]):
                self.assertEqual(a["path"], e["path"], path)
                self.assertTrue(close(a["logp"], e["logp"]), f"{path}: {a['logp']} vs {e['logp']}")

    def test_posterior_matches_reference(self):
        for path in CASES:
            case, model, seqs = self.files(path)
            out = json.loads(run("posterior", model, seqs).stdout)["posterior"]
            for entry, gamma, logp in zip(out, case["expected"]["posteriors"], case["expected"]["loglik"]):
                self.assertTrue(close(entry["logp"], logp), path)
                self.assertEqual(len(entry["gamma"]), len(gamma))
                for row_a, row_e in zip(entry["gamma"], gamma):
                    for a, e in zip(row_a, row_e):
                        self.assertLessEqual(abs(a - e), 1e-9, path)
                self.assertEqual(entry["map"], [max(range(len(r)), key=lambda i: r[i]) for r in gamma])

    def test_summary_counts_parameters_and_totals(self):
        for path in CASES:
            case, model, seqs = self.files(path)
            summary = json.loads(run("score", "--summary", model, seqs).stdout)["summary"]
            total = sum(case["expected"]["loglik"])
            observations = sum(len(s) for s in case["sequences"])
            parameters = free_parameters(case["model"])
            self.assertEqual(summary["sequences"], len(case["sequences"]))
            self.assertEqual(summary["observations"], observations)
            self.assertEqual(summary["impossible_sequences"], 0)
            self.assertEqual(summary["parameters"], parameters, path)
            self.assertTrue(close(summary["loglik"], total))
            self.assertTrue(close(summary["loglik_per_observation"], total / observations))
            self.assertTrue(close(summary["aic"], -2 * total + 2 * parameters))
            self.assertTrue(close(summary["bic"], -2 * total + parameters * math.log(observations)))

    def test_a_behavior_model_scores_like_its_hmm(self):
        """A density behavior model is read by its content: its HMM scores the sequences."""
        corners = load(CORNERS)
        with tempfile.TemporaryDirectory() as tmp:
            seqs = [[[91.0, 0.01], [88.5, -0.02], [90.0, 0.0]], [[-90.0, 0.05]], []]
            out = json.loads(run("score", CORNERS, write(tmp, "s.json", seqs)).stdout)["loglik"]
            for a, seq in zip(out, seqs):
                self.assertTrue(close(a, loglik(corners["hmm"], seq), 1e-12))


class Predict(unittest.TestCase):
    def test_matches_brute_force(self):
        """predict --steps k: P(q_t+k | O) by summing every path, the predictive mean
        Σ_j p_j Σ_k w_jk μ_jk and variance Σ_j p_j Σ_k w_jk (σ²_jk + μ²_jk) − mean²."""
        model = MIXTURE
        n = 2
        seqs = [[[1.5, 0.0], [-0.5, 3.0], [2.0, 1.0]], [[0.0, 0.0]]]
        with tempfile.TemporaryDirectory() as tmp:
            out = json.loads(run("predict", write(tmp, "m.json", model), write(tmp, "s.json", seqs),
                                 "--steps", "3").stdout)["predict"]
        self.assertEqual(len(out), 2)
        for entry, seq in zip(out, seqs):
            self.assertEqual(entry["after"], len(seq))
            paths = path_log_probabilities(model, seq)
            total = logsumexp(list(paths.values()))
            p = [math.exp(logsumexp([lp for path, lp in paths.items() if path[-1] == i]) - total)
                 for i in range(n)]
            for k in range(3):
                p = [sum(p[i] * model["A"][i][j] for i in range(n)) for j in range(n)]
                for a, e in zip(entry["states"][k], p):
                    self.assertAlmostEqual(a, e, places=12)
                for d in range(2):
                    mean = sum(p[j] * w * b["means"][c][d] for j, b in enumerate(model["emissions"])
                               for c, w in enumerate(b["weights"]))
                    second = sum(p[j] * w * (b["variances"][c][d] + b["means"][c][d] ** 2)
                                 for j, b in enumerate(model["emissions"]) for c, w in enumerate(b["weights"]))
                    self.assertAlmostEqual(entry["mean"][k][d], mean, places=11)
                    self.assertAlmostEqual(entry["variance"][k][d], second - mean * mean, places=10)


class Sample(unittest.TestCase):
    def test_seeded_shaped_and_scored_back(self):
        """sample writes the feature sequence format; the same seed gives the same sequences, and
        score reads them back with the plain-Python forward log-likelihood."""
        with tempfile.TemporaryDirectory() as tmp:
            model = write(tmp, "m.json", MIXTURE)
            text = run("sample", model, "--count", "4", "--length", "6", "--seed", "11").stdout
            first = json.loads(text)
            again = json.loads(run("sample", model, "--count", "4", "--length", "6", "--seed", "11").stdout)
            other = json.loads(run("sample", model, "--count", "4", "--length", "6", "--seed", "12").stdout)
            self.assertEqual(first, again)
            self.assertNotEqual(first, other)
            self.assertEqual([len(s) for s in first], [6] * 4)
            self.assertTrue(all(len(row) == 2 and all(isinstance(x, float) for x in row)
                                for s in first for row in s))
            seqs = os.path.join(tmp, "s.json")
            with open(seqs, "w") as f:
                f.write(text)
            scored = json.loads(run("score", model, seqs).stdout)["loglik"]
            for a, seq in zip(scored, first):
                self.assertTrue(close(a, loglik(MIXTURE, seq), 1e-12))
            # A behavior model samples too; zero sequences are an empty file.
            self.assertEqual(len(json.loads(run("sample", CORNERS, "--count", "2", "--length", "3", "--seed", "1").stdout)), 2)
            self.assertEqual(json.loads(run("sample", model, "--count", "0", "--length", "3", "--seed", "1").stdout), [])


class Validate(unittest.TestCase):
    def test_valid_and_invalid_density_files(self):
        invalid = os.path.join(DATA, "models", "invalid")
        result = run("validate", CORNERS)
        self.assertEqual(result.stdout, "")
        expected = {
            "density_negative_variance.json":
                "/hmm/emissions/1/variances/0/1: variance -0.01 is below 1e-300, expected > 0 [augur.model.205]",
            "density_unknown_feature.json":
                "/encoder/features/1: unknown feature \"speed\", expected turn_deg, log_leg_ratio, "
                "leg_length_m or leg_duration_s [augur.model.301]",
            "density_unknown_key.json":
                "/hmm/emissions/0/covariance: unknown key \"covariance\", expected one of: weights, "
                "means, variances [augur.model.103]",
        }
        files = [os.path.join(invalid, name) for name in sorted(expected)]
        result = run("validate", CORNERS, *files, check=False)
        self.assertEqual(result.returncode, 1)
        self.assertEqual(result.stdout.splitlines(),
                         [f"{path}: {expected[os.path.basename(path)]}" for path in files])

    def test_bare_density_hmms_and_their_pairing(self):
        with tempfile.TemporaryDirectory() as tmp:
            good = write(tmp, "good.json", TWO_STATES)
            self.assertEqual(run("validate", good).stdout, "")
            bad_row = json.loads(json.dumps(TWO_STATES))
            bad_row["emissions"][1]["weights"] = [0.5]
            bad_mean = json.loads(json.dumps(TWO_STATES))
            bad_mean["emissions"][0]["means"][0][1] = "x"
            with_b = dict(TWO_STATES, B=[[1.0], [1.0]])
            corners = load(CORNERS)
            one_feature = dict(corners, encoder={"name": "track_features", "features": ["turn_deg"]})
            symbols = dict(corners, encoder={"name": "heading_change"})
            cases = [
                (bad_row, "/emissions/1/weights: "),
                (bad_mean, "/emissions/0/means/0/1: expected a number, found a string"),
                (with_b, "/B: unknown key \"B\""),
                (one_feature, "/hmm/emissions/0/means/0: the means have D = 2 features, but encoder "
                              "\"track_features\" lists 1 [augur.model.303]"),
                (symbols, "/hmm: encoder \"heading_change\" emits symbols: a density HMM needs a "
                          "feature encoder (\"track_features\") [augur.model.303]"),
            ]
            for k, (model, message) in enumerate(cases):
                path = write(tmp, f"bad{k}.json", model)
                result = run("validate", path, check=False)
                self.assertEqual(result.returncode, 1)
                self.assertTrue(result.stdout.startswith(path + ": " + message), result.stdout)


class MismatchedInput(unittest.TestCase):
    def test_errors_name_the_file_sequence_and_step(self):
        discrete = os.path.join(DATA, "hmm", "tiny_n2_m3", "model.json")
        with tempfile.TemporaryDirectory() as tmp:
            model = write(tmp, "m.json", TWO_STATES)
            cases = [
                (model, [[[1.0, 2.0]], [0, 1]],
                 "/1/0: expected a feature vector (an array of 2 numbers), found 0 (symbol sequences "
                 "are for discrete models) [augur.cli.608]"),
                (model, [[[1.0, 2.0], [3.0, 4.0, 5.0]]],
                 "/0/1: a feature vector of 3 values, expected D = 2 (the model's) [augur.cli.609]"),
                (model, [[[1.0, 2.0]], [[0.5, 1.0], [3.0, "NaN"]]],
                 "/1/1/1: expected a finite number, found \"NaN\" [augur.cli.608]"),
                (model, [[[1.0, 2.0]], [[]]],
                 "/1/0: expected a feature vector (an array of 2 numbers), found [] [augur.cli.608]"),
                (model, {"sequences": []},
                 "/: expected an array of sequences (arrays of feature vectors) [augur.cli.601]"),
                (discrete, [[0, 1], [[1.0, 2.0]]],
                 "/1/0: expected a symbol int >= 0, found a feature vector [1.0,2.0] (feature "
                 "sequences are for density models) [augur.cli.602]"),
            ]
            for k, (model_path, seqs, message) in enumerate(cases):
                path = write(tmp, f"s{k}.json", seqs)
                for command in ["score", "decode", "posterior", "predict"]:
                    result = run(command, model_path, path, check=False)
                    self.assertEqual(result.returncode, 1)
                    self.assertEqual(result.stderr, f"augur: {path}: {message}\n")

    def test_normalize_brackets_the_grid_maximum(self):
        """The density normaliser's bounds hold the largest density found on a fine grid around
        state 0's mode (t = 1, 2; for t = 2 the best sequence repeats the mode, and the other
        state, 180 degrees away, adds nothing a double can hold)."""
        model = load(CORNERS)["hmm"]
        rows = json.loads(run("normalize", CORNERS, "--length", "2").stdout)["normalizer"]

        def density(state, o):
            b = model["emissions"][state]
            return sum(w * math.prod(math.exp(-(x - m) ** 2 / (2 * v)) / math.sqrt(2 * math.pi * v)
                                     for x, m, v in zip(o, mean, var))
                       for w, mean, var in zip(b["weights"], b["means"], b["variances"]))

        best = max(density(0, (88.0 + 0.02 * i, -0.05 + 0.001 * j))
                   for i in range(201) for j in range(151))
        for t, row in zip((1, 2), rows):
            grid = math.log(model["pi"][0]) + t * math.log(best)
            self.assertLessEqual(row["log_lower"], row["log_upper"])
            self.assertLessEqual(grid, row["log_upper"] + 1e-9)
            self.assertGreaterEqual(row["log_lower"], grid - 1e-4)


def sampled(tmp, model, count, length, seed):
    path = os.path.join(tmp, f"seqs{seed}.json")
    with open(path, "w") as f:
        f.write(run("sample", write(tmp, f"truth{seed}.json", model), "--count", str(count),
                    "--length", str(length), "--seed", str(seed)).stdout)
    return path


class Train(unittest.TestCase):
    def test_from_scratch_recovers_the_means(self):
        """train --states 2 on data sampled from TWO_STATES finds its means (loosely), writes a bare
        density HMM that validates, and scores its data at least nearly as well as the truth."""
        with tempfile.TemporaryDirectory() as tmp:
            seqs = sampled(tmp, TWO_STATES, 60, 30, 5)
            out = os.path.join(tmp, "trained.json")
            run("train", "--states", "2", "--restarts", "2", "--seed", "1", seqs, "-o", out)
            self.assertEqual(run("validate", out).stdout, "")
            trained = load(out)
            self.assertEqual(sorted(trained.keys()), ["A", "emissions", "loglik_history", "pi"])
            means = sorted(b["means"][0] for b in trained["emissions"])
            truth = sorted(b["means"][0] for b in TWO_STATES["emissions"])
            for got, want in zip(means, truth):
                for a, e in zip(got, want):
                    self.assertLess(abs(a - e), 0.3)
            history = trained["loglik_history"]
            self.assertTrue(all(b >= a - 1e-6 for a, b in zip(history, history[1:])))
            data = load(seqs)
            total = sum(json.loads(run("score", out, seqs).stdout)["loglik"])
            self.assertGreater(total, sum(loglik(TWO_STATES, s) for s in data) - 5.0)
            self.assertTrue(close(total, history[-1], 1e-9))

    def test_behavior_model_with_provenance_and_mirror(self):
        """With --encoder track_features the result is a density behavior model with its training
        section; --mirror ties twins, so a sequence and its mirror image score the same."""
        with tempfile.TemporaryDirectory() as tmp:
            seqs = sampled(tmp, TWO_STATES, 30, 20, 7)
            out = os.path.join(tmp, "corners.json")
            run("train", "--states", "2", "--components", "1", "--restarts", "3", "--seed", "4",
                "--encoder", json.dumps(CORNER_FEATURES), "--threshold", "0.2", "--mirror",
                "--variance-floor-relative", "0.01", "--pseudocount-weights", "0.5", seqs, "-o", out)
            self.assertEqual(run("validate", out).stdout, "")
            model = load(out)
            self.assertEqual(model["name"], "corners")
            self.assertEqual({k: model["encoder"][k] for k in ["name", "features"]}, CORNER_FEATURES)
            self.assertEqual(model["threshold"], 0.2)
            self.assertEqual(model["expected_length"], 20)
            self.assertEqual(model["symmetry"], "mirror")
            self.assertEqual(len(model["hmm"]["pi"]), 4)
            training = model["training"]
            self.assertEqual(training["algorithm"], "baum_welch")
            self.assertEqual(training["restarts"], 3)
            self.assertEqual(training["seed"], 4)
            self.assertEqual(training["data"], [seqs])
            self.assertEqual(training["mirror"]["base_states"], 2)
            self.assertEqual(training["pseudocounts"], {"pi": 0.0, "A": 0.0, "weights": 0.5})
            self.assertEqual(training["variance_floor"]["relative"], 0.01)
            self.assertEqual(len(training["variance_floor"]["applied"]), 2)
            seq = load(seqs)[0]
            mirrored = [[-row[0], row[1]] for row in seq]
            a, b = json.loads(run("score", out, write(tmp, "pair.json", [seq, mirrored])).stdout)["loglik"]
            self.assertTrue(close(a, b, 1e-9))

    def test_select_over_states_and_components(self):
        """--states 1:3 --select bic keeps the lowest BIC over every (N, K) and lists them all."""
        with tempfile.TemporaryDirectory() as tmp:
            seqs = sampled(tmp, TWO_STATES, 40, 25, 9)
            out = os.path.join(tmp, "picked.json")
            run("train", "--states", "1:3", "--components", "1:2", "--select", "bic", "--seed", "1",
                "--encoder", json.dumps(CORNER_FEATURES), seqs, "-o", out)
            selection = load(out)["training"]["selection"]
            self.assertEqual([(c["states"], c["components"]) for c in selection["candidates"]],
                             [(1, 1), (1, 2), (2, 1), (2, 2), (3, 1), (3, 2)])
            best = min(selection["candidates"], key=lambda c: c["bic"])
            self.assertEqual((selection["chosen_states"], selection["chosen_components"]),
                             (best["states"], best["components"]))
            self.assertEqual((best["states"], best["components"]), (2, 1))
            observations = 40 * 25
            for c in selection["candidates"]:
                n, k, d = c["states"], c["components"], 2
                self.assertEqual(c["parameters"], (n - 1) + n * (n - 1) + n * (k - 1 + 2 * k * d))
                self.assertTrue(close(c["bic"], -2 * c["loglik"] + c["parameters"] * math.log(observations)))
            summary = json.loads(run("score", "--summary", out, seqs).stdout)["summary"]
            self.assertTrue(close(summary["loglik"], best["loglik"], 1e-9))

    def test_init_runs_exactly_n_iterations(self):
        """--init on a density model runs n iterations: L_0 is the initial model's log-likelihood
        and L_n the written model's; a behavior model keeps its name and gets a training section."""
        with tempfile.TemporaryDirectory() as tmp:
            seqs = sampled(tmp, MIXTURE, 10, 12, 3)
            init = write(tmp, "init.json", MIXTURE)
            out = os.path.join(tmp, "five.json")
            run("train", "--init", init, "--iterations", "5", seqs, "-o", out)
            trained = load(out)
            history = trained["loglik_history"]
            self.assertEqual(len(history), 6)
            self.assertTrue(close(history[0], sum(loglik(MIXTURE, s) for s in load(seqs))))
            self.assertTrue(close(sum(json.loads(run("score", out, seqs).stdout)["loglik"]), history[-1]))
            frozen = os.path.join(tmp, "frozen.json")
            run("train", "--init", init, "--iterations", "2", "--freeze", "pi,emissions", seqs, "-o", frozen)
            self.assertEqual(load(frozen)["emissions"], MIXTURE["emissions"])
            self.assertEqual(load(frozen)["pi"], MIXTURE["pi"])
            corners = load(CORNERS)
            unmirrored = dict(corners)
            unmirrored.pop("symmetry")
            feature_seqs = write(tmp, "f.json", [[[90.0, 0.0], [85.0, 0.05], [-92.0, 0.0]]] * 3)
            out = os.path.join(tmp, "corners.json")
            run("train", "--init", write(tmp, "c.json", unmirrored), "--iterations", "2", feature_seqs, "-o", out)
            model = load(out)
            self.assertEqual(model["name"], "square_corners")
            self.assertEqual(model["training"]["iterations"], 2)
            self.assertEqual(run("validate", out).stdout, "")
            result = run("train", "--init", CORNERS, "--iterations", "2", feature_seqs, "-o", out, check=False)
            self.assertIn("is mirror-tied", result.stderr)

    def test_options_of_the_other_kind_are_refused(self):
        with tempfile.TemporaryDirectory() as tmp:
            features = write(tmp, "f.json", [[[1.0, 2.0], [2.0, 1.0]]] * 4)
            symbols = write(tmp, "s.json", [[0, 1, 1]] * 4)
            out = os.path.join(tmp, "o.json")
            external = '{"name":"external","channel":"test","alphabet_size":2}'
            cases = [
                (["--states", "2", "--components", "2", "--encoder", external, symbols],
                 "--components: is for density models (feature sequences), and this is a discrete model"),
                (["--states", "2", "--pseudocount-B", "1", features],
                 "--pseudocount-B: is for discrete models, and this is a density model"),
                (["--states", "2", "--freeze", "B", features],
                 "--freeze: \"B\" is not one of pi, A, emissions"),
                (["--states", "2", "--mirror", features], "--mirror: needs to know which features"),
                (["--states", "2", "--name", "x", features], "--name: makes a behavior model"),
                (["--states", "2", "--encoder", json.dumps(CORNER_FEATURES), symbols],
                 f"{symbols}: /0/0: expected a feature vector (an array of 2 numbers), found 0"),
                (["--states", "2", "--encoder", external, features],
                 f"{features}: /0/0: expected a symbol int >= 0, found a feature vector"),
                (["--states", "2", features, write(tmp, "d3.json", [[[1.0, 2.0, 3.0]]])],
                 "/0/0: a feature vector of 3 values, expected D = 2 (as in " + features + ")"),
                (["--states", "2", "--variance-floor", "-1", features],
                 "variance_floor/absolute"),
            ]
            for args, message in cases:
                result = run("train", *args, "-o", out, check=False)
                self.assertNotEqual(result.returncode, 0, args)
                self.assertIn(message, result.stderr, args)


def episode_lines(episode, agent_id, turns_deg, completed, t0):
    """An agent driving 2 s legs at 0.3 m/s, turning in place by each turn, then standing."""
    lines = [{"type": "episode", "episode": episode, "behavior": "zigzag", "t": t0}]
    t, x, y, heading = t0, 0.0, 0.0, 0.0

    def sample(speed):
        nonlocal t, x, y
        vx, vy = speed * math.cos(heading), speed * math.sin(heading)
        lines.append({"type": "track", "t": t, "episode": episode, "agent_id": agent_id,
                      "x": x, "y": y, "vx": vx, "vy": vy})
        x, y, t = x + 0.1 * vx, y + 0.1 * vy, t + 0.1

    for turn in [0.0] + list(turns_deg):
        heading += math.radians(turn)
        for _ in range(10):
            sample(0.0)
        for _ in range(20):
            sample(0.3)
    for _ in range(40):
        sample(0.0)
    lines.append({"type": "episode_end", "episode": episode, "completed": completed, "t": t})
    return lines, t


class Encode(unittest.TestCase):
    def recording(self, tmp):
        first, t = episode_lines(0, 1, [90, -120], True, 0.0)
        timed_out, t = episode_lines(1, 2, [60], False, t + 1.0)
        third, _ = episode_lines(2, 3, [-90], True, t + 1.0)
        path = os.path.join(tmp, "run.jsonl")
        with open(path, "w") as f:
            for line in first + timed_out + third:
                f.write(json.dumps(line) + "\n")
        return path

    def test_track_features_writes_feature_sequences(self):
        """One vector per settled turn: the turn (counter-clockwise positive), ln of the leg ratio
        (0 on the first turn; equal legs after), the leg's length (0.57-0.6 m: 2 s at 0.3 m/s,
        corner to corner) and duration (1.9-2 s)."""
        with tempfile.TemporaryDirectory() as tmp:
            path = self.recording(tmp)
            encoder = {"name": "track_features",
                       "features": ["turn_deg", "log_leg_ratio", "leg_length_m", "leg_duration_s"]}
            result = run("encode", path, "--encoder", json.dumps(encoder))
            self.assertIn("left out 1 track", result.stderr)
            sequences = json.loads(result.stdout)
            self.assertEqual([len(s) for s in sequences], [2, 1])
            for seq, turns in zip(sequences, [[90, -120], [-90]]):
                for row, turn in zip(seq, turns):
                    self.assertEqual(len(row), 4)
                    self.assertAlmostEqual(row[0], turn, places=9)
                    self.assertLess(abs(row[1]), 0.01)
                    self.assertTrue(0.56 <= row[2] <= 0.6, row)
                    self.assertTrue(1.85 <= row[3] <= 2.0, row)
            self.assertEqual(sequences[0][0][1], 0.0)  # the first turn has no earlier leg
            # The encoder of a density model: its two features, in its order; the output scores.
            out = os.path.join(tmp, "features.json")
            run("encode", path, "--model", CORNERS, "-o", out)
            features = load(out)
            self.assertEqual([[row[0] for row in s] for s in features],
                             [[row[0] for row in s] for s in sequences])
            self.assertEqual([len(row) for s in features for row in s], [2, 2, 2])
            scored = json.loads(run("score", CORNERS, out).stdout)["loglik"]
            corners = load(CORNERS)
            for a, seq in zip(scored, features):
                self.assertTrue(close(a, loglik(corners["hmm"], seq), 1e-12))

    def test_model_without_an_encoder_and_both_options(self):
        with tempfile.TemporaryDirectory() as tmp:
            path = self.recording(tmp)
            bare = write(tmp, "bare.json", TWO_STATES)
            result = run("encode", path, "--model", bare, check=False)
            self.assertEqual(result.stderr, f"augur: {bare}: /: a bare HMM has no encoder: give a "
                                            "behavior model, or --encoder [augur.cli.606]\n")
            result = run("encode", path, "--model", CORNERS, "--encoder", json.dumps(CORNER_FEATURES),
                         check=False)
            self.assertNotEqual(result.returncode, 0)
            self.assertIn("excludes", result.stderr)


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0]], verbosity=2)
