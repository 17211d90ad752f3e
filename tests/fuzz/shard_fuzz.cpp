// shard_fuzz.cpp: libFuzzer target: augurd's handler of every incoming sample type (decoded
// TrackArray and ObservationArray samples, as the ingest thread splits them), interleaved with
// the control requests that run on a shard (get_estimate, reset_agent, list_agents), catalogue
// updates and idle sweeps. Bad input must be counted, never fatal; the agent limit must hold.
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

#include "augur/registry/registry.hpp"
#include "fuzz_models.hpp"
#include "fuzz_support.hpp"
#include "shard.hpp"

namespace {

namespace server = augur::server;
using augur::fuzz::Bytes;
constexpr std::uint32_t kMaxAgents = 8;

/// Checks each estimate's and detection's invariants.
class CheckingSink : public server::EstimateSink {
 public:
  void publish(const server::EstimateRecord& estimate) override {
    for (const auto& score : estimate.scores) {
      augur::fuzz::require(!(score.posterior < 0.0) && !(score.posterior > 1.0 + 1e-9),
                           "posterior in [0, 1]", std::to_string(score.posterior));
    }
  }
  void publish(const server::DetectionRecord& detection) override {
    augur::fuzz::require(detection.confidence >= 0.0 && detection.confidence <= 1.0,
                         "confidence in [0, 1]", std::to_string(detection.confidence));
    augur::fuzz::require(detection.end.seconds() >= detection.start.seconds(),
                         "a detection ends after it starts", detection.behavior);
  }
};

/// Mostly ordinary numbers, sometimes the raw bits of a double (NaN, Inf, huge).
double number(Bytes& in) {
  const std::uint8_t kind = in.byte();
  if (kind < 200) return (static_cast<int>(in.byte()) - 128) / 16.0;
  return in.raw_double();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const augur::registry::Snapshot models = augur::fuzz::load_two_models("shard");
  server::DaemonConfig config;
  config.models_dir = "fuzz";
  config.idle_timeout_s = 5.0;
  CheckingSink sink;
  server::ShardCounters counters;
  server::AgentBudget budget(kMaxAgents, 1);
  server::Shard shard(config, budget, sink, counters);
  server::ShardMessage catalog = server::CatalogUpdate{models};
  auto now = std::chrono::steady_clock::time_point{} + std::chrono::hours(1);
  shard.handle(catalog, now);

  Bytes in{data, size};
  auto frame_id = std::make_shared<const std::string>("fuzz");
  while (!in.empty()) {
    const std::uint8_t op = in.byte() % 8;
    const std::uint64_t agent = in.byte() % 16;  // more ids than kMaxAgents: eviction is exercised
    const server::Stamp stamp{static_cast<std::int32_t>(in.u32() % 100), in.u32() % 1100000000u};
    if (op <= 2) {
      server::TrackBatch tracks;
      const std::size_t count = 1 + in.byte() % 4;
      for (std::size_t k = 0; k < count; ++k) {
        tracks.add(server::TrackInput{agent, number(in), number(in), number(in), number(in), stamp},
                   frame_id);
      }
      server::ShardMessage message = std::move(tracks);
      shard.handle(message, now);
    } else if (op <= 4) {
      static const char* const kChannels[] = {"t", "heading_change", "unknown", ""};
      server::ObservationInput observation{
          agent, kChannels[in.byte() % 4], in.byte() % 16u, in.byte(), stamp, frame_id};
      server::ShardMessage message = std::vector<server::ObservationInput>{observation};
      shard.handle(message, now);
    } else if (op == 5) {
      server::ShardMessage task = server::ShardTask{[agent](server::Shard& s) {
        const auto latest = s.latest_estimates(agent);
        if (latest.has_value())
          augur::fuzz::require(latest->is_array(), "latest_estimates is an array");
      }};
      shard.handle(task, now);
    } else if (op == 6) {
      server::ShardMessage task = server::ShardTask{[agent](server::Shard& s) {
        const auto episodes = s.reset_agent(agent);
        if (episodes.has_value())
          augur::fuzz::require(episodes->is_object(), "reset_agent returns episodes");
        augur::fuzz::require(s.list_agents(0).agents.size() == s.num_agents(),
                             "list_agents lists every agent");
      }};
      shard.handle(task, now);
    } else {
      now += std::chrono::milliseconds(in.byte() * 50);
      shard.expire_idle(now);
    }
    augur::fuzz::require(shard.num_agents() <= kMaxAgents, "at most max_agents agents",
                         std::to_string(shard.num_agents()));
  }
  return 0;
}
