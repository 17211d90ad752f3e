// robustness_system_test.cpp: bad input is counted and dropped; agent limits bound memory.
#include <gtest/gtest.h>

#include <limits>
#include <thread>

#include "system_support.hpp"

namespace augur::test {
namespace {

// Every kind of bad input is counted under its reason and dropped; good input around it is
// still scored and the daemon keeps running.
TEST(RobustnessSystem, BadInputIsCountedAndNeverFatal) {
  TempDir models;
  write_model(models.file("alpha.json"), {"alpha", external_encoder(3), 2, 3, 81});
  write_model(models.file("square.json"), {"square", {{"name", "heading_change"}}, 2, 12, 82});
  Daemon daemon(75, models.path());
  TestBus bus(75);
  bus.wait_for_daemon();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();

  bus.publish_tracks({{1, nan, 0, 0.5, 0}}, 10.0);              // track_not_finite
  bus.publish_tracks({{1, 0, 0, inf, 0}}, 10.1);                // track_not_finite
  bus.publish_tracks({{1, 0, -inf, 0.5, 0}}, 10.2);             // track_not_finite
  bus.publish_tracks({{2, 0, 0, 0.5, 0}}, 20.0);                // good
  bus.publish_tracks({{2, 0, 0, 0.5, 0}}, 19.0);                // timestamp_backwards
  bus.publish_tracks_raw({{2, 0, 0, 0.5, 0}}, 21, 2000000000u);  // bad_stamp
  bus.publish_observation(3, "test", 3, 1, 1.0);                // symbol_out_of_range (M = 3)
  bus.publish_observation(3, "test", 4000000000u, 1, 1.0);      // symbol_out_of_range
  bus.publish_observation(3, "gestures", 0, 1, 1.0);            // unknown_encoder
  bus.publish_observation(3, "", 0, 1, 1.0);                    // unknown_encoder
  bus.publish_observation(4, "test", 0, 1, 5.0);                // good
  bus.publish_observation(4, "test", 1, 2, 4.0);                // timestamp_backwards
  bus.publish_observation(4, "test", 1, 5, 6.0);                // sequence_gap (scored)
  bus.publish_observation(4, "test", 2, 5, 7.0);                // sequence_repeated
  bus.publish_observation(4, "test", 2, 3, 8.0);                // sequence_repeated

  const auto estimates = bus.take_estimates(2, 5s);
  ASSERT_EQ(estimates.size(), 2u) << daemon.log();
  EXPECT_EQ(estimates[1].at("t"), 2);
  nlohmann::json stats;
  ASSERT_TRUE(eventually([&] {
    stats = bus.stats();
    return stats.at("observations_received") == 9 && stats.at("tracks_received") == 6;
  }));
  const auto& rejected = stats.at("rejected");
  EXPECT_EQ(rejected.at("track_not_finite"), 3);
  EXPECT_EQ(rejected.at("timestamp_backwards"), 2);
  EXPECT_EQ(rejected.at("bad_stamp"), 1);
  EXPECT_EQ(rejected.at("symbol_out_of_range"), 2);
  EXPECT_EQ(rejected.at("unknown_encoder"), 2);
  EXPECT_EQ(rejected.at("sequence_gap"), 1);
  EXPECT_EQ(rejected.at("sequence_repeated"), 2);
  EXPECT_EQ(rejected.at("scoring_failed"), 0);
  EXPECT_EQ(stats.at("agents"), 2);  // agents 1 and 3 were never created by bad input
  EXPECT_TRUE(daemon.process().running());
}

// A flood of 100,000 distinct agent ids never holds more than max_agents; the rest are evicted
// (least recently seen first) and counted, and the resident memory stays bounded.
TEST(RobustnessSystem, FloodOfAgentIdsStaysWithinMaxAgents) {
  TempDir models;
  write_model(models.file("square.json"), {"square", {{"name", "heading_change"}}, 4, 12, 91});
  write_model(models.file("alpha.json"), {"alpha", external_encoder(3), 2, 3, 92});
  Daemon daemon(76, models.path(), {"--max-agents", "1000"});
  TestBus bus(76);
  bus.wait_for_daemon();
  bus.publish_tracks({{0, 0, 0, 0.5, 0}}, 1.0);
  ASSERT_TRUE(eventually([&] { return bus.stats().at("agents") == 1; }));
  const long baseline_kib = daemon.process().rss_kib();

  constexpr std::uint64_t kAgents = 100000;
  constexpr std::uint64_t kPerFrame = 500;
  for (std::uint64_t first = 1; first <= kAgents; first += kPerFrame) {
    std::vector<TestBus::TrackState> frame;
    for (std::uint64_t id = first; id < first + kPerFrame; ++id) frame.push_back({id, 0, 0, 0.5, 0.1});
    bus.publish_tracks(frame, 2.0 + static_cast<double>(first) * 1e-6);
  }
  nlohmann::json stats;
  ASSERT_TRUE(eventually([&] {
    stats = bus.stats();
    return stats.at("tracks_received") == kAgents + 1;
  }, 60s)) << stats.dump();
  ASSERT_TRUE(eventually([&] {
    stats = bus.stats();
    return stats.at("agents").get<std::uint64_t>() + stats.at("agents_evicted").get<std::uint64_t>() == kAgents + 1;
  }, 30s)) << stats.dump();
  EXPECT_LE(stats.at("agents").get<std::uint64_t>(), 1000u);
  EXPECT_GE(stats.at("agents_evicted").get<std::uint64_t>(), kAgents + 1 - 1000);
  const long after_kib = daemon.process().rss_kib();
  EXPECT_LT(after_kib - baseline_kib, 64 * 1024) << "RSS grew from " << baseline_kib << " KiB to " << after_kib;
  const CommandResult agents = run_cli({"agents", "--domain", "76", "--json"});
  ASSERT_EQ(agents.exit_code, 0);
  EXPECT_LE(nlohmann::json::parse(agents.out).at("agents").size(), 1000u);
}

// An agent without input for idle_timeout is dropped and counted as expired, with worker
// threads and with scoring inline on the DDS thread (--workers 0).
TEST(RobustnessSystem, IdleAgentsExpire) {
  for (const auto& [domain, workers] : {std::pair{77, "2"}, std::pair{78, "0"}}) {
    TempDir models;
    write_model(models.file("alpha.json"), {"alpha", external_encoder(3), 2, 3, 93});
    Daemon daemon(domain, models.path(), {"--idle-timeout", "0.5", "--workers", workers});
    TestBus bus(domain);
    bus.wait_for_daemon();
    bus.publish_observation(8, "test", 0, 1, 1.0);
    ASSERT_EQ(bus.take_estimates(1).size(), 1u);
    ASSERT_TRUE(eventually([&] {
      const auto stats = bus.stats();
      return stats.at("agents") == 0 && stats.at("agents_expired") == 1;
    }, 5s)) << "workers " << workers;
    EXPECT_EQ(run_cli({"query", "8", "--domain", std::to_string(domain)}).exit_code, 2);
  }
}

}  // namespace
}  // namespace augur::test
