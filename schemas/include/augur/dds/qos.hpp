// qos.hpp: the QoS of every Augur topic, in one place (docs/protocol.md explains each choice).
#pragma once

#include <dds/dds.h>

#include <memory>

namespace augur::dds {

struct QosDeleter {
  void operator()(dds_qos_t* qos) const { dds_delete_qos(qos); }
};
using Qos = std::unique_ptr<dds_qos_t, QosDeleter>;

/// Tracks and observations (in): reliable, volatile, keep-all within 4096 samples, writes block
/// up to 1 s: a daemon that falls behind slows the publisher down instead of losing frames.
Qos input_stream_qos();
/// Likelihoods (out): reliable, volatile, keep-last 16384. Deep enough that a subscriber that
/// keeps up loses nothing in bursts (Cyclone throttles the writer on unacknowledged bytes
/// before the depth is reached); a dead subscriber costs memory, never a stall.
Qos estimate_writer_qos();
/// Likelihood arrays (out): reliable, volatile, keep-last 1024 arrays. As the estimates, but
/// counted in input messages (one array per worker per message): 1024 messages are 10 s of a
/// 100 Hz sensor and longer at the highest rates measured (docs/protocol.md), and a dead
/// subscriber holds at most that many arrays, never a stall.
Qos estimate_array_writer_qos();
/// Detections (out, augurd) and truth segments (out, augur-sim): reliable, volatile, keep-last
/// 4096. Rare (a few per behavior instance) and each one matters to a scorer, so deep enough that
/// no reader that keeps up ever loses one; a dead reader costs memory, never a stall.
Qos event_writer_qos();
/// Readers of likelihoods (either form) that must not lose a sample (benchmarks, recorders):
/// reliable keep-all.
Qos lossless_reader_qos();
/// Models and status (out): reliable, transient-local, keep-last 1: a late joiner gets the
/// whole current catalogue (or the latest status) at once.
Qos latest_state_qos();
/// The simulator's sensor streams (tracks, scan, ground truth) as it writes them: reliable,
/// volatile, keep-last 10. Reliable so that both reliable and best-effort readers match; keep-last
/// so that a slow reader loses old frames rather than stalling the simulation.
Qos sensor_writer_qos();
/// Control request and reply: reliable, volatile, keep-last 64.
Qos control_qos();
/// ROS 2's sensor-data profile (rmw_qos_profile_sensor_data) as a ROS node publishes tracks with
/// it: best effort, volatile, keep-last 5.
Qos ros2_sensor_data_qos();
/// augurd's second reader of each input topic, the one that matches best-effort publishers:
/// best effort, volatile, keep-last 64 (a daemon that falls behind loses the oldest frames of a
/// best-effort source, as that source chose; reliable sources keep back-pressure on the other).
Qos best_effort_input_qos();
/// The shard heartbeat (internal, hot standby), writer and reader alike: best effort (a lost
/// heartbeat is replaced by the next one, never resent late), volatile, keep-last 1, and
/// liveliness MANUAL_BY_TOPIC with `lease`: the writer is alive while it writes at least once
/// per lease, and a reader's liveliness_changed status says when it stops.
Qos shard_heartbeat_qos(dds_duration_t lease);

}  // namespace augur::dds
