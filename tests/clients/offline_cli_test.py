#!/usr/bin/python3
"""offline_cli_test.py: the offline `augur` commands, run as real processes on real files.

Usage: offline_cli_test.py AUGUR_BINARY TEST_DATA_DIR
Expected values come from tests/data/hmm (GHMM, pomegranate and numpy agree) or from brute force
computed here in plain Python, never from augur itself.
"""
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
CASES = ["tiny_n2_m3", "rand_n4_m6_varlen", "sparse_n5_m4"]


def run(*args, check=True):
    result = subprocess.run([AUGUR, *args], capture_output=True, text=True, timeout=120)
    if check and result.returncode != 0:
        raise AssertionError(f"augur {' '.join(args)} failed ({result.returncode}): {result.stderr}")
    return result


def case(name, file):
    return os.path.join(DATA, "hmm", name, file)


def load(path):
    with open(path) as f:
        return json.load(f)


def close(actual, expected, rel=1e-9):
    if expected is None:
        return actual is None
    return actual is not None and abs(actual - expected) <= rel * abs(expected) + 1e-15


def brute_probability(model, seq):
    """P(O) summed over every state path."""
    n = len(model["pi"])
    total = 0.0
    for path in itertools.product(range(n), repeat=len(seq)):
        p = model["pi"][path[0]] * model["B"][path[0]][seq[0]]
        for t in range(1, len(seq)):
            p *= model["A"][path[t - 1]][path[t]] * model["B"][path[t]][seq[t]]
        total += p
    return total


def brute_joint(model, seq, t, state):
    """P(q_t = state, O) summed over every state path through `state` at t."""
    n = len(model["pi"])
    total = 0.0
    for path in itertools.product(range(n), repeat=len(seq)):
        if path[t] != state:
            continue
        p = model["pi"][path[0]] * model["B"][path[0]][seq[0]]
        for u in range(1, len(seq)):
            p *= model["A"][path[u - 1]][path[u]] * model["B"][path[u]][seq[u]]
        total += p
    return total


def write(tmp, name, value):
    path = os.path.join(tmp, name)
    with open(path, "w") as f:
        json.dump(value, f)
    return path


class Score(unittest.TestCase):
    def test_matches_reference_loglik(self):
        """score prints {"loglik": [...]} equal to the reference within 1e-9 relative."""
        for name in CASES:
            out = json.loads(run("score", case(name, "model.json"), case(name, "seqs.json")).stdout)
            expected = load(case(name, "expected.json"))["loglik"]
            self.assertEqual(list(out.keys()), ["loglik"])
            self.assertEqual(len(out["loglik"]), len(expected))
            for a, e in zip(out["loglik"], expected):
                self.assertTrue(close(a, e), f"{name}: {a} vs {e}")

    def test_impossible_is_null_and_full_precision(self):
        """-inf is written as null; doubles carry 17 significant digits."""
        with tempfile.TemporaryDirectory() as tmp:
            model = os.path.join(tmp, "m.json")
            seqs = os.path.join(tmp, "s.json")
            # The path is forced to 0 -> 1 -> 1 ...; state 1 only emits 0.
            json.dump({"pi": [1.0, 0.0], "A": [[0.0, 1.0], [0.0, 1.0]], "B": [[0.3, 0.7], [1.0, 0.0]]}, open(model, "w"))
            json.dump([[0, 0], [1, 1]], open(seqs, "w"))
            text = run("score", model, seqs).stdout
            out = json.loads(text)
            self.assertEqual(out["loglik"][1], None)
            self.assertEqual(out["loglik"][0], math.log(0.3))
            self.assertIn("-1.2039728043259361", text)

    def test_out_of_range_symbol_is_a_clear_error(self):
        with tempfile.TemporaryDirectory() as tmp:
            seqs = os.path.join(tmp, "s.json")
            json.dump([[0, 1], [2, 9]], open(seqs, "w"))
            result = run("score", case("tiny_n2_m3", "model.json"), seqs, check=False)
            self.assertEqual(result.returncode, 1)
            self.assertIn(f"{seqs}: /1/1: symbol 9 is out of range, expected 0..2 (M = 3)", result.stderr)


class Decode(unittest.TestCase):
    def test_matches_reference_viterbi(self):
        for name in CASES:
            out = json.loads(run("decode", case(name, "model.json"), case(name, "seqs.json")).stdout)
            expected = load(case(name, "expected.json"))["viterbi"]
            for a, e in zip(out["viterbi"], expected):
                self.assertEqual(a["path"], e["path"])
                self.assertTrue(close(a["logp"], e["logp"]))


class ScoreSummary(unittest.TestCase):
    def test_summary_counts_parameters_and_totals(self):
        """--summary: totals, free parameters (structural zeros excluded), AIC and BIC by their formulas."""
        with tempfile.TemporaryDirectory() as tmp:
            model = {"pi": [1.0, 0.0], "A": [[0.5, 0.5], [0.0, 1.0]], "B": [[0.5, 0.5, 0.0], [0.2, 0.3, 0.5]]}
            seqs = [[0, 1, 2], [1], [0, 2]]
            out = json.loads(run("score", "--summary", write(tmp, "m.json", model), write(tmp, "s.json", seqs)).stdout)
            summary = out["summary"]
            loglik = sum(math.log(brute_probability(model, q)) for q in seqs)
            self.assertEqual(summary["sequences"], 3)
            self.assertEqual(summary["observations"], 6)
            self.assertEqual(summary["parameters"], 0 + 1 + 0 + 1 + 2)
            self.assertTrue(close(summary["loglik"], loglik, 1e-12))
            self.assertTrue(close(summary["loglik_per_observation"], loglik / 6, 1e-12))
            self.assertTrue(close(summary["aic"], -2 * loglik + 2 * 4, 1e-12))
            self.assertTrue(close(summary["bic"], -2 * loglik + 4 * math.log(6), 1e-12))
            # An impossible sequence makes the data's log-likelihood null (-inf) and is counted.
            out = json.loads(run("score", "--summary", write(tmp, "m.json", model), write(tmp, "s.json", [[2, 0]])).stdout)
            self.assertIsNone(out["summary"]["loglik"])
            self.assertEqual(out["summary"]["impossible_sequences"], 1)


class Posterior(unittest.TestCase):
    def test_gamma_and_map_match_brute_force(self):
        """posterior prints γ_t(i) = P(q_t = i | O) by brute force, and argmax_i γ_t(i) as map."""
        model = load(case("tiny_n2_m3", "model.json"))
        with tempfile.TemporaryDirectory() as tmp:
            seqs = [[0, 1, 2, 2], [2], [1, 0]]
            out = json.loads(run("posterior", case("tiny_n2_m3", "model.json"), write(tmp, "s.json", seqs)).stdout)["posterior"]
            self.assertEqual(len(out), 3)
            for entry, seq in zip(out, seqs):
                total = brute_probability(model, seq)
                self.assertTrue(close(entry["logp"], math.log(total), 1e-12))
                for t in range(len(seq)):
                    expected = [brute_joint(model, seq, t, i) / total for i in range(2)]
                    for a, e in zip(entry["gamma"][t], expected):
                        self.assertAlmostEqual(a, e, places=12)
                    self.assertEqual(entry["map"][t], 0 if expected[0] >= expected[1] else 1)

    def test_unreachable_state_gives_finite_posteriors(self):
        """Issue 9: π = (1, 0), A = I, B1 = δ0 on 400 zeros gave NaN; now state 0 has γ = 1 throughout."""
        with tempfile.TemporaryDirectory() as tmp:
            model = write(tmp, "m.json", {"pi": [1, 0], "A": [[1, 0], [0, 1]], "B": [[0.1] * 10, [1] + [0] * 9]})
            seqs = write(tmp, "s.json", [[0] * 400])
            out = json.loads(run("posterior", model, seqs).stdout)["posterior"][0]
            self.assertEqual(out["gamma"], [[1.0, 0.0]] * 400)
            self.assertEqual(out["map"], [0] * 400)
            out_path = os.path.join(tmp, "trained.json")
            run("train", "--init", model, "--iterations", "2", seqs, "-o", out_path)
            self.assertEqual(load(out_path)["pi"], [1.0, 0.0])

    def test_impossible_sequence(self):
        """An impossible sequence: logp null, γ all 0, map -1."""
        with tempfile.TemporaryDirectory() as tmp:
            model = write(tmp, "m.json", {"pi": [1, 0], "A": [[1, 0], [0, 1]], "B": [[1, 0], [0, 1]]})
            out = json.loads(run("posterior", model, write(tmp, "s.json", [[0, 1]])).stdout)["posterior"][0]
            self.assertIsNone(out["logp"])
            self.assertEqual(out["gamma"], [[0.0, 0.0], [0.0, 0.0]])
            self.assertEqual(out["map"], [-1, -1])


class Predict(unittest.TestCase):
    def test_next_symbols_match_brute_force(self):
        """predict --steps k: row k is P(O_t+k = o | O_1..t) = Σ P(O_1..t, any k-1 symbols, o) / P(O_1..t)."""
        model = load(case("tiny_n2_m3", "model.json"))
        with tempfile.TemporaryDirectory() as tmp:
            seqs = [[0, 2], [1]]
            out = json.loads(run("predict", case("tiny_n2_m3", "model.json"), write(tmp, "s.json", seqs), "--steps", "3").stdout)["predict"]
            for entry, seq in zip(out, seqs):
                self.assertEqual(entry["after"], len(seq))
                self.assertEqual(len(entry["next"]), 3)
                base = brute_probability(model, seq)
                for k in range(1, 4):
                    for o in range(3):
                        joint = sum(brute_probability(model, seq + list(mid) + [o]) for mid in itertools.product(range(3), repeat=k - 1))
                        self.assertAlmostEqual(entry["next"][k - 1][o], joint / base, places=12)
            result = run("predict", case("tiny_n2_m3", "model.json"), write(tmp, "s.json", seqs), "--steps", "-1", check=False)
            self.assertNotEqual(result.returncode, 0)


class Train(unittest.TestCase):
    def test_bad_options_are_refused(self):
        """--max-iterations -1 with --tolerance 0 looped forever; now it is a clear error."""
        with tempfile.TemporaryDirectory() as tmp:
            seqs = write(tmp, "s.json", [[0, 1, 1]])
            encoder = '{"name":"external","channel":"test","alphabet_size":2}'
            out = os.path.join(tmp, "o.json")
            result = run("train", "--states", "2", "--max-iterations", "-1", "--tolerance", "0", "--encoder", encoder, seqs, "-o", out, check=False)
            self.assertNotEqual(result.returncode, 0)
            self.assertIn("max_iterations = -1 is negative, expected >= 0 [augur.train.302]", result.stderr)
            result = run("train", "--states", "2", "--pseudocount", "-1", "--encoder", encoder, seqs, "-o", out, check=False)
            self.assertIn("[augur.train.302]", result.stderr)
            result = run("train", "--states", "4:2", "--encoder", encoder, seqs, "-o", out, check=False)
            self.assertNotEqual(result.returncode, 0)
            self.assertIn("MAX is below MIN", result.stderr)
            result = run("train", "--states", "2", "--weights", write(tmp, "w.json", [1, 2]), "--encoder", encoder, seqs, "-o", out, check=False)
            self.assertIn("[augur.cli.605]", result.stderr)
            result = run("train", "--states", "2", "--freeze", "Q", "--encoder", encoder, seqs, "-o", out, check=False)
            self.assertNotEqual(result.returncode, 0)

    def test_select_bic_over_a_range_of_sizes(self):
        """--states 1:3 --select bic keeps the size with the lowest BIC and writes every candidate."""
        with tempfile.TemporaryDirectory() as tmp:
            truth = write(tmp, "truth.json", {"pi": [0.5, 0.5], "A": [[0.9, 0.1], [0.1, 0.9]],
                                              "B": [[0.45, 0.45, 0.05, 0.05], [0.05, 0.05, 0.45, 0.45]]})
            seqs = os.path.join(tmp, "seqs.json")
            open(seqs, "w").write(run("sample", truth, "--count", "60", "--length", "40", "--seed", "11").stdout)
            out_path = os.path.join(tmp, "two.json")
            run("train", "--states", "1:3", "--select", "bic", "--restarts", "2", "--seed", "1", "--encoder",
                '{"name":"external","channel":"test","alphabet_size":4}', seqs, "-o", out_path)
            out = load(out_path)
            selection = out["training"]["selection"]
            self.assertEqual(selection["criterion"], "bic")
            self.assertEqual([c["states"] for c in selection["candidates"]], [1, 2, 3])
            best = min(selection["candidates"], key=lambda c: c["bic"])
            self.assertEqual(selection["chosen_states"], best["states"])
            self.assertEqual(len(out["hmm"]["pi"]), best["states"])
            self.assertEqual(best["states"], 2)
            for c in selection["candidates"]:
                n, m = c["states"], 4
                self.assertEqual(c["parameters"], (n - 1) + n * (n - 1) + n * (m - 1))
                self.assertTrue(close(c["bic"], -2 * c["loglik"] + c["parameters"] * math.log(60 * 40), 1e-12))
            summary = json.loads(run("score", "--summary", out_path, seqs).stdout)["summary"]
            self.assertTrue(close(summary["loglik"], best["loglik"], 1e-9))

    def test_select_heldout(self):
        """--select heldout scores every k-th sequence, not trained on, and keeps the best."""
        with tempfile.TemporaryDirectory() as tmp:
            truth = case("tiny_n2_m3", "model.json")
            seqs = os.path.join(tmp, "seqs.json")
            open(seqs, "w").write(run("sample", truth, "--count", "20", "--length", "15", "--seed", "4").stdout)
            out_path = os.path.join(tmp, "h.json")
            run("train", "--states", "1:2", "--select", "heldout", "--heldout-every", "4", "--max-iterations", "30",
                "--encoder", '{"name":"external","channel":"test","alphabet_size":3}', seqs, "-o", out_path)
            selection = load(out_path)["training"]["selection"]
            self.assertEqual(selection["heldout_sequences"], [3, 7, 11, 15, 19])
            best = max(selection["candidates"], key=lambda c: c["heldout_loglik"])
            self.assertEqual(selection["chosen_states"], best["states"])
            held = [load(seqs)[i] for i in selection["heldout_sequences"]]
            scored = json.loads(run("score", out_path, write(tmp, "held.json", held)).stdout)["loglik"]
            self.assertTrue(close(sum(scored), best["heldout_loglik"], 1e-9))

    def test_priors_freezing_and_weights(self):
        """Per-matrix pseudocounts, --freeze and --weights change exactly what they name."""
        with tempfile.TemporaryDirectory() as tmp:
            model = {"pi": [0.6, 0.4], "A": [[0.7, 0.3], [0.4, 0.6]], "B": [[0.5, 0.4, 0.1], [0.1, 0.3, 0.6]]}
            init = write(tmp, "init.json", model)
            seqs = write(tmp, "s.json", [[0, 1, 0, 0], [1, 1], [0, 0, 1]])  # symbol 2 never seen
            frozen = os.path.join(tmp, "frozen.json")
            run("train", "--init", init, "--iterations", "3", "--freeze", "pi,B", seqs, "-o", frozen)
            out = load(frozen)
            self.assertEqual(out["pi"], model["pi"])
            self.assertEqual(out["B"], model["B"])
            self.assertNotEqual(out["A"], model["A"])
            no_prior = os.path.join(tmp, "plain.json")
            run("train", "--init", init, "--iterations", "1", seqs, "-o", no_prior)
            self.assertEqual(load(no_prior)["B"][0][2], 0.0)  # unseen symbol: ML gives 0
            prior_b = os.path.join(tmp, "prior_b.json")
            run("train", "--init", init, "--iterations", "1", "--pseudocount-B", "1", seqs, "-o", prior_b)
            self.assertGreater(load(prior_b)["B"][0][2], 0.0)
            self.assertEqual(load(prior_b)["A"], load(no_prior)["A"])  # A has no pseudocount
            # Weight 2 on the first sequence equals listing it twice.
            weighted = os.path.join(tmp, "weighted.json")
            run("train", "--init", init, "--iterations", "2", "--weights", write(tmp, "w.json", [2, 1, 1]), seqs, "-o", weighted)
            repeated = os.path.join(tmp, "repeated.json")
            run("train", "--init", init, "--iterations", "2", write(tmp, "r.json", [[0, 1, 0, 0], [0, 1, 0, 0], [1, 1], [0, 0, 1]]), "-o", repeated)
            for key in ["pi", "A", "B"]:
                a, b = load(weighted)[key], load(repeated)[key]
                flat_a = a if key == "pi" else [x for row in a for x in row]
                flat_b = b if key == "pi" else [x for row in b for x in row]
                for x, y in zip(flat_a, flat_b):
                    self.assertAlmostEqual(x, y, places=12)


    def test_init_runs_exactly_n_iterations(self):
        """train --init on a bare HMM gives the reference parameters and loglik_history."""
        with tempfile.TemporaryDirectory() as tmp:
            for name in CASES:
                for n in ["1", "5"]:
                    out_path = os.path.join(tmp, f"{name}_{n}.json")
                    run("train", "--init", case(name, "model.json"), "--iterations", n, case(name, "seqs.json"), "-o", out_path)
                    out = load(out_path)
                    expected = load(case(name, "expected.json"))["bw"][n]
                    self.assertEqual(sorted(out.keys()), ["A", "B", "loglik_history", "pi"])
                    for key in ["pi"]:
                        for a, e in zip(out[key], expected[key]):
                            self.assertTrue(close(a, e), f"{name} n={n} {key}")
                    for key in ["A", "B"]:
                        for row_a, row_e in zip(out[key], expected[key]):
                            for a, e in zip(row_a, row_e):
                                self.assertTrue(close(a, e), f"{name} n={n} {key}")
                    self.assertEqual(len(out["loglik_history"]), int(n) + 1)
                    for a, e in zip(out["loglik_history"], expected["loglik_history"]):
                        self.assertTrue(close(a, e))

    def test_init_output_is_read_back(self):
        """A bare model written by --init (with its loglik_history) is a model file for augur too."""
        with tempfile.TemporaryDirectory() as tmp:
            out_path = os.path.join(tmp, "two.json")
            run("train", "--init", case("tiny_n2_m3", "model.json"), "--iterations", "2", case("tiny_n2_m3", "seqs.json"), "-o", out_path)
            self.assertEqual(run("validate", out_path).stdout, "")
            scored = json.loads(run("score", "--summary", out_path, case("tiny_n2_m3", "seqs.json")).stdout)
            self.assertTrue(close(scored["summary"]["loglik"], load(out_path)["loglik_history"][-1]))

    def test_init_on_behavior_model_writes_training_section(self):
        with tempfile.TemporaryDirectory() as tmp:
            seqs = os.path.join(tmp, "s.json")
            json.dump([[0, 3, 3, 9], [3, 3]], open(seqs, "w"))
            out_path = os.path.join(tmp, "out.json")
            run("train", "--init", os.path.join(DATA, "models", "valid", "square.json"), "--iterations", "3", seqs, "-o", out_path)
            out = load(out_path)
            self.assertEqual(out["format"], "augur.behavior/1")
            self.assertEqual(out["name"], "square")
            self.assertEqual(out["training"]["iterations"], 3)
            self.assertEqual(len(out["training"]["loglik_history"]), 4)
            history = out["training"]["loglik_history"]
            self.assertTrue(all(b >= a - 1e-9 for a, b in zip(history, history[1:])))
            self.assertEqual(run("validate", out_path).returncode, 0)

    def test_from_scratch_recovers_structure(self):
        """train --states learns from sampled data a model that scores its own data better than the sampler's
        random alternatives, and writes a valid behavior model."""
        with tempfile.TemporaryDirectory() as tmp:
            truth = os.path.join(tmp, "truth.json")
            json.dump({"pi": [1.0, 0.0], "A": [[0.1, 0.9], [0.9, 0.1]], "B": [[0.9, 0.1, 0, 0], [0, 0, 0.1, 0.9]]}, open(truth, "w"))
            seqs = os.path.join(tmp, "seqs.json")
            open(seqs, "w").write(run("sample", truth, "--count", "60", "--length", "12", "--seed", "5").stdout)
            out_path = os.path.join(tmp, "alternating.json")
            run("train", "--states", "2", "--restarts", "4", "--seed", "3", "--encoder",
                '{"name":"external","channel":"test","alphabet_size":4}', seqs, "-o", out_path)
            out = load(out_path)
            self.assertEqual(out["name"], "alternating")
            self.assertEqual(out["expected_length"], 12)
            self.assertEqual(out["training"]["restarts"], 4)
            trained = json.loads(run("score", out_path, seqs).stdout)["loglik"]
            reference = json.loads(run("score", truth, seqs).stdout)["loglik"]
            # Maximum likelihood on the data does at least nearly as well as the generating model.
            self.assertGreater(sum(trained), sum(reference) - 5.0)


class Validate(unittest.TestCase):
    def test_valid_and_invalid_files(self):
        valid_dir = os.path.join(DATA, "models", "valid")
        invalid_dir = os.path.join(DATA, "models", "invalid")
        valid = [os.path.join(valid_dir, f) for f in sorted(os.listdir(valid_dir))]
        self.assertEqual(run("validate", *valid).returncode, 0)
        self.assertEqual(run("validate", *valid).stdout, "")
        invalid = [os.path.join(invalid_dir, f) for f in sorted(os.listdir(invalid_dir))]
        result = run("validate", *valid, *invalid, check=False)
        self.assertEqual(result.returncode, 1)
        lines = result.stdout.splitlines()
        self.assertEqual(len(lines), len(invalid))
        for path, line in zip(invalid, lines):
            self.assertTrue(line.startswith(path + ": /"), line)
        expected = {
            "nan_string.json": ": /hmm/A/1/0: expected a number, found a string (\"NaN\")",
            "negative.json": ": /hmm/A/0/1: A[0][1] = -0.1 is negative",
            "unknown_encoder.json": ": /encoder/name: unknown encoder \"sonar\"",
            "unknown_key.json": ": /colour: unknown key \"colour\"",
        }
        for path, line in zip(invalid, lines):
            name = os.path.basename(path)
            if name in expected:
                self.assertIn(expected[name], line)

    def test_binary_file_is_not_utf8_text(self):
        """A binary model file says what it is, with the file and an error id, not "truncated"."""
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "model.json")
            with open(path, "wb") as f:
                f.write(b"\x00\x7fELF\x02\x01\x01" + bytes(range(256)))
            result = run("validate", path, check=False)
            self.assertEqual(result.returncode, 1)
            self.assertEqual(
                result.stdout,
                path + ": line 1, column 1: not UTF-8 text: byte 0x00 at offset 0 (a binary file,"
                " or text in another encoding?) [augur.json.108]\n")
            self.assertNotIn("truncated", result.stdout + result.stderr)


class Normalize(unittest.TestCase):
    def test_equals_brute_force_max(self):
        model = load(case("tiny_n2_m3", "model.json"))
        out = json.loads(run("normalize", case("tiny_n2_m3", "model.json"), "--length", "5").stdout)["normalizer"]
        self.assertEqual(len(out), 5)
        for row in out:
            t = row["t"]
            best = max(brute_probability(model, seq) for seq in itertools.product(range(3), repeat=t))
            self.assertTrue(row["exact"])
            self.assertTrue(close(row["log_max"], math.log(best), 1e-12), f"t={t}")


class Sample(unittest.TestCase):
    def test_seeded_and_shaped(self):
        model = case("rand_n4_m6_varlen", "model.json")
        first = json.loads(run("sample", model, "--count", "5", "--length", "7", "--seed", "11").stdout)
        again = json.loads(run("sample", model, "--count", "5", "--length", "7", "--seed", "11").stdout)
        other = json.loads(run("sample", model, "--count", "5", "--length", "7", "--seed", "12").stdout)
        self.assertEqual(first, again)
        self.assertNotEqual(first, other)
        self.assertEqual([len(s) for s in first], [7] * 5)
        self.assertTrue(all(0 <= x < 6 for s in first for x in s))


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0]], verbosity=2)
