// agent_budget.hpp: the max_agents bound, shared by the shards of every worker.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstdint>

namespace augur::server {

/// How many agents augurd holds, against max_agents, counted over all workers' shards together.
///
/// The agent-id hash does not split the agents exactly evenly over the workers (10,000 agents
/// over two workers give one of them some fifty more than half), so a fixed per-worker share of
/// max_agents would evict agents while augurd holds fewer than max_agents. Instead every shard
/// counts its agents here, and evicts only while the count is above max_agents *and* it holds
/// at least its fair share (max_agents / shards): the shards that hold more than their share
/// give way, so eviction still picks, within such a shard, the agents of the source with the
/// most (Shard "Limits"). Thread-safe (relaxed atomics: the count orders nothing else).
class AgentBudget {
 public:
  AgentBudget(std::uint32_t max_agents, std::uint32_t shards)
      : max_(std::max<std::uint32_t>(1, max_agents)),
        fair_share_((max_ + std::max<std::uint32_t>(1, shards) - 1) /
                    std::max<std::uint32_t>(1, shards)) {}
  AgentBudget(const AgentBudget&) = delete;
  AgentBudget& operator=(const AgentBudget&) = delete;

  /// Counts a new agent.
  void add() { held_.fetch_add(1, std::memory_order_relaxed); }
  /// Counts an agent that went.
  void remove() { held_.fetch_sub(1, std::memory_order_relaxed); }
  /// True while a shard that holds `shard_agents` should evict one: more than max_agents are
  /// held, and it holds at least its fair share. The shards under their share never evict, so
  /// the count exceeds max_agents only until a shard over its share handles its next message
  /// or idle sweep (every 250 ms), and by at most the shares the others leave unused.
  bool must_evict(std::size_t shard_agents) const {
    return held_.load(std::memory_order_relaxed) > max_ && shard_agents >= fair_share_ &&
           shard_agents > 0;
  }

  std::uint32_t held() const { return held_.load(std::memory_order_relaxed); }
  std::uint32_t max_agents() const { return max_; }
  std::uint32_t fair_share() const { return fair_share_; }

 private:
  const std::uint32_t max_;
  const std::uint32_t fair_share_;
  std::atomic<std::uint32_t> held_{0};
};

}  // namespace augur::server
