// episode_system_test.cpp: when an agent's recognisers restart (docs/operations.md, "Episodes").
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "augur/core/algorithms.hpp"
#include "system_support.hpp"

namespace augur::test {
namespace {

constexpr double kPi = 3.14159265358979323846;

/// Publishes `seconds` of straight driving at `heading` (20 Hz) from `t`; returns the end time.
double drive(TestBus& bus, std::uint64_t agent, double t, double heading, double seconds, double speed = 0.5) {
  for (double end = t + seconds; t < end; t += 0.05) {
    bus.publish_tracks({{agent, 0, 0, speed * std::cos(heading), speed * std::sin(heading)}}, t);
  }
  return t;
}

const ModelSpec kSquare{"square", {{"name", "heading_change"}}, 2, 12, 101, 4.0};

// A track lost for longer than track_lost_timeout_s (2 s) restarts the episode; the first
// corner after it is event 1 of episode 2.
TEST(EpisodeSystem, TrackLostStartsANewEpisode) {
  TempDir models;
  write_model(models.file("square.json"), kSquare);
  Daemon daemon(80, models.path(), kEpisodeMode);
  TestBus bus(80);
  bus.wait_for_daemon();
  double t = drive(bus, 3, 100.0, 0.0, 2.0);
  t = drive(bus, 3, t, kPi / 2, 2.0);
  t = drive(bus, 3, t, kPi, 2.0);
  auto estimates = bus.take_estimates(2);
  ASSERT_EQ(estimates.size(), 2u);
  EXPECT_EQ(estimates[1].at("episode"), 1);
  EXPECT_EQ(estimates[1].at("t"), 2);

  t += 3.0;  // the track is lost for 3 s
  t = drive(bus, 3, t, kPi, 2.0);
  t = drive(bus, 3, t, -kPi / 2, 2.0);
  estimates = bus.take_estimates(1);
  ASSERT_EQ(estimates.size(), 1u);
  EXPECT_EQ(estimates[0].at("episode"), 2);
  EXPECT_EQ(estimates[0].at("t"), 1);
  EXPECT_EQ(estimates[0].at("symbol"), 3);
}

// Standing still for standstill_time_s (4 s) ends the episode; the next corner after the
// agent moves again is event 1 of episode 2. A short stop changes nothing.
TEST(EpisodeSystem, StandingStillStartsANewEpisode) {
  TempDir models;
  write_model(models.file("square.json"), kSquare);
  Daemon daemon(81, models.path(), kEpisodeMode);
  TestBus bus(81);
  bus.wait_for_daemon();
  double t = drive(bus, 4, 50.0, 0.0, 2.0);
  t = drive(bus, 4, t, kPi / 2, 2.0);
  t = drive(bus, 4, t, kPi / 2, 1.0, 0.0);  // a 1 s stop
  t = drive(bus, 4, t, kPi, 2.0);
  auto estimates = bus.take_estimates(2);
  ASSERT_EQ(estimates.size(), 2u);
  EXPECT_EQ(estimates[1].at("episode"), 1);
  EXPECT_EQ(estimates[1].at("t"), 2);

  t = drive(bus, 4, t, kPi, 5.0, 0.0);  // a 5 s standstill
  t = drive(bus, 4, t, kPi, 2.0);
  t = drive(bus, 4, t, -kPi / 2, 2.0);
  estimates = bus.take_estimates(1);
  ASSERT_EQ(estimates.size(), 1u);
  EXPECT_EQ(estimates[0].at("episode"), 2);
  EXPECT_EQ(estimates[0].at("t"), 1);
}

// When a symbol makes every model impossible, the behavior has ended: the symbol opens
// episode 2 and is scored as its first event.
TEST(EpisodeSystem, NoModelFittingStartsANewEpisode) {
  TempDir models;
  // State 0 emits 0 or 2 and always moves to state 1, which emits only 1 and stays: 2 can start
  // an episode but can never follow a 1.
  const nlohmann::json alternation = {
      {"format", "augur.behavior/1"}, {"name", "starts_then_ones"}, {"version", "1"},
      {"encoder", external_encoder(3)},
      {"hmm", {{"pi", {1.0, 0.0}}, {"A", {{0.0, 1.0}, {0.0, 1.0}}}, {"B", {{0.5, 0.0, 0.5}, {0.0, 1.0, 0.0}}}}},
      {"expected_length", 4.0}, {"threshold", 0.5}};
  write_file(models.file("starts_then_ones.json"), alternation.dump());
  Daemon daemon(82, models.path(), kEpisodeMode);
  TestBus bus(82);
  bus.wait_for_daemon();
  const std::vector<std::uint32_t> symbols{0, 1, 1, 2, 1};
  for (std::size_t i = 0; i < symbols.size(); ++i) bus.publish_observation(6, "test", symbols[i], i + 1, 1.0 + i);
  const auto estimates = bus.take_estimates(symbols.size());
  ASSERT_EQ(estimates.size(), symbols.size()) << daemon.log();
  EXPECT_EQ(estimates[2].at("episode"), 1);
  EXPECT_EQ(estimates[2].at("t"), 3);
  EXPECT_EQ(estimates[3].at("episode"), 2);
  EXPECT_EQ(estimates[3].at("t"), 1);
  EXPECT_NEAR(estimates[3].at("scores")[0].at("log_p").get<double>(), std::log(0.5), 1e-12);
  EXPECT_EQ(estimates[3].at("most_likely"), "starts_then_ones");
  EXPECT_EQ(estimates[4].at("episode"), 2);
  EXPECT_EQ(estimates[4].at("t"), 2);
}

// An episode restarts once it reaches max_length_factor (2) times the longest T_i (2 events).
TEST(EpisodeSystem, OverlongEpisodeRestarts) {
  TempDir models;
  write_model(models.file("alpha.json"), {"alpha", external_encoder(3), 2, 3, 102, 2.0});
  Daemon daemon(83, models.path(), kEpisodeMode);
  TestBus bus(83);
  bus.wait_for_daemon();
  for (std::uint64_t i = 1; i <= 6; ++i) bus.publish_observation(7, "test", 0, i, static_cast<double>(i));
  const auto estimates = bus.take_estimates(6);
  ASSERT_EQ(estimates.size(), 6u);
  const std::vector<int> t{1, 2, 3, 4, 1, 2};
  const std::vector<int> episode{1, 1, 1, 1, 2, 2};
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(estimates[i].at("t"), t[i]) << i;
    EXPECT_EQ(estimates[i].at("episode"), episode[i]) << i;
  }
}

// A replaced model keeps scoring the running episode in its old version; the new version
// takes over when the next episode starts.
TEST(EpisodeSystem, ReplacedModelTakesOverAtTheNextEpisode) {
  TempDir models;
  ModelSpec old_version{"alpha", external_encoder(3), 2, 3, 103, 50.0};
  ModelSpec new_version{"alpha", external_encoder(3), 2, 3, 104, 50.0, 0.5, "2.0"};
  write_model(models.file("alpha.json"), old_version);
  Daemon daemon(84, models.path(), kEpisodeMode);
  TestBus bus(84);
  bus.wait_for_daemon();
  bus.publish_observation(1, "test", 0, 1, 1.0);
  ASSERT_EQ(bus.take_estimates(1).size(), 1u);
  write_model(models.file("alpha.json"), new_version);
  ASSERT_TRUE(bus.wait_for_catalog([](const nlohmann::json& c) {
    return c.at("models").size() == 1 && c.at("models")[0].at("version") == "2.0";
  }));
  bus.publish_observation(1, "test", 1, 2, 2.0);
  auto estimates = bus.take_estimates(1);
  ASSERT_EQ(estimates.size(), 1u);
  EXPECT_NEAR(estimates[0].at("scores")[0].at("log_p").get<double>(),
              log_likelihood(model_hmm(old_version), {0, 1}), 1e-9);
  ASSERT_EQ(bus.control("reset_agent", 1).status_code, 0);
  bus.publish_observation(1, "test", 2, 3, 3.0);
  estimates = bus.take_estimates(1);
  ASSERT_EQ(estimates.size(), 1u);
  EXPECT_NEAR(estimates[0].at("scores")[0].at("log_p").get<double>(),
              log_likelihood(model_hmm(new_version), {2}), 1e-9);
}

}  // namespace
}  // namespace augur::test
