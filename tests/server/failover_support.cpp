// failover_support.cpp: one observation per agent per round, and the ledger of estimates.
#include "failover_support.hpp"

#include <cmath>
#include <thread>

#include "agent_hash.hpp"

namespace augur::test {
namespace {

constexpr double kFirstStampS = 100.0;

/// The round an estimate's stamp names (kFirstStampS + round ms).
int round_of_stamp(const nlohmann::json& stamp) {
  const double seconds = stamp.at("sec").get<double>() - kFirstStampS;
  return static_cast<int>(std::llround(seconds * 1000.0 + stamp.at("nanosec").get<double>() / 1e6));
}

}  // namespace

FailoverTraffic::FailoverTraffic(TestBus& bus, std::vector<std::uint64_t> agents,
                                 std::chrono::milliseconds period)
    : bus_(bus), agents_(std::move(agents)), period_(period) {}

void FailoverTraffic::publish_round() {
  const int round = rounds();
  published_at_.push_back(Clock::now());
  const double stamp_s = kFirstStampS + round / 1000.0;
  // One sample per round (every agent in it): a writer's history of unacknowledged samples stays
  // small also while a killed instance's reader is still matched (until its lease ends).
  delivered_.push_back(
      bus_.publish_observation_batch(agents_, "test", static_cast<std::uint32_t>(round % 3),
                                     static_cast<std::uint64_t>(round) + 1, stamp_s));
}

void FailoverTraffic::take() {
  const auto now = Clock::now();
  for (const nlohmann::json& estimate :
       bus_.take_estimates(1000000, std::chrono::milliseconds(1))) {
    const int round = round_of_stamp(estimate.at("header").at("stamp"));
    arrivals_[{estimate.at("agent_id").get<std::uint64_t>(), round}].push_back(now);
    ++received_;
  }
}

void FailoverTraffic::run_for(std::chrono::milliseconds duration) {
  const auto until = Clock::now() + duration;
  auto next = Clock::now();
  while (Clock::now() < until) {
    publish_round();
    next += period_;
    while (Clock::now() < next) {
      take();
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  }
  take();
}

void FailoverTraffic::drain(std::chrono::milliseconds duration) {
  const auto until = Clock::now() + duration;
  while (Clock::now() < until) {
    take();
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

int FailoverTraffic::first_round_after(Clock::time_point when) const {
  for (int round = 0; round < rounds(); ++round) {
    if (published_at_[round] >= when) return round;
  }
  return rounds();
}

int FailoverTraffic::copies(std::uint64_t agent, int round) const {
  const auto it = arrivals_.find({agent, round});
  return it == arrivals_.end() ? 0 : static_cast<int>(it->second.size());
}

std::optional<FailoverTraffic::Clock::time_point> FailoverTraffic::first_arrival_after(
    const std::vector<std::uint64_t>& agents, Clock::time_point after) const {
  std::optional<Clock::time_point> first;
  for (int round = first_round_after(after); round < rounds(); ++round) {
    for (std::uint64_t agent : agents) {
      const auto it = arrivals_.find({agent, round});
      if (it == arrivals_.end()) continue;
      for (const auto& arrived : it->second) {
        if (!first || arrived < *first) first = arrived;
      }
    }
  }
  return first;
}

FailoverTraffic::Tally FailoverTraffic::tally(const std::vector<std::uint64_t>& agents,
                                              int first_round, int last_round) const {
  Tally tally;
  for (int round = first_round; round < last_round; ++round) {
    if (!delivered_.at(round)) {
      ++tally.undelivered_rounds;  // the sample reached no instance: nothing to expect
      continue;
    }
    for (std::uint64_t agent : agents) {
      ++tally.expected;
      const int seen = copies(agent, round);
      if (seen == 0) ++tally.missing;
      if (seen > 1) tally.duplicated += static_cast<std::size_t>(seen - 1);
    }
  }
  return tally;
}

std::vector<std::uint64_t> agents_of_shard(const std::vector<std::uint64_t>& candidates,
                                           std::uint32_t index, std::uint32_t count) {
  std::vector<std::uint64_t> owned;
  for (std::uint64_t agent : candidates) {
    if (server::shard_of_agent(agent, count) == index) owned.push_back(agent);
  }
  return owned;
}

}  // namespace augur::test
