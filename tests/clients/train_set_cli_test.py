#!/usr/bin/python3
"""train_set_cli_test.py: `augur train-set` on a behavior set of labelled tracks written here.

Usage: train_set_cli_test.py AUGUR_BINARY [AUGUR_SIM_BINARY]
With augur-sim, a small polygon set is also recorded and trained end to end.
Two behaviors, a square (equal legs: leg ratio 1) and an oblong (legs 2:1: ratios 0.5 and 2),
driven at random scales in both directions with noisy positions. What the tests expect follows
from that geometry and from the rules in docs/training.md, never from augur's output.
"""
import json
import math
import os
import random
import subprocess
import sys
import tempfile
import unittest

AUGUR = sys.argv[1]
SIMULATOR = (sys.argv[2] if len(sys.argv) > 2 else "") or None
ENCODER = {"name": "turn_leg_ratio", "stop_time": 3.0}
DENSITY_ENCODER = {"name": "track_features", "features": ["turn_deg", "log_leg_ratio"]}


def lap_lines(episode, behavior, legs, turn_deg, rng, t0):
    """One lap: legs (m) driven at 0.3 m/s, turning in place by turn_deg between them, then standing."""
    lines = [{"type": "episode", "episode": episode, "behavior": behavior, "t": t0}]
    t, x, y, heading = t0, 0.0, 0.0, rng.uniform(0, 2 * math.pi)

    def sample(speed):
        nonlocal t, x, y
        vx, vy = speed * math.cos(heading), speed * math.sin(heading)
        lines.append({"type": "track", "t": t, "episode": episode, "agent_id": episode + 1,
                      "x": x + rng.gauss(0, 0.005), "y": y + rng.gauss(0, 0.005), "vx": vx, "vy": vy})
        x, y, t = x + 0.1 * vx, y + 0.1 * vy, t + 0.1

    for k, leg in enumerate(legs):
        if k > 0:
            heading += math.radians(turn_deg)
            for _ in range(10):
                sample(0.0)
        for _ in range(int(round(leg / 0.03))):
            sample(0.3)
    for _ in range(40):
        sample(0.0)
    lines.append({"type": "episode_end", "episode": episode, "completed": True, "t": t})
    return lines, t + 1.0


def write_recording(path, behavior, sides, episodes, seed):
    rng = random.Random(seed)
    t = 0.0
    with open(path, "w") as f:
        for e in range(episodes):
            scale = rng.uniform(0.7, 1.3)
            legs = [side * scale for side in sides] * 2
            turn = 90.0 if e % 2 == 0 else -90.0  # both directions
            lines, t = lap_lines(e, behavior, legs, turn, rng, t)
            for line in lines:
                f.write(json.dumps(line) + "\n")


def run(*args):
    return subprocess.run([AUGUR, *args], capture_output=True, text=True, timeout=300)


class TrainSet(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        d = cls.tmp.name
        write_recording(os.path.join(d, "square.jsonl"), "square", [1.5, 1.5], 30, seed=11)
        write_recording(os.path.join(d, "oblong.jsonl"), "oblong", [2.0, 1.0], 30, seed=12)
        cls.set_path = os.path.join(d, "set.json")
        with open(cls.set_path, "w") as f:
            json.dump({"mirror_invariant": True, "behaviors": {
                "square": {"recordings": ["square.jsonl"]},
                "oblong": {"recordings": ["oblong.jsonl"]}}}, f)
        cls.out = os.path.join(d, "models")
        cls.result = run("train-set", "--behaviors", cls.set_path, "--encoder", json.dumps(ENCODER),
                         "-o", cls.out, "--restarts", "2")
        cls.models = {}
        if cls.result.returncode == 0:
            for name in ("square", "oblong"):
                with open(os.path.join(cls.out, name + ".json")) as f:
                    cls.models[name] = json.load(f)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_writes_a_valid_model_per_behavior(self):
        self.assertEqual(self.result.returncode, 0, self.result.stderr)
        paths = [os.path.join(self.out, n + ".json") for n in ("square", "oblong")]
        self.assertEqual(run("validate", *paths).returncode, 0)
        for name, model in self.models.items():
            self.assertEqual(model["name"], name)
            self.assertEqual(model["symmetry"], "mirror")
            self.assertEqual(model["training"]["data"]["recordings"],
                             [os.path.join(self.tmp.name, name + ".jsonl")])

    def test_leg_ratio_edges_separate_the_ratios_the_data_has(self):
        self.assertEqual(self.result.returncode, 0, self.result.stderr)
        edges = self.models["square"]["encoder"]["leg_ratio_edges"]
        self.assertEqual(edges, self.models["oblong"]["encoder"]["leg_ratio_edges"])
        # Ratios 0.5, 1 and 2 occur: an edge between each neighbouring pair, clear of both.
        self.assertTrue(any(0.55 < e < 0.9 for e in edges), edges)
        self.assertTrue(any(1.1 < e < 1.8 for e in edges), edges)
        self.assertIn("leg_ratio_edges", self.models["square"]["training"]["encoder_derived"])

    def test_states_stay_under_the_ceiling_the_data_sets(self):
        self.assertEqual(self.result.returncode, 0, self.result.stderr)
        for model in self.models.values():
            selection = model["training"]["selection"]
            ceiling = selection["ceiling"]["states"]
            self.assertLessEqual(selection["chosen_states"], ceiling)
            self.assertEqual([c["states"] for c in selection["candidates"]], list(range(2, ceiling + 1)))
            # The rule, recomputed from the counts it names.
            words = selection["ceiling"]["rule"].split()
            used = int(words[words.index("symbols") - 1])
            observations = int(words[words.index("training") - 1])
            params = lambda n: n * (n - 1) + n * (used - 1) + (n - 1)
            self.assertLessEqual(params(ceiling), observations)
            self.assertGreater(params(ceiling + 1), observations)
            # Mirror-tied: twice the base states.
            self.assertEqual(len(model["hmm"]["A"]), 2 * selection["chosen_states"])

    def test_each_model_prefers_its_own_behavior(self):
        self.assertEqual(self.result.returncode, 0, self.result.stderr)
        d = self.tmp.name
        for behavior, sides in (("square", [1.5, 1.5]), ("oblong", [2.0, 1.0])):
            fresh = os.path.join(d, f"fresh-{behavior}.jsonl")
            write_recording(fresh, behavior, sides, 6, seed=99)
            seqs = os.path.join(d, f"fresh-{behavior}.json")
            encoder = json.dumps(self.models[behavior]["encoder"])
            self.assertEqual(run("encode", fresh, "--encoder", encoder, "-o", seqs).returncode, 0)
            scores = {}
            for name in ("square", "oblong"):
                out = run("score", os.path.join(self.out, name + ".json"), seqs)
                self.assertEqual(out.returncode, 0, out.stderr)
                scores[name] = [s if s is not None else -math.inf for s in json.loads(out.stdout)["loglik"]]
            other = "oblong" if behavior == "square" else "square"
            for own, theirs in zip(scores[behavior], scores[other]):
                self.assertGreater(own, theirs)

    def test_bad_sets_are_named(self):
        d = self.tmp.name
        bad = os.path.join(d, "bad.json")
        with open(bad, "w") as f:
            json.dump({"behaviors": {"square": {"recordings": ["square.jsonl"]}, "ghost": {}}}, f)
        out = run("train-set", "--behaviors", bad, "--encoder", json.dumps(ENCODER), "-o", os.path.join(d, "x"))
        self.assertEqual(out.returncode, 1)
        self.assertIn("/behaviors/ghost: give \"vertices\"", out.stderr)
        self.assertIn("[augur.cli.610]", out.stderr)
        # Tracks labelled otherwise: nothing to train on, said so.
        with open(bad, "w") as f:
            json.dump({"behaviors": {"circle": {"recordings": ["square.jsonl"]}}}, f)
        out = run("train-set", "--behaviors", bad, "--encoder", json.dumps(ENCODER), "-o", os.path.join(d, "x"))
        self.assertEqual(out.returncode, 1)
        self.assertIn("only 0 completed tracks", out.stderr)
        self.assertIn("[augur.cli.612]", out.stderr)


class TrainSetDensity(unittest.TestCase):
    """track_features: density models through the same pipeline, N and K selected."""

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        d = cls.tmp.name
        write_recording(os.path.join(d, "square.jsonl"), "square", [1.5, 1.5], 15, seed=21)
        write_recording(os.path.join(d, "oblong.jsonl"), "oblong", [2.0, 1.0], 15, seed=22)
        cls.set_path = os.path.join(d, "set.json")
        with open(cls.set_path, "w") as f:
            json.dump({"mirror_invariant": True, "behaviors": {
                "square": {"recordings": ["square.jsonl"]},
                "oblong": {"recordings": ["oblong.jsonl"]}}}, f)
        cls.out = os.path.join(d, "models")
        cls.result = run("train-set", "--behaviors", cls.set_path, "--encoder",
                         json.dumps(DENSITY_ENCODER), "-o", cls.out, "--restarts", "2",
                         "--max-states", "3")
        cls.models = {}
        if cls.result.returncode == 0:
            for name in ("square", "oblong"):
                with open(os.path.join(cls.out, name + ".json")) as f:
                    cls.models[name] = json.load(f)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_writes_valid_mirror_tied_density_models(self):
        self.assertEqual(self.result.returncode, 0, self.result.stderr)
        paths = [os.path.join(self.out, n + ".json") for n in ("square", "oblong")]
        out = run("validate", *paths)
        self.assertEqual(out.returncode, 0, out.stdout + out.stderr)
        for name, model in self.models.items():
            self.assertEqual(model["name"], name)
            self.assertIn("emissions", model["hmm"])
            self.assertEqual(model["encoder"]["name"], "track_features")
            self.assertEqual(model["symmetry"], "mirror")
            training = model["training"]
            self.assertEqual(training["tool"], "augur train-set")
            self.assertEqual(training["behavior_set"], "set.json")
            self.assertIn("mirror", training)
            self.assertIn("threshold_rule", training)
            self.assertNotIn("encoder_derived", training)  # no edges for a feature encoder
            self.assertEqual(len(training["variance_floor"]["applied"]), 2)
            self.assertGreater(model["threshold"], 0.0)
            self.assertLessEqual(model["threshold"], 1.0)

    def test_selection_lists_states_and_components_under_the_ceiling(self):
        self.assertEqual(self.result.returncode, 0, self.result.stderr)
        for model in self.models.values():
            selection = model["training"]["selection"]
            ceiling = selection["ceiling"]
            n_max, k, d = ceiling["states"], ceiling["components"], ceiling["dimensions"]
            self.assertEqual((k, d), (2, 2))  # --components 1:2 (the default), two features
            params = lambda n: n * (n - 1) + (n - 1) + n * (k - 1 + 2 * k * d)
            self.assertLessEqual(params(n_max), ceiling["observations"])
            if n_max < 3:
                self.assertGreater(params(n_max + 1), ceiling["observations"])
            pairs = [(c["states"], c["components"]) for c in selection["candidates"]]
            self.assertEqual(pairs, [(n, kk) for n in range(2, n_max + 1) for kk in (1, 2)])
            self.assertIn((selection["chosen_states"], selection["chosen_components"]), pairs)
            # Mirror-tied: twice the base states; each state has the chosen K Gaussians and,
            # with the default heavy tails (weight 0.1, scale 10), their K tails after them.
            self.assertEqual(len(model["hmm"]["A"]), 2 * selection["chosen_states"])
            tails = model["training"]["heavy_tails"]
            self.assertEqual((tails["weight"], tails["scale"]), (0.1, 10.0))
            k = selection["chosen_components"]
            for emission in model["hmm"]["emissions"]:
                self.assertEqual(len(emission["weights"]), 2 * k)
                for c in range(k):
                    w, w_tail = emission["weights"][c], emission["weights"][k + c]
                    self.assertAlmostEqual(w_tail * 0.9, w * 0.1, delta=1e-12)
                    self.assertEqual(emission["means"][k + c], emission["means"][c])
                    for v, v_tail in zip(emission["variances"][c], emission["variances"][k + c]):
                        self.assertAlmostEqual(v_tail / v, 100.0, delta=1e-9)

    def test_each_model_scores_its_own_fresh_laps_higher_on_average(self):
        self.assertEqual(self.result.returncode, 0, self.result.stderr)
        d = self.tmp.name
        for behavior, sides in (("square", [1.5, 1.5]), ("oblong", [2.0, 1.0])):
            fresh = os.path.join(d, f"fresh-{behavior}.jsonl")
            write_recording(fresh, behavior, sides, 6, seed=98)
            seqs = os.path.join(d, f"fresh-{behavior}.json")
            encoder = json.dumps(self.models[behavior]["encoder"])
            out = run("encode", fresh, "--encoder", encoder, "-o", seqs)
            self.assertEqual(out.returncode, 0, out.stderr)
            mean = {}
            for name in ("square", "oblong"):
                out = run("score", os.path.join(self.out, name + ".json"), seqs)
                self.assertEqual(out.returncode, 0, out.stderr)
                scores = [s if s is not None else -1e300 for s in json.loads(out.stdout)["loglik"]]
                mean[name] = sum(scores) / len(scores)
            other = "oblong" if behavior == "square" else "square"
            self.assertGreater(mean[behavior], mean[other], mean)

    def test_components_are_refused_for_a_discrete_encoder(self):
        out = run("train-set", "--behaviors", self.set_path, "--encoder", json.dumps(ENCODER),
                  "-o", os.path.join(self.tmp.name, "x"), "--components", "2")
        self.assertNotEqual(out.returncode, 0)
        self.assertIn("--components", out.stderr)
        out = run("train-set", "--behaviors", self.set_path, "--encoder", json.dumps(ENCODER),
                  "-o", os.path.join(self.tmp.name, "x"), "--tail-weight", "0.2")
        self.assertNotEqual(out.returncode, 0)
        self.assertIn("--tail-weight", out.stderr)
        out = run("train-set", "--behaviors", self.set_path, "--encoder", json.dumps(ENCODER),
                  "-o", os.path.join(self.tmp.name, "x"), "--tail-weight", "1")
        self.assertNotEqual(out.returncode, 0)
        self.assertIn("tail weight 1 is not in [0, 1)", out.stderr)


@unittest.skipIf(SIMULATOR is None, "needs the augur-sim binary")
class TrainSetFromPolygons(unittest.TestCase):
    def test_records_with_augur_sim_on_the_training_runs_given(self):
        with tempfile.TemporaryDirectory() as d:
            set_path = os.path.join(d, "polygons.json")
            with open(set_path, "w") as f:
                json.dump({"behaviors": {"triangle": {"vertices": [[0, 0], [3, 0], [1.5, 2.5981]]},
                                         "rectangle": {"vertices": [[0, 0], [3, 0], [3, 1.5], [0, 1.5]]}}}, f)
            out = os.path.join(d, "models")
            result = run("train-set", "--behaviors", set_path, "--encoder", json.dumps(ENCODER), "-o", out,
                         "--simulator", SIMULATOR, "--record", "paper:9001", "--episodes", "10",
                         "--restarts", "1", "--max-states", "4", "--recordings", os.path.join(d, "rec"))
            self.assertEqual(result.returncode, 0, result.stderr)
            for name in ("triangle", "rectangle"):
                with open(os.path.join(out, name + ".json")) as f:
                    model = json.load(f)
                data = model["training"]["data"]
                self.assertEqual(data["simulator"], "augur-sim record")
                self.assertEqual(data["runs"], [{"setting": "paper", "seed": 9001}])
                self.assertEqual(data["recordings"], [f"{name}-paper-9001.jsonl"])
                self.assertTrue(os.path.exists(os.path.join(d, "rec", f"{name}-paper-9001.jsonl")))
                self.assertEqual(model["training"]["sequences"], 10)
            # The triangle's legs are all equal and the rectangle's alternate 1:2: edges split them.
            edges = model["encoder"]["leg_ratio_edges"]
            self.assertTrue(any(0.55 < e < 0.9 for e in edges), edges)
            self.assertTrue(any(1.1 < e < 1.8 for e in edges), edges)

    def test_a_simulator_that_cannot_start_is_named(self):
        with tempfile.TemporaryDirectory() as d:
            set_path = os.path.join(d, "polygons.json")
            with open(set_path, "w") as f:
                json.dump({"behaviors": {"triangle": {"vertices": [[0, 0], [3, 0], [1.5, 2.5981]]}}}, f)
            missing = os.path.join(d, "no-such-augur-sim")
            result = run("train-set", "--behaviors", set_path, "--encoder", json.dumps(ENCODER),
                         "-o", os.path.join(d, "m"), "--simulator", missing)
            self.assertEqual(result.returncode, 1)
            self.assertIn(missing, result.stderr)
            self.assertIn("[augur.cli.611]", result.stderr)


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0]])
