"""test_online.py: augur.Client against a real augurd on loopback DDS (domains 144, 145, 157 and
189, used by no other test, and 200, shared with tests/server's record test and claimed as it claims
it): the catalogue, agents, query, reset, stats, watch() and publish_tracks(), agents() of more
agents than one reply of augurd can hold, stats() of two shards (one of them then stopped),
and watch() of the estimate arrays (augurd's
"estimate_topics": "array").
Expected values follow from the tracks sent (a square: one +90° corner, symbol 3, per leg) and
the model written here, scored by the plain forward recursion in NumPy."""
import contextlib
import fcntl
import json
import math
import os
import signal
import subprocess
import time

import numpy as np
import pytest

import augur

DOMAIN = 144
DOMAIN_WITHOUT_DAEMON = 145
DOMAIN_MANY_AGENTS = 189
DOMAIN_SHARDS = 157
DOMAIN_ARRAYS = 200  # EstimateArraySystem.RecordAndReplayCarryTheArrays uses it too
AGENT = 77


def random_rows(rng, rows, columns):
    values = rng.uniform(0.1, 1.0, size=(rows, columns))
    return values / values.sum(axis=1, keepdims=True)


@pytest.fixture
def square_model(tmp_path):
    rng = np.random.default_rng(51)
    pi, A, B = random_rows(rng, 1, 2)[0], random_rows(rng, 2, 2), random_rows(rng, 2, 12)
    model = augur.BehaviorModel("square", augur.HMM(pi, A, B), {"name": "heading_change"},
                                expected_length=4.0, threshold=0.5)
    models = tmp_path / "models"
    models.mkdir()
    model.save(str(models / "square.json"))
    return models, (pi, A, B)


@contextlib.contextmanager
def running_augurd(augurd_path, models, domain, log_path, extra_args=()):
    """augurd on `domain` while in the block; then SIGTERM (SIGKILL after 10 s)."""
    log = open(log_path, "w")
    process = subprocess.Popen([augurd_path, "--models", str(models), "--domain", str(domain),
                                *extra_args], stdout=log, stderr=subprocess.STDOUT)
    try:
        yield process
    finally:
        process.send_signal(signal.SIGTERM)
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
        log.close()


@pytest.fixture
def daemon(square_model, augurd_path, tmp_path):
    models, parameters = square_model
    # The episodes mode: one recogniser per agent, so the estimates are the prefixes 1..t.
    with running_augurd(augurd_path, models, DOMAIN, tmp_path / "augurd.log",
                        ["--recognition", "episodes"]):
        yield parameters


def forward_log_likelihood(pi, A, B, symbols):
    alpha = pi * B[:, symbols[0]]
    for symbol in symbols[1:]:
        alpha = (alpha @ A) * B[:, symbol]
    return math.log(alpha.sum())


def square_rows(agent, start):
    """Rows (t, agent_id, x, y, vx, vy): a square at 0.5 m/s and 20 Hz, counter-clockwise."""
    rows, t = [], start
    for leg in range(5):
        heading = leg * math.pi / 2
        for _ in range(80):
            rows.append((t, agent, 0.0, 0.0, 0.5 * math.cos(heading), 0.5 * math.sin(heading)))
            t += 0.05
    return np.array(rows)


def test_client_against_a_real_augurd(daemon):
    pi, A, B = daemon
    with augur.Client(domain=DOMAIN, timeout=15) as client:
        catalog = client.models()
        assert [(m["name"], m["status"], m["kind"]) for m in catalog["models"]] == \
            [("square", "loaded", "json")]
        assert catalog["models"][0]["error"] is None

        watch = client.watch(agent=AGENT, duration=30)
        # augurd reads tracks twice (a reliable and a sensor-data reader): wait for both.
        published = client.publish_tracks(square_rows(AGENT, 1000.0), subscribers=2, wait=10)
        assert published == {"published": 400, "tracks": 400}
        estimates = []
        for line in watch:
            assert set(line) == {"topic", "time_ns", "sample"}
            if line["topic"] == "likelihoods":
                estimates.append(line["sample"])
            if len(estimates) == 4:
                break
        watch.close()
        assert len(estimates) == 4
        for t, estimate in enumerate(estimates, start=1):
            assert estimate["agent_id"] == AGENT
            assert estimate["t"] == t and estimate["symbol"] == 3
            assert estimate["scores"][0]["model"] == "square"
            assert estimate["scores"][0]["log_p"] == pytest.approx(
                forward_log_likelihood(pi, A, B, [3] * t), abs=1e-9)

        # A second agent, as TrackArray dicts (the recording form).
        frames = [{"topic": "tracks", "time_ns": 0, "sample": {
            "header": {"stamp": {"sec": 2000 + k, "nanosec": 0}, "frame_id": "map"},
            "tracks": [{"agent_id": 78, "x": 0.0, "y": 0.0, "vx": 0.5, "vy": 0.0}]}}
            for k in range(3)] + [{"topic": "likelihoods", "sample": {}}]
        assert client.publish_tracks(frames) == {"published": 3, "tracks": 3}

        deadline = time.monotonic() + 15
        while time.monotonic() < deadline:
            agents = {agent["agent_id"]: agent for agent in client.agents()}
            if 78 in agents and client.stats()["tracks_received"] == 403:
                break
            time.sleep(0.1)
        assert set(agents) == {AGENT, 78}
        assert client.stats()["tracks_received"] == 403

        latest = client.query(AGENT)
        assert latest["agent_id"] == AGENT and latest["t"] == 4
        assert [e["agent_id"] for e in client.query(AGENT, every_encoder=True)] == [AGENT]

        reset = client.reset(AGENT)
        assert reset["agent_id"] == AGENT
        with pytest.raises(augur.ControlError) as raised:
            client.query(AGENT)
        assert raised.value.status_code == 3  # a new episode, no estimate yet
        with pytest.raises(augur.ControlError) as raised:
            client.query(12345)
        assert raised.value.status_code == 2
        assert "12345" in str(raised.value)


def test_no_daemon_is_a_timeout():
    with augur.Client(domain=DOMAIN_WITHOUT_DAEMON, timeout=0.5) as client:
        with pytest.raises(TimeoutError):
            client.models()
        with pytest.raises(TimeoutError):
            client.agents()
        assert list(client.watch(duration=0.3)) == []
        with pytest.raises(ValueError, match="frame 0 is not a TrackArray"):
            client.publish_tracks([{"header": {"stamp": {"sec": "one"}}, "tracks": []}])
        with pytest.raises(ValueError):
            client.publish_tracks(np.zeros((3, 5)))
        watch = client.watch()
    with pytest.raises(ValueError):
        client.stats()  # closed
    assert list(watch) == []  # its participant is gone: the iterator ends


def test_stats_of_two_shards_names_the_one_that_stopped(square_model, augurd_path, tmp_path):
    models, _ = square_model
    shard = lambda k: ["--recognition", "episodes", "--shard", f"{k}/2"]
    with running_augurd(augurd_path, models, DOMAIN_SHARDS, tmp_path / "shard0.log", shard(0)):
        with augur.Client(domain=DOMAIN_SHARDS, timeout=15) as client:
            with running_augurd(augurd_path, models, DOMAIN_SHARDS, tmp_path / "shard1.log",
                                shard(1)):
                deadline = time.monotonic() + 20
                stats = client.stats()
                while stats.get("missing_shards") != [] and time.monotonic() < deadline:
                    stats = client.stats()
                assert stats["shard_count"] == 2
                assert stats["missing_shards"] == []
                assert not stats["shard_counts_disagree"]
                assert [s["shard"]["index"] for s in stats["shards"]] == [0, 1]
                assert all("tracks_received" in s for s in stats["shards"])
        # Shard 1 is gone: the reply of shard 0, and shard 1 named as missing.
        with augur.Client(domain=DOMAIN_SHARDS, timeout=2) as client:
            stats = client.stats()
            assert stats["shard_count"] == 2
            assert stats["missing_shards"] == [1]
            assert [s["shard"]["index"] for s in stats["shards"]] == [0]


@pytest.fixture
def six_encoder_daemon(augurd_path, tmp_path):
    """augurd with six heading-change models of six encoders (their min_speed differs): every
    agent that sends tracks has six entries in list_agents."""
    rng = np.random.default_rng(61)
    models = tmp_path / "six_models"
    models.mkdir()
    for i in range(6):
        pi, A, B = random_rows(rng, 1, 2)[0], random_rows(rng, 2, 2), random_rows(rng, 2, 12)
        encoder = {"name": "heading_change", "min_speed": 0.05 + 0.01 * i}
        augur.BehaviorModel(f"model_{i}", augur.HMM(pi, A, B), encoder, expected_length=20.0,
                            threshold=0.5).save(str(models / f"model_{i}.json"))
    with running_augurd(augurd_path, models, DOMAIN_MANY_AGENTS, tmp_path / "augurd-many.log",
                        ["--max-agents", "8000"]):
        yield


def test_agents_follows_every_page(six_encoder_daemon):
    # 3,000 agents of six encoders: some 1.2 MB of JSON, more than augurd's 1 MiB sample limit
    # (one reply of every agent was refused with status 4), in pages of 64 KiB.
    agent_ids = sorted({5 + i * 7919 % 1000003 for i in range(3000)})
    rows = [(100.0 + 0.1 * frame, agent, 0.05 * frame, float(k), 0.5, 0.0)
            for frame in range(2) for k, agent in enumerate(agent_ids)]
    with augur.Client(domain=DOMAIN_MANY_AGENTS, timeout=15) as client:
        assert len(client.models()["models"]) == 6
        assert client.publish_tracks(np.array(rows), subscribers=2, wait=10) == \
            {"published": 2, "tracks": 6000}
        deadline = time.monotonic() + 30
        while client.stats()["agents"] < len(agent_ids) and time.monotonic() < deadline:
            time.sleep(0.2)
        agents = client.agents()
        assert [agent["agent_id"] for agent in agents] == agent_ids
        assert all(len(agent["encoders"]) == 6 for agent in agents)
        assert len(json.dumps(agents)) > 1 << 20
        assert client.stats()["agents_evicted"] == 0


@pytest.fixture
def arrays_domain():
    """DOMAIN_ARRAYS, claimed as the C++ system tests claim theirs (tests/server/system_support.hpp,
    claim_domain): the C++ test on the same domain, or a second test run on the machine, waits
    instead of sharing it."""
    with open(f"/tmp/augur-test-dds-domain-{DOMAIN_ARRAYS}.lock", "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        yield DOMAIN_ARRAYS


def watched_estimates(client, estimates):
    """A watch of AGENT's estimates only, from `estimates`; it ends after the four that
    square_rows gives (one per corner in the episodes mode)."""
    return client.watch(estimates=estimates, detections=False, agent=AGENT, count=4, duration=30)


def test_watch_reads_the_estimate_arrays(square_model, augurd_path, tmp_path, arrays_domain):
    models, (pi, A, B) = square_model
    # "both": each estimate on both topics; the array watch yields exactly the single one's lines.
    with running_augurd(augurd_path, models, arrays_domain, tmp_path / "augurd-both.log",
                        ["--recognition", "episodes", "--estimate-topics", "both"]):
        with augur.Client(domain=arrays_domain, timeout=15) as client:
            client.models()
            singles = watched_estimates(client, True)  # True is "single", as before
            from_arrays = watched_estimates(client, "array")
            assert client.publish_tracks(square_rows(AGENT, 1000.0), subscribers=3, wait=10) == \
                {"published": 400, "tracks": 400}
            single_lines, array_lines = list(singles), list(from_arrays)
    assert [line["topic"] for line in single_lines] == ["likelihoods"] * 4
    assert [line["topic"] for line in array_lines] == ["likelihoods"] * 4
    assert all(set(line) == {"topic", "time_ns", "sample"} for line in array_lines)
    single_estimates = [line["sample"] for line in single_lines]
    assert [line["sample"] for line in array_lines] == single_estimates

    # "array" only: the same estimates, as predicted, each array holding one (one per frame with
    # an event); augurd counts estimates once whichever topic carries them.
    with running_augurd(augurd_path, models, arrays_domain, tmp_path / "augurd-array.log",
                        ["--recognition", "episodes", "--estimate-topics", "array"]):
        with augur.Client(domain=arrays_domain, timeout=15) as client:
            client.models()
            from_arrays = watched_estimates(client, "array")
            assert client.publish_tracks(square_rows(AGENT, 1000.0), subscribers=3, wait=10) == \
                {"published": 400, "tracks": 400}
            array_lines = list(from_arrays)
            stats = client.stats()
    assert [line["topic"] for line in array_lines] == ["likelihoods"] * 4
    estimates = [line["sample"] for line in array_lines]
    assert estimates == single_estimates
    for t, estimate in enumerate(estimates, start=1):
        assert estimate["agent_id"] == AGENT and estimate["t"] == t and estimate["symbol"] == 3
        assert estimate["scores"][0]["log_p"] == pytest.approx(
            forward_log_likelihood(pi, A, B, [3] * t), abs=1e-9)
    assert stats["estimates_published"] == 4
    assert stats["estimate_arrays_published"] == 4


def test_watch_refuses_an_unknown_estimate_source():
    with augur.Client(domain=DOMAIN_WITHOUT_DAEMON, timeout=0.5) as client:
        with pytest.raises(ValueError, match="estimates must be 'single', 'array'"):
            client.watch(estimates="arrays")
        assert list(client.watch(estimates=False, detections=False, duration=0.2)) == []
