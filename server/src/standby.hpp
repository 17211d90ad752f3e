// standby.hpp: hot standby of a shard: the primary's heartbeat on DDS, the rule by which a
// standby takes over and yields, and the gate that holds back its writes (docs/protocol.md,
// "Hot standby").
#pragma once

#include <dds/dds.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "augur/dds/participant.hpp"
#include "config.hpp"
#include "reply_sink.hpp"

namespace augur::server {

/// Whether this instance may write estimates, detections and control replies now: always for a
/// primary; for a standby only while it is active (StandbyMonitor opens and closes it). Read by
/// every worker and the ingest thread; what it held back is counted by those who asked.
class WriteGate {
 public:
  bool open() const { return open_.load(std::memory_order_acquire); }
  void set_open(bool open) { open_.store(open, std::memory_order_release); }

 private:
  std::atomic<bool> open_{true};
};

/// The control replies of a standby: passed on to `replies` while the gate is open, else
/// dropped and counted (a passive standby still executes every request, a reset included, so
/// that its state stays the same as its primary's; only the primary answers).
class GatedReplySink : public ReplySink {
 public:
  GatedReplySink(ReplySink& replies, const WriteGate& gate) : replies_(replies), gate_(gate) {}
  void publish_reply(const std::string& client_id, std::uint64_t sequence_number, int status_code,
                     const std::string& message, const std::string& payload_json) override;
  std::uint64_t withheld() const { return withheld_.load(std::memory_order_relaxed); }

 private:
  ReplySink& replies_;
  const WriteGate& gate_;
  std::atomic<std::uint64_t> withheld_{0};
};

/// The standby's rule, apart from DDS and threads (tests drive it with made-up times).
///
/// A primary of the shard counts as alive while its last heartbeat is younger than the lease and
/// DDS has not reported its liveliness lost since (liveliness_changed with no writer alive). The
/// standby is *active* (writes) when no primary is alive and it has run for at least the start
/// grace (the lease plus 1 s, for discovery: a standby started beside a running primary sees it
/// before it could take over); it turns *passive* at the first heartbeat of a primary, whichever
/// instance. So two instances write together at most from a primary's first write that a client
/// sees to the standby's receipt of its next heartbeat: one heartbeat period (lease / 4) plus the
/// transport's delay, once the two can reach each other (docs/protocol.md has the bound).
class StandbyRule {
 public:
  using Clock = std::chrono::steady_clock;
  /// Running for this long after the lease before a fresh standby may take over.
  static constexpr Clock::duration kDiscoveryGrace = std::chrono::seconds(1);

  StandbyRule(Clock::duration lease, Clock::time_point started);

  /// A heartbeat of a primary of this shard, received at `now`: the standby yields at once.
  void heartbeat(Clock::time_point now, std::uint64_t instance_id);
  /// DDS's count of live heartbeat writers (liveliness_changed alive_count): a change from some
  /// to none ends the primary's life at once, before its last heartbeat is a lease old.
  void alive_writers(std::uint32_t count);
  /// Re-evaluates at `now` (takes over when the rule says so); returns whether active.
  bool update(Clock::time_point now);

  bool active() const { return active_; }
  std::uint64_t takeovers() const { return takeovers_; }
  std::uint64_t yields() const { return yields_; }
  /// Periods in which the standby and a primary may both have written: each one ended by a yield.
  std::uint64_t duplicate_windows() const { return yields_; }
  /// Yields to an instance other than the one the standby last saw before taking over (a
  /// restarted primary), as opposed to the same one coming back (a cut link, a stall).
  std::uint64_t yields_to_new_instance() const { return yields_to_new_instance_; }

 private:
  Clock::duration lease_;
  Clock::time_point may_take_over_from_;
  bool seen_heartbeat_ = false;
  Clock::time_point last_heartbeat_;
  std::uint64_t last_instance_ = 0;
  std::uint32_t alive_writers_ = 0;
  bool liveliness_lost_ = false;  // DDS said no writer alive, after the last heartbeat
  bool active_ = false;
  std::uint64_t takeovers_ = 0;
  std::uint64_t yields_ = 0;
  std::uint64_t yields_to_new_instance_ = 0;
};

/// The hot-standby side of one augurd instance, on DDS. A primary writes ShardHeartbeat_ on its
/// shard's heartbeat topic every lease / 4, from a thread of its own (liveliness MANUAL_BY_TOPIC:
/// each write asserts it). A standby reads that topic on a thread of its own, waking on
/// heartbeats, on liveliness_changed and at least every lease / 8, and opens or closes `gate`
/// by StandbyRule. Stops with its destructor.
class ShardFailover {
 public:
  /// @throws augur::Error [augur.dds.101] when a standby cannot create its reader (a primary
  ///         that cannot create its writer, e.g. DDS Security permissions without the topic,
  ///         logs a warning and runs without a heartbeat).
  ShardFailover(const dds::Participant& participant, const DaemonConfig& config, WriteGate& gate);
  ~ShardFailover();
  ShardFailover(const ShardFailover&) = delete;
  ShardFailover& operator=(const ShardFailover&) = delete;

  bool standby() const { return standby_; }
  bool active() const { return gate_.open(); }
  /// "primary", "standby/active" or "standby/passive".
  std::string role_text() const;
  /// For `augur stats`: role, active, lease and the counters of this side.
  nlohmann::json to_json() const;

 private:
  void run_primary();
  void run_standby();

  bool standby_ = false;
  InstanceShard shard_;
  std::chrono::nanoseconds lease_;
  WriteGate& gate_;
  std::uint64_t instance_id_ = 0;
  dds_entity_t writer_ = 0;
  dds_entity_t reader_ = 0;
  dds_entity_t waitset_ = 0;
  dds_entity_t wakeup_ = 0;
  std::mutex stop_mutex_;
  std::condition_variable stop_signal_;
  bool stop_ = false;
  std::thread thread_;

  std::atomic<std::uint64_t> heartbeats_sent_{0};
  std::atomic<std::uint64_t> heartbeats_received_{0};
  std::atomic<std::uint64_t> takeovers_{0};
  std::atomic<std::uint64_t> yields_{0};
  std::atomic<std::uint64_t> yields_to_new_instance_{0};
  std::atomic<std::uint32_t> live_primaries_{0};
};

}  // namespace augur::server
