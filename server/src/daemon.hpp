// daemon.hpp: augurd's life cycle: registry, DDS endpoints, workers, ingest, status and signals.
#pragma once

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <deque>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include "augur/dds/participant.hpp"
#include "augur/registry/registry.hpp"
#include "config.hpp"
#include "control_service.hpp"
#include "dds_endpoints.hpp"
#include "input_admission.hpp"
#include "publication_sources.hpp"
#include "shard_watch.hpp"
#include "standby.hpp"
#include "systemd_notifier.hpp"
#include "track_intake.hpp"
#include "worker_pool.hpp"
#include "worker_publisher.hpp"

namespace augur::server {

/// The running daemon.
///
/// Threads: the main thread waits for signals synchronously (sigtimedwait; there are no
/// asynchronous handlers) and publishes status; one ingest thread waits on a DDS waitset for
/// tracks, observations, control requests and catalogue changes, and posts each worker its
/// agents' input; the workers score and publish estimates. With `workers` = 0 the ingest thread
/// scores the input itself. (One reader per worker was measured and dropped: Cyclone DDS 0.10.2
/// can deliver a sample twice to one of several readers of a writer, docs/protocol.md.)
///
/// @pre SIGTERM, SIGINT and SIGHUP are blocked in every thread (block_service_signals() before
///      any thread is started, DDS's included).
class Daemon {
 public:
  /// @throws augur::Error when the models directory or DDS cannot be set up.
  explicit Daemon(DaemonConfig config);
  ~Daemon();
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  /// Serves until SIGTERM or SIGINT; SIGHUP rescans the models directory. Returns the exit code.
  int run();

 private:
  /// What a wait of the ingest thread's waitset returned: the attach arguments of the triggered
  /// conditions (each reader's read condition carries the reader). Room for every attachment.
  struct Triggered {
    std::array<dds_attach_t, 16> attached{};
    int count = 0;
    bool has(dds_entity_t reader) const {
      return std::find(attached.begin(), attached.begin() + count,
                       static_cast<dds_attach_t>(reader)) != attached.begin() + count;
    }
  };
  void ingest_loop();
  Triggered wait_for_input();
  void enable_latency_trace();
  /// True when the ingest thread and every worker have come round their loops recently; else
  /// logs which one is stuck (once per stall) and returns false, so that no WATCHDOG=1 is sent
  /// and systemd restarts augurd.
  bool threads_progressing();
  /// Takes every track sample `intake`'s reader holds and posts its tracks to their workers (or
  /// scores them, inline).
  void take_tracks(TrackIntake& intake);
  /// Posts each worker's batch of `per_worker` to it (and empties them).
  void post_tracks(std::vector<TrackBatch>& per_worker);
  /// Takes the reader's observation samples (only the first one with `only_one`) and posts
  /// them to their workers.
  void take_observations(dds_entity_t reader, bool only_one = false);
  /// The input readers' data-available listener, on Cyclone's receive thread (`arg`: the
  /// Daemon): notes the delivery for the latency trace and calls take_on_listener.
  static void on_input_available(dds_entity_t reader, void* arg);
  /// Listener intake (config "listener_intake"): takes one sample of `reader` and does what
  /// the ingest thread would do with it, if the sample is small, no thread holds intake_mutex_,
  /// every worker is idle (so that posting cannot block the receive thread) and no catalogue
  /// is waiting to be handed out. Otherwise leaves it to the ingest thread.
  void take_on_listener(dds_entity_t reader);
  /// Sets the listener on the input readers (listener intake or the latency trace).
  void set_input_listeners();
  /// Ends listener intake: from now on the listener takes nothing (called before the ingest
  /// thread is joined and the workers are stopped).
  void close_listener_intake();
  void refresh_best_effort_writers();
  void take_requests_from(dds_entity_t reader, ControlService::Channel channel);
  /// Takes every control request and ROS 2 service call waiting, and serves the ready calls.
  void take_control_requests();
  /// Takes ROS 2 service calls into pending_service_calls_.
  void take_service_requests();
  /// Serves the pending calls whose client can get the reply now, or whose deadline has passed.
  void serve_ready_service_calls();
  /// A call of the ROS 2 service, copied out of its sample, until its client can get the reply.
  struct PendingServiceCall {
    std::string reply_to;   // the clientid in the client's USER_DATA (see service_client_ready)
    std::string client_id;  // service_client_id() of its header's client guid
    std::uint64_t sequence_number = 0;
    std::string command;
    std::uint64_t agent_id = 0;
    std::chrono::steady_clock::time_point deadline;  // served then, whether the client is ready
  };
  void serve_service_call(const PendingServiceCall& call);
  void distribute_catalog();
  StatusRecord collect_status();
  /// A sharded instance's watch of the other shards on rt/augur/status (nullopt unsharded, or
  /// where DDS refuses the reader: logged).
  std::optional<ShardWatch> start_shard_watch();
  /// With each status: reads the status samples that came, logs the shards that went down or
  /// came back, and keeps a shard-down notice on rt/augur/status for each one down (only while
  /// this instance serves its own shard).
  void announce_down_shards(ShardWatch& watch, ShardWatch::Clock::time_point now);
  /// Status periods (this instance's status_period_s) without a status from an instance serving
  /// a shard before that shard counts as down.
  static constexpr double kStatusPeriodsToDown = 3.0;
  /// "standby/active" or "standby/passive".
  std::string standby_role_text() const;
  nlohmann::json status_json();
  registry::Snapshot current_snapshot() const;

  DaemonConfig config_;
  std::chrono::steady_clock::time_point started_ = std::chrono::steady_clock::now();
  SystemdNotifier systemd_;
  std::unique_ptr<registry::ModelRegistry> registry_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<DaemonEndpoints> endpoints_;
  /// Open while this instance may write (always for a primary; config "standby").
  WriteGate write_gate_;
  std::unique_ptr<ShardFailover> failover_;  ///< the heartbeat (primary) or its reader (standby)
  std::vector<std::uint32_t> shards_down_;   ///< of this set, as the status loop last saw
  std::unique_ptr<GatedReplySink> replies_;  ///< control replies, through write_gate_
  std::vector<std::unique_ptr<WorkerPublisher>> publishers_;  ///< one per shard, in shard order
  std::unique_ptr<WorkerPool> pool_;
  /// The ingest thread's track readers: the reliable one and the best-effort one.
  std::unique_ptr<TrackIntake> reliable_tracks_;
  std::unique_ptr<TrackIntake> best_effort_tracks_;
  std::unique_ptr<ControlService> control_;
  dds_entity_t waitset_ = 0;
  dds_entity_t wakeup_ = 0;   // guard condition: catalogue changed or stop requested
  std::int64_t woke_ns_ = 0;  // latency trace: when the sample's taker woke (intake_mutex_)
  /// Held by whichever thread takes input and touches the shards through the pool: the ingest
  /// thread for each round of its loop, the listener for one sample. Posting (the pool's single
  /// producer) and inline scoring therefore never run on two threads at once.
  std::mutex intake_mutex_;
  bool listener_intake_open_ = false;  // intake_mutex_: the ingest thread has run its first round

  mutable std::mutex snapshot_mutex_;  // catalogue hand-over from the registry thread
  registry::Snapshot latest_snapshot_;
  std::atomic<bool> catalog_changed_{false};
  std::atomic<bool> stop_{false};
  InputCounters input_;  // every thread that takes input counts here
  /// Samples and requests dropped for their size, all kinds together.
  std::uint64_t oversized_inputs() const;
  std::uint64_t oversized_seen_ = 0;  // ingest thread: oversized_inputs() after the last trim
  std::thread ingest_;
  std::atomic<std::int64_t> ingest_heartbeat_ns_{0};  // steady clock, stamped each ingest round
  bool stall_reported_ = false;
  bool secured_ = false;  // augurd's participant runs with DDS Security (set once, at start)
  std::unique_ptr<PublicationSources> observation_sources_;  // the ingest thread's, observations
  std::deque<PendingServiceCall> pending_service_calls_;     // ingest thread only
  /// How long a service call waits for its client's reply reader to match.
  static constexpr std::chrono::milliseconds kServiceReplyWait{1000};
  /// Calls held at most; beyond it the oldest is served at once (memory stays bounded).
  static constexpr std::size_t kMaxPendingServiceCalls = 1024;

  // Rates, computed by the status publisher between two status samples.
  std::chrono::steady_clock::time_point last_status_time_ = started_;
  std::uint64_t last_tracks_ = 0;
  std::uint64_t last_estimates_ = 0;
};

/// Blocks SIGTERM, SIGINT and SIGHUP in the calling thread (and every thread it starts later).
void block_service_signals();

}  // namespace augur::server
