// worker_pool.hpp: the recognition threads; each owns one Shard and the agents that hash to it.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "config.hpp"
#include "counters.hpp"
#include "estimate.hpp"
#include "shard.hpp"
#include "spsc_queue.hpp"

namespace augur::server {

/// A fixed pool of workers. Agent ids are hashed to a worker, so one agent's inputs are
/// handled by one thread, in the order they were posted, and shards share nothing: no locks
/// on the hot path. Only one thread (the DDS ingest thread) may call post().
///
/// With `workers` = 0 there is one shard and no thread: post() handles each message at once
/// on the calling thread (one thread hop less per event, for latency on few cores), and the
/// caller must call expire_idle() periodically.
class WorkerPool {
 public:
  /// Each shard gets ceil(max_agents / workers) agents. Every shard publishes into `sink`,
  /// which must then be thread-safe.
  WorkerPool(const DaemonConfig& config, EstimateSink& sink);
  /// The same, shard i publishing into `sinks[i]` alone (one per shard: max(1, workers) of
  /// them), so that a sink is only ever called from its own worker's thread. After each message
  /// it handled, the shard's sink is flushed (EstimateSink::flush). Each worker's queue holds at
  /// most `queue_budget_bytes` of input (queued_bytes()), and at most 4096 messages.
  WorkerPool(const DaemonConfig& config, const std::vector<EstimateSink*>& sinks,
             std::size_t queue_budget_bytes = kQueueBudgetBytes);

  /// What all worker queues together may hold, in bytes of queued input (TrackInput and
  /// ObservationInput records): 128 MiB, about 1.9 million tracks, well below augurd's 1 GiB
  /// MemoryMax (packaging/augurd.service) beside the input readers' own history. Split evenly
  /// between the workers.
  static constexpr std::size_t kQueueBudgetBytes = std::size_t{128} << 20;
  /// The bytes a message counts against its worker's budget: its inputs' records.
  static std::size_t bytes_of(const ShardMessage& message);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  std::size_t size() const { return workers_.size(); }
  /// The worker that owns `agent_id`.
  std::size_t shard_of(std::uint64_t agent_id) const;
  /// Queues a message for one worker. Blocks while the worker's queue is full: while it holds
  /// 4096 messages, or while the message would take its queued input past the worker's byte
  /// budget (a message is always let into an empty queue, however large). Single producer only.
  void post(std::size_t worker, ShardMessage message);
  /// The bytes of input queued for `worker` and not yet handled (bytes_of each message).
  std::size_t queued_bytes(std::size_t worker) const {
    return workers_[worker]->queued_bytes.load(std::memory_order_relaxed);
  }
  /// True when no worker has input queued or in hand: a post() now returns at once.
  bool idle() const;
  /// From now on workers drop what is queued instead of scoring it, and post() returns at once
  /// without queueing: the producer, blocked on a full worker, is let go. The first half of
  /// stop(), called before the producer thread is joined so that it cannot wait on slow scoring.
  void discard_queued();
  /// Stops every worker, dropping what was queued and not yet handled. Idempotent.
  void stop();
  /// Inline mode only (workers = 0): drops idle agents; a no-op with worker threads.
  void expire_idle();

  const ShardCounters& counters(std::size_t worker) const { return *workers_[worker]->counters; }

  /// The first worker thread that has not come round its loop (it does at least every 250 ms
  /// when idle) for longer than `limit`: a hung model or plugin. Nothing in inline mode, where
  /// the ingest thread's own heartbeat covers the shard.
  std::optional<std::size_t> stalled_worker(std::chrono::steady_clock::duration limit) const;
  /// When the producer (the ingest thread) last made progress posting: a post() returned, or,
  /// while post() waits on a full queue, that queue's worker took a message from it (so a slow
  /// but working worker keeps a waiting producer alive; a producer stuck elsewhere does not
  /// count). Steady clock, ns; 0 before the first post.
  std::int64_t producer_progress_ns() const {
    return producer_progress_ns_.load(std::memory_order_relaxed);
  }

 private:
  struct Worker {
    EstimateSink* sink = nullptr;
    std::unique_ptr<ShardCounters> counters;
    std::unique_ptr<Shard> shard;
    std::unique_ptr<SpscQueue<ShardMessage>> queue;
    std::thread thread;
    std::atomic<std::int64_t> heartbeat_ns{0};  // steady clock, stamped by the worker each round
    std::atomic<std::size_t> queued_bytes{0};   // posted and not yet handled (bytes_of)
    std::mutex drained_mutex;                   // with `drained`: post() waits for room
    std::condition_variable drained;            // a message was handled: bytes freed
  };
  void run(Worker& worker, std::size_t index);
  static std::size_t shard_count(const DaemonConfig& config);

  AgentBudget agent_budget_;  ///< max_agents over every worker's shard (before them: outlives them)
  std::vector<std::unique_ptr<Worker>> workers_;
  std::size_t budget_per_worker_ = 0;
  std::atomic<bool> discarding_{false};     // set by discard_queued(): queued input is dropped
  std::atomic<int> producer_waits_on_{-1};  // the worker whose queue post() is pushing to
  std::atomic<std::int64_t> producer_progress_ns_{0};
  bool inline_ = false;
  bool stopped_ = false;
};

}  // namespace augur::server
