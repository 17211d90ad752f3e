// worker_pool.cpp: worker threads draining their queues into their shards.
#include "worker_pool.hpp"

#include <pthread.h>

#include <algorithm>
#include <chrono>
#include <stdexcept>
#include <string>

#include "agent_hash.hpp"

namespace augur::server {
namespace {
constexpr std::size_t kQueueCapacity = 4096;
constexpr auto kIdleSweepPeriod = std::chrono::milliseconds(250);

std::int64_t steady_ns(std::chrono::steady_clock::time_point when) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(when.time_since_epoch()).count();
}
}  // namespace

std::size_t WorkerPool::shard_count(const DaemonConfig& config) {
  return static_cast<std::size_t>(std::max(1, config.workers));
}

WorkerPool::WorkerPool(const DaemonConfig& config, EstimateSink& sink)
    : WorkerPool(config, std::vector<EstimateSink*>(shard_count(config), &sink)) {}

std::size_t WorkerPool::bytes_of(const ShardMessage& message) {
  if (const auto* batch = std::get_if<TrackBatch>(&message))
    return batch->tracks.size() * sizeof(TrackInput);
  if (const auto* observations = std::get_if<std::vector<ObservationInput>>(&message)) {
    std::size_t bytes = observations->size() * sizeof(ObservationInput);
    for (const auto& observation : *observations) bytes += observation.channel.capacity();
    return bytes;
  }
  return 0;  // catalogue updates and control tasks: few, and small
}

WorkerPool::WorkerPool(const DaemonConfig& config, const std::vector<EstimateSink*>& sinks,
                       std::size_t queue_budget_bytes)
    : agent_budget_(config.max_agents, static_cast<std::uint32_t>(shard_count(config))),
      inline_(config.workers == 0) {
  const auto count = static_cast<std::uint32_t>(shard_count(config));
  if (sinks.size() != count) throw std::invalid_argument("WorkerPool: one sink per shard");
  budget_per_worker_ = std::max<std::size_t>(1, queue_budget_bytes / count);
  for (std::uint32_t i = 0; i < count; ++i) {
    auto worker = std::make_unique<Worker>();
    worker->sink = sinks[i];
    worker->counters = std::make_unique<ShardCounters>();
    worker->shard = std::make_unique<Shard>(config, agent_budget_, *sinks[i], *worker->counters);
    if (!inline_) worker->queue = std::make_unique<SpscQueue<ShardMessage>>(kQueueCapacity);
    workers_.push_back(std::move(worker));
  }
  if (inline_) return;
  for (std::size_t i = 0; i < workers_.size(); ++i) {
    Worker* raw = workers_[i].get();
    raw->heartbeat_ns = steady_ns(std::chrono::steady_clock::now());
    raw->thread = std::thread([this, raw, i] { run(*raw, i); });
    // Named so that `top -H`, gdb and the watchdog's log line can tell the workers apart.
    pthread_setname_np(raw->thread.native_handle(), ("augur-worker-" + std::to_string(i)).c_str());
  }
}

WorkerPool::~WorkerPool() {
  stop();
}

bool WorkerPool::idle() const {
  for (const auto& worker : workers_) {
    if (worker->queued_bytes.load(std::memory_order_acquire) != 0) return false;
  }
  return true;
}

std::size_t WorkerPool::shard_of(std::uint64_t agent_id) const {
  return static_cast<std::size_t>(spread_agent_id(agent_id) % workers_.size());
}

void WorkerPool::post(std::size_t worker, ShardMessage message) {
  if (discarding_.load(std::memory_order_relaxed)) return;
  if (inline_) {
    if (stopped_) return;
    workers_[worker]->shard->handle(message, std::chrono::steady_clock::now());
    workers_[worker]->sink->flush();
    return;
  }
  producer_waits_on_.store(static_cast<int>(worker), std::memory_order_relaxed);
  Worker& target = *workers_[worker];
  const std::size_t bytes = bytes_of(message);
  if (bytes > 0) {
    // Room in bytes first (the worker frees it as it handles messages); an empty queue takes
    // any one message, so a message larger than the budget cannot wait forever.
    std::unique_lock<std::mutex> lock(target.drained_mutex);
    target.drained.wait(lock, [&] {
      const std::size_t queued = target.queued_bytes.load(std::memory_order_relaxed);
      return queued == 0 || queued + bytes <= budget_per_worker_ ||
             discarding_.load(std::memory_order_relaxed);
    });
  }
  target.queued_bytes.fetch_add(bytes, std::memory_order_relaxed);
  target.queue->push(std::move(message));
  producer_waits_on_.store(-1, std::memory_order_relaxed);
  producer_progress_ns_.store(steady_ns(std::chrono::steady_clock::now()),
                              std::memory_order_relaxed);
}

std::optional<std::size_t> WorkerPool::stalled_worker(
    std::chrono::steady_clock::duration limit) const {
  if (inline_ || stopped_) return std::nullopt;
  const std::int64_t oldest_allowed = steady_ns(std::chrono::steady_clock::now() - limit);
  for (std::size_t i = 0; i < workers_.size(); ++i) {
    if (workers_[i]->heartbeat_ns.load(std::memory_order_relaxed) < oldest_allowed) return i;
  }
  return std::nullopt;
}

void WorkerPool::expire_idle() {
  if (!inline_) return;
  workers_.front()->shard->expire_idle(std::chrono::steady_clock::now());
  workers_.front()->sink->flush();
}

void WorkerPool::discard_queued() {
  // What is still queued is dropped, not scored: an overloaded augurd stops at once instead of
  // working through thousands of queued frames first.
  discarding_.store(true, std::memory_order_relaxed);
  for (auto& worker : workers_) {
    { std::lock_guard<std::mutex> lock(worker->drained_mutex); }
    worker->drained.notify_all();
  }
}

void WorkerPool::stop() {
  if (stopped_) return;
  stopped_ = true;
  if (inline_) return;
  discard_queued();
  for (auto& worker : workers_) worker->queue->push(std::monostate{});
  for (auto& worker : workers_) {
    if (worker->thread.joinable()) worker->thread.join();
  }
}

void WorkerPool::run(Worker& worker, std::size_t index) {
  auto next_sweep = std::chrono::steady_clock::now() + kIdleSweepPeriod;
  ShardMessage message;
  while (true) {
    const bool got = worker.queue->pop(message, kIdleSweepPeriod);
    const auto now = std::chrono::steady_clock::now();
    worker.heartbeat_ns.store(steady_ns(now), std::memory_order_relaxed);
    if (got && producer_waits_on_.load(std::memory_order_relaxed) == static_cast<int>(index)) {
      // The slot just freed lets the waiting producer on: that is its progress too.
      producer_progress_ns_.store(steady_ns(now), std::memory_order_relaxed);
    }
    if (got) {
      if (std::holds_alternative<std::monostate>(message)) return;
      const std::size_t bytes = bytes_of(message);  // before handle() may move from it
      if (!discarding_.load(std::memory_order_relaxed)) {
        worker.shard->handle(message, now);
        worker.sink->flush();
      }
      if (bytes > 0) {
        worker.queued_bytes.fetch_sub(bytes, std::memory_order_relaxed);
        { std::lock_guard<std::mutex> lock(worker.drained_mutex); }  // no lost wake-up
        worker.drained.notify_one();
      }
    }
    if (now >= next_sweep) {
      worker.shard->expire_idle(now);
      worker.sink->flush();  // expiry ends what was under way, and publishes it
      next_sweep = now + kIdleSweepPeriod;
    }
  }
}

}  // namespace augur::server
