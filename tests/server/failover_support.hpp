// failover_support.hpp: traffic for hot-standby and sharding scenarios (tests and
// bench/server/failover_bench): agents that each send one observation per round, and a ledger of
// the estimates that come back, by agent and round, to count what was lost and what came twice.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <vector>

#include "system_support.hpp"

namespace augur::test {

/// Drives `agents` through `bus`: each round publishes one sample with one observation per agent
/// on channel "test" (symbols 0, 1, 2 in turn), stamped with the round (sensor time 100 s + round
/// ms), and takes every estimate that has arrived, noting when. augurd must run in the "episodes"
/// recognition mode with one model on channel "test", so that each observation gives exactly one
/// estimate: an (agent, round) pair seen twice is a duplicate, one never seen is lost.
class FailoverTraffic {
 public:
  using Clock = std::chrono::steady_clock;

  FailoverTraffic(TestBus& bus, std::vector<std::uint64_t> agents,
                  std::chrono::milliseconds period = std::chrono::milliseconds(50));

  /// Rounds every period for `duration`, taking estimates in between.
  void run_for(std::chrono::milliseconds duration);
  /// Takes estimates for `duration` without publishing (the last ones arrive).
  void drain(std::chrono::milliseconds duration);

  /// The next round's number (rounds published so far).
  int rounds() const { return static_cast<int>(published_at_.size()); }
  Clock::time_point published_at(int round) const { return published_at_.at(round); }
  /// The first round published at or after `when` (rounds() when none was).
  int first_round_after(Clock::time_point when) const;

  /// Copies of the estimate of (agent, round) that arrived.
  int copies(std::uint64_t agent, int round) const;
  /// When the first estimate of any of `agents` for a round published after `after` arrived.
  std::optional<Clock::time_point> first_arrival_after(const std::vector<std::uint64_t>& agents,
                                                       Clock::time_point after) const;

  struct Tally {
    std::size_t expected = 0;    ///< (agent, round) pairs looked at
    std::size_t missing = 0;     ///< ... of which no estimate arrived
    std::size_t duplicated = 0;  ///< copies beyond the first, summed
    /// Rounds whose input write timed out (they reached no instance; not looked at).
    std::size_t undelivered_rounds = 0;
  };
  /// Over `agents` and rounds [first_round, last_round).
  Tally tally(const std::vector<std::uint64_t>& agents, int first_round, int last_round) const;
  /// Estimates that arrived in all.
  std::size_t received() const { return received_; }

 private:
  void publish_round();
  void take();

  TestBus& bus_;
  std::vector<std::uint64_t> agents_;
  std::chrono::milliseconds period_;
  std::vector<Clock::time_point> published_at_;
  std::vector<bool> delivered_;  // by round: false when its write timed out
  /// (agent, round) -> arrival times of its copies.
  std::map<std::pair<std::uint64_t, int>, std::vector<Clock::time_point>> arrivals_;
  std::size_t received_ = 0;
};

/// The agents among `candidates` that shard `index` of `count` owns (the shard hash).
std::vector<std::uint64_t> agents_of_shard(const std::vector<std::uint64_t>& candidates,
                                           std::uint32_t index, std::uint32_t count);

}  // namespace augur::test
