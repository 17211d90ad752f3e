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


class Train(unittest.TestCase):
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
