"""test_encoders.py: the track encoders over NumPy arrays, on squares driven here whose symbols
follow from the encoders' definitions (docs/model-format.md), the annotation-file reader, and the
JSON Lines recordings."""
import math

import numpy as np
import pytest

import augur

SPEED = 0.5
RATE_HZ = 20


def square(turn_deg, legs=5, samples_per_leg=80, still_after=0):
    """Rows (t, x, y, vx, vy) of a square driven at 0.5 m/s and 20 Hz, turning turn_deg at each
    corner, then standing still for still_after samples."""
    rows, x, y, t = [], 0.0, 0.0, 0.0
    for leg in range(legs):
        heading = math.radians(turn_deg * leg)
        vx, vy = SPEED * math.cos(heading), SPEED * math.sin(heading)
        for _ in range(samples_per_leg):
            rows.append((t, x, y, vx, vy))
            x, y, t = x + vx / RATE_HZ, y + vy / RATE_HZ, t + 1 / RATE_HZ
    for _ in range(still_after):
        rows.append((t, x, y, 0.0, 0.0))
        t += 1 / RATE_HZ
    return np.array(rows)


def test_heading_change_gives_the_turn_bin_of_each_corner():
    # 30° bins: +90° is bin 3, -90° bin 12 - 3 = 9.
    assert augur.encode(square(90), {"name": "heading_change"}).tolist() == [3, 3, 3, 3]
    assert augur.encode(square(-90), {"name": "heading_change"}).tolist() == [9, 9, 9, 9]
    assert augur.encode(square(120, legs=3), {"name": "heading_change"}).tolist() == [4, 4]


def test_turn_leg_ratio_and_the_stop_symbol():
    spec = {"name": "turn_leg_ratio", "leg_ratio_edges": [0.75, 1.33], "stop_time": 1.0}
    encoder = augur.Encoder(spec)
    # R = 2 edges + 2 = 4 symbols per turn bin, 12 bins, plus "stopped".
    assert encoder.alphabet_size == 12 * 4 + 1
    symbols = encoder.encode(square(90, still_after=40))
    # First corner: no earlier leg (ratio bin 0); then legs of equal length, ratio 1, between
    # the edges (ratio bin 1 + 1); then "stopped", the last symbol.
    assert symbols.tolist() == [3 * 4 + 0, 3 * 4 + 2, 3 * 4 + 2, 3 * 4 + 2, 48]


def test_events_tell_which_sample_emitted_and_the_legs_times():
    samples = square(90)
    symbols, events = augur.encode(samples, {"name": "heading_change"}, events=True)
    assert events.shape == (4, 3)
    for k, (row, leg_start, leg_end) in enumerate(events):
        corner_time = 4.0 * (k + 1)
        # The symbol comes once the new heading has settled, after the corner.
        assert corner_time < samples[int(row), 0] < corner_time + 1.5
        assert leg_end == pytest.approx(corner_time, abs=0.06)
        assert leg_start == pytest.approx(corner_time - 4.0, abs=0.06)


def test_observe_and_encode_keep_the_same_state():
    samples = square(90)
    encoder = augur.Encoder({"name": "heading_change"})
    one_by_one = [encoder.observe(*row) for row in samples]
    assert [s for s in one_by_one if s is not None] == [3, 3, 3, 3]
    encoder.reset()
    assert encoder.encode(samples[:200]).tolist() + encoder.encode(samples[200:]).tolist() == \
        [3, 3, 3, 3]
    assert encoder.spec["bin_width_deg"] == 30.0


def test_encoders_come_from_models_and_refuse_external_ones(data_dir):
    model = augur.load(str(data_dir / "models" / "valid" / "square.json"))
    assert augur.Encoder(model).alphabet_size == model.num_symbols
    with pytest.raises(ValueError):
        augur.Encoder({"name": "external", "channel": "c", "alphabet_size": 3})
    with pytest.raises(ValueError):
        augur.encode(np.zeros((3, 4)), {"name": "heading_change"})


def test_read_track_file_resamples_like_publish_tracks(tmp_path):
    path = tmp_path / "walk.trajnet"
    path.write_text("0,7,0.0,0.0\n10,7,1.0,0.0\n10,8,3.0,3.0\n20,7,1.0,1.0\n20,8,3.0,4.0\n")
    rows = augur.read_track_file(str(path), "trajnet", fps=10, hz=2)
    # Agent 7: t 0, 0.5, 1, 1.5, 2; agent 8 from t 1: 1, 1.5, 2.
    assert rows.shape == (8, 6)
    assert rows[:, 0].tolist() == [0, 0.5, 1, 1, 1.5, 1.5, 2, 2]
    at_one = {int(row[1]): row[2:] for row in rows if row[0] == 1.0}
    # Central differences over 1 s for agent 7, one-sided over 0.5 s for agent 8.
    np.testing.assert_allclose(at_one[7], [1.0, 0.0, 0.5, 0.5], atol=1e-12)
    np.testing.assert_allclose(at_one[8], [3.0, 3.0, 0.0, 1.0], atol=1e-12)
    path.write_text("0,7,0.0\n")
    with pytest.raises(augur.TrackFileError) as raised:
        augur.read_track_file(str(path), "trajnet", fps=10)
    assert str(raised.value).startswith(f"{path}:1:")


def test_recordings_round_trip_and_give_track_arrays(tmp_path):
    lines = [
        {"type": "episode", "t": 0.0, "episode": 0, "behavior": "square"},
        {"type": "track", "t": 0.1, "episode": 0, "agent_id": 4, "x": 1.0, "y": 2.0, "vx": 0.5,
         "vy": 0.0},
        {"type": "track", "t": 0.2, "episode": 0, "agent_id": 4, "x": 1.05, "y": 2.0, "vx": 0.5,
         "vy": 0.0},
        {"type": "episode_end", "t": 0.3, "episode": 0, "completed": True},
        {"topic": "tracks", "time_ns": 5, "sample": {
            "header": {"stamp": {"sec": 3, "nanosec": 500000000}, "frame_id": "map"},
            "tracks": [{"agent_id": 9, "x": 0.0, "y": 1.0, "vx": 0.0, "vy": 0.25}]}},
        {"topic": "likelihoods", "time_ns": 6, "sample": {"scores": [{"log_p": float("-inf")}]}},
    ]
    path = tmp_path / "session.jsonl"
    assert augur.write_recording(str(path), lines) == len(lines)
    read = augur.read_recording(str(path))
    assert read[:5] == lines[:5]
    assert read[5]["sample"]["scores"][0]["log_p"] is None  # -inf is written as null
    rows = augur.track_samples(read)
    np.testing.assert_allclose(rows, [[0.1, 4, 1.0, 2.0, 0.5, 0.0], [0.2, 4, 1.05, 2.0, 0.5, 0.0],
                                      [3.5, 9, 0.0, 1.0, 0.0, 0.25]])
    assert augur.track_samples(read, agent_id=9).shape == (1, 6)
    episodes = augur.episodes(read)
    assert len(episodes) == 1 and episodes[0]["completed"] and episodes[0]["behavior"] == "square"
    assert episodes[0]["tracks"][4].shape == (2, 5)
    path.write_text('{"ok": 1}\nnot json\n')
    with pytest.raises(ValueError, match=":2: not JSON"):
        augur.read_recording(str(path))
