#!/usr/bin/python3
"""encode_cli_test.py: `augur encode` on recordings written here by hand (augur-sim's JSON Lines).

Usage: encode_cli_test.py AUGUR_BINARY
The expected symbols follow from the geometry of the tracks written here, never from augur.
"""
import json
import math
import os
import subprocess
import sys
import tempfile
import unittest

AUGUR = sys.argv[1]


def episode_lines(episode, agent_id, turns_deg, completed, t0, stand=4.0):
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
        for _ in range(10):  # turning in place
            sample(0.0)
        for _ in range(20):
            sample(0.3)
    for _ in range(int(stand * 10)):
        sample(0.0)
    lines.append({"type": "episode_end", "episode": episode, "completed": completed, "t": t})
    return lines, t


class Encode(unittest.TestCase):
    def encode(self, lines, encoder):
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "run.jsonl")
            with open(path, "w") as f:
                for line in lines:
                    f.write(json.dumps(line) + "\n")
            result = subprocess.run([AUGUR, "encode", path, "--encoder", json.dumps(encoder)],
                                    capture_output=True, text=True, timeout=60)
            self.assertEqual(result.returncode, 0, result.stderr)
            return json.loads(result.stdout), result.stderr

    def test_episodes_that_did_not_complete_are_left_out(self):
        first, t = episode_lines(0, 1, [90, 90], True, 0.0)
        timed_out, t = episode_lines(1, 2, [-90, -90], False, t + 1.0)
        third, _ = episode_lines(2, 3, [120], True, t + 1.0)
        sequences, stderr = self.encode(first + timed_out + third, {"name": "heading_change"})
        self.assertEqual(sequences, [[3, 3], [4]])  # round(turn / 30) mod 12
        self.assertIn("left out 1 track", stderr)

    def test_stop_symbol_ends_each_sequence(self):
        lines, _ = episode_lines(0, 1, [90, -60], True, 0.0)
        sequences, _ = self.encode(lines, {"name": "heading_change", "stop_time": 3.0})
        self.assertEqual(sequences, [[3, 10, 12]])  # 12: "stopped", the last of M = 13

    def test_turn_leg_ratio_carries_the_ratio_of_the_legs(self):
        lines, _ = episode_lines(0, 1, [90, 90], True, 0.0)
        encoder = {"name": "turn_leg_ratio", "stop_time": 3.0, "leg_ratio_edges": [0.56, 0.8, 1.2, 1.83]}
        sequences, _ = self.encode(lines, encoder)
        # Equal legs: the first turn has no earlier leg (ratio bin 0), the second ratio 1 (bin 3);
        # symbol = turn_bin * 6 + ratio_bin, stop = 12 * 6.
        self.assertEqual(sequences, [[3 * 6 + 0, 3 * 6 + 3, 72]])

    def test_errors_have_their_own_ids(self):
        # A bad recording is augur.cli.607 (augur.cli.605 is the --weights file of `train`); an
        # encoder that does not read tracks is augur.cli.606.
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "run.jsonl")
            with open(path, "w") as f:
                f.write('{"type": "track", "t": 0.0}\n{"broken\n')
            for args, expected in [
                ([path, "--encoder", '{"name": "heading_change"}'], "run.jsonl: line 1: "),
                ([os.path.join(tmp, "missing.jsonl"), "--encoder", '{"name": "heading_change"}'],
                 "missing.jsonl"),
            ]:
                result = subprocess.run([AUGUR, "encode"] + args, capture_output=True, text=True,
                                        timeout=60)
                self.assertNotEqual(result.returncode, 0)
                self.assertIn(expected, result.stderr)
                self.assertIn("[augur.cli.607]", result.stderr)
            external = '{"name": "external", "channel": "x", "alphabet_size": 3}'
            result = subprocess.run([AUGUR, "encode", path, "--encoder", external],
                                    capture_output=True, text=True, timeout=60)
            self.assertIn("[augur.cli.606]", result.stderr)


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0]])
