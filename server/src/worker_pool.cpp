// worker_pool.cpp: worker threads draining their queues into their shards.
#include "worker_pool.hpp"

#include <algorithm>
#include <chrono>

namespace augur::server {
namespace {
constexpr std::size_t kQueueCapacity = 4096;
constexpr auto kIdleSweepPeriod = std::chrono::milliseconds(250);

/// splitmix64's finaliser: spreads sequential ids evenly over the shards.
std::uint64_t mix(std::uint64_t x) {
  x ^= x >> 30;
  x *= 0xbf58476d1ce4e5b9ULL;
  x ^= x >> 27;
  x *= 0x94d049bb133111ebULL;
  x ^= x >> 31;
  return x;
}
}  // namespace

WorkerPool::WorkerPool(const DaemonConfig& config, EstimateSink& sink) : inline_(config.workers == 0) {
  const auto count = static_cast<std::uint32_t>(std::max(1, config.workers));
  const std::uint32_t per_shard = (config.max_agents + count - 1) / count;
  for (std::uint32_t i = 0; i < count; ++i) {
    auto worker = std::make_unique<Worker>();
    worker->counters = std::make_unique<ShardCounters>();
    worker->shard = std::make_unique<Shard>(config, per_shard, sink, *worker->counters);
    if (!inline_) worker->queue = std::make_unique<SpscQueue<ShardMessage>>(kQueueCapacity);
    workers_.push_back(std::move(worker));
  }
  if (inline_) return;
  for (auto& worker : workers_) {
    Worker* raw = worker.get();
    worker->thread = std::thread([raw] { run(*raw); });
  }
}

WorkerPool::~WorkerPool() { stop(); }

std::size_t WorkerPool::shard_of(std::uint64_t agent_id) const {
  return static_cast<std::size_t>(mix(agent_id) % workers_.size());
}

void WorkerPool::post(std::size_t worker, ShardMessage message) {
  if (inline_) {
    if (!stopped_) workers_[worker]->shard->handle(message, std::chrono::steady_clock::now());
    return;
  }
  workers_[worker]->queue->push(std::move(message));
}

void WorkerPool::expire_idle() {
  if (inline_) workers_.front()->shard->expire_idle(std::chrono::steady_clock::now());
}

void WorkerPool::stop() {
  if (stopped_) return;
  stopped_ = true;
  if (inline_) return;
  for (auto& worker : workers_) worker->queue->push(std::monostate{});
  for (auto& worker : workers_) {
    if (worker->thread.joinable()) worker->thread.join();
  }
}

void WorkerPool::run(Worker& worker) {
  auto next_sweep = std::chrono::steady_clock::now() + kIdleSweepPeriod;
  ShardMessage message;
  while (true) {
    const bool got = worker.queue->pop(message, kIdleSweepPeriod);
    const auto now = std::chrono::steady_clock::now();
    if (got) {
      if (std::holds_alternative<std::monostate>(message)) return;
      worker.shard->handle(message, now);
    }
    if (now >= next_sweep) {
      worker.shard->expire_idle(now);
      next_sweep = now + kIdleSweepPeriod;
    }
  }
}

}  // namespace augur::server
