"""recordings.py: the project's JSON Lines recordings as lists of dicts and NumPy arrays.

Two kinds of file share the format, one JSON object per line:
  - `augur record` (and Client.watch()): {"topic": "tracks" | "likelihoods" | "detections" | ...,
    "time_ns": ..., "sample": {...the message as the binding's JSON...}};
  - `augur-sim record`: {"type": "header" | "episode" | "truth" | "track" | "episode_end", ...}.
`augur publish-tracks` also reads bare TrackArray lines ({"header": ..., "tracks": [...]}).
Plain parsing only: no algorithm lives here.
"""
import json
import math

import numpy as np

__all__ = ["read_recording", "write_recording", "track_samples", "episodes"]


def read_recording(path):
    """Every line of a JSON Lines recording, as a list of dicts (blank lines skipped).

    A line that is not JSON raises ValueError naming the file and line.
    """
    lines = []
    with open(path, encoding="utf-8") as file:
        for number, text in enumerate(file, start=1):
            if not text.strip():
                continue
            try:
                lines.append(json.loads(text))
            except json.JSONDecodeError as error:
                raise ValueError(f"{path}:{number}: not JSON ({error.msg})") from None
    return lines


def _plain(value):
    """value with NumPy types as Python ones and non-finite floats as None (Augur writes -inf as
    null, since JSON has no infinities)."""
    if isinstance(value, dict):
        return {key: _plain(item) for key, item in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_plain(item) for item in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_recording(path, lines):
    """Writes dicts (recording lines, TrackArray dicts, ...) one per line; returns the count."""
    count = 0
    with open(path, "w", encoding="utf-8") as file:
        for line in lines:
            file.write(json.dumps(_plain(line), separators=(",", ":")) + "\n")
            count += 1
    return count


def _stamp_seconds(stamp):
    return stamp["sec"] + stamp["nanosec"] * 1e-9


def track_samples(lines, agent_id=None, episode=None):
    """The track samples of a recording as an n×6 float array of rows (t, agent_id, x, y, vx, vy)
    in file order: augur-sim "track" lines (t in simulated seconds), `augur record` "tracks"
    lines and bare TrackArray lines (t from the header stamp). agent_id keeps one agent; episode
    keeps one augur-sim episode. Columns 0 and 2..5 of one agent are what Encoder.encode() takes.
    """
    rows = []
    for line in lines:
        if line.get("type") == "track":
            if episode is not None and line.get("episode") != episode:
                continue
            frame_time = line["t"]
            tracks = [line]
        elif line.get("topic") == "tracks" or ("tracks" in line and "header" in line):
            frame = line["sample"] if "topic" in line else line
            frame_time = _stamp_seconds(frame["header"]["stamp"])
            tracks = frame["tracks"]
        else:
            continue
        for track in tracks:
            if agent_id is not None and track["agent_id"] != agent_id:
                continue
            rows.append((frame_time, track["agent_id"], track["x"], track["y"], track["vx"],
                         track["vy"]))
    return np.array(rows, dtype=float).reshape(-1, 6)


def episodes(lines):
    """augur-sim episodes: a list of dicts {"episode", "behavior", "completed", "tracks": {agent_id:
    n×5 array (t, x, y, vx, vy)}} in file order, as `augur encode` groups a recording (it encodes
    only completed episodes)."""
    found = {}
    for line in lines:
        kind = line.get("type")
        if kind == "episode":
            found[line["episode"]] = {"episode": line["episode"], "behavior": line.get("behavior", ""),
                                      "completed": False, "tracks": {}}
        elif kind == "episode_end" and line["episode"] in found:
            found[line["episode"]]["completed"] = bool(line.get("completed", False))
        elif kind == "track" and line["episode"] in found:
            tracks = found[line["episode"]]["tracks"]
            tracks.setdefault(line["agent_id"], []).append(
                (line["t"], line["x"], line["y"], line["vx"], line["vy"]))
    for entry in found.values():
        entry["tracks"] = {agent: np.array(rows, dtype=float).reshape(-1, 5)
                           for agent, rows in entry["tracks"].items()}
    return list(found.values())
