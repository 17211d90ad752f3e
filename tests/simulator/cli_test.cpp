// cli_test.cpp: the augur-sim binary: `record` writes the documented JSON Lines; bad input fails
// cleanly.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "process_support.hpp"

namespace {

using augur::sim::test::run_augur_sim;

// `record` writes a header, then per episode an episode line, truth and track lines and an end.
TEST(AugurSimCli, RecordWritesSelfDescribingLines) {
  const std::string file = ::testing::TempDir() + "/sim_cli_record.jsonl";
  int status = 0;
  const std::string out =
      run_augur_sim("record -o " + file + " --episodes 2 --seed 5 --behavior triangle", &status);
  ASSERT_EQ(status, 0) << out;
  std::ifstream in(file);
  std::string line;
  std::map<std::string, int> counts;
  bool first = true;
  while (std::getline(in, line)) {
    const auto j = nlohmann::json::parse(line);
    const std::string type = j.at("type");
    ++counts[type];
    if (first) {
      EXPECT_EQ(type, "header");
      EXPECT_EQ(j.at("format"), "augur.sim.record/1");
      EXPECT_EQ(j.at("seed"), 5);
      first = false;
    }
    if (type == "track") {
      for (const char* key : {"t", "episode", "agent_id", "x", "y", "vx", "vy"})
        EXPECT_TRUE(j.contains(key)) << key;
      EXPECT_EQ(j.at("cov").size(), 16u);
    }
    if (type == "truth") {
      EXPECT_TRUE(j.at("behavior") == "triangle" || j.at("behavior") == "");
      EXPECT_GE(j.at("fraction").get<double>(), 0.0);
      EXPECT_LE(j.at("fraction").get<double>(), 1.0);
    }
  }
  EXPECT_EQ(counts["header"], 1);
  EXPECT_EQ(counts["episode"], 2);
  EXPECT_EQ(counts["episode_end"], 2);
  EXPECT_GT(counts["track"], counts["truth"] * 9 / 10);
  EXPECT_EQ(out.find('\r'), std::string::npos) << "progress bar drawn on a pipe";
}

// An unknown behavior fails with its error id and the known names, and exit status 1.
TEST(AugurSimCli, UnknownBehaviorFails) {
  int status = 0;
  const std::string out =
      run_augur_sim("record -o /dev/null --episodes 1 --behavior circle", &status);
  EXPECT_NE(status, 0);
  EXPECT_NE(out.find("[augur.sim.115] --behavior: unknown behavior \"circle\", expected one of: "),
            std::string::npos)
      << out;
}

// A live run publishes on its own domain (41) on loopback and ends after --episodes.
TEST(AugurSimCli, LiveRunEndsAfterEpisodes) {
  int status = 0;
  const std::string out =
      run_augur_sim("--domain 41 --episodes 1 --behavior rectangle --seed 2", &status);
  EXPECT_EQ(status, 0) << out;
  EXPECT_NE(out.find("episode 0: done"), std::string::npos) << out;
}

// `record --continuous` writes a truth line per agent per frame, tracks, instance lines and
// segment lines with the documented keys; each agent's segments tile the run, which lasts
// --minutes of simulated time, and the closing summary counts the identity switches.
TEST(AugurSimCli, RecordContinuousWritesSegments) {
  const std::string file = ::testing::TempDir() + "/sim_cli_continuous.jsonl";
  int status = 0;
  const std::string out =
      run_augur_sim("record -o " + file + " --continuous --agents 3 --minutes 1 --seed 4", &status);
  ASSERT_EQ(status, 0) << out;
  EXPECT_NE(out.find("identity switches"), std::string::npos) << out;
  std::ifstream in(file);
  std::string line;
  std::map<std::string, int> counts;
  std::map<int, double> reached;  // agent -> end of its last segment
  std::map<int, int> truth_per_agent;
  while (std::getline(in, line)) {
    const auto j = nlohmann::json::parse(line);
    const std::string type = j.at("type");
    ++counts[type];
    if (type == "header") {
      EXPECT_EQ(j.at("mode"), "continuous");
      EXPECT_EQ(j.at("agents"), 3);
    }
    if (type == "truth") ++truth_per_agent[j.at("agent").get<int>()];
    if (type == "segment") {
      for (const char* key : {"agent", "track_id", "behavior", "start", "end"})
        ASSERT_TRUE(j.contains(key)) << key;
      const int agent = j.at("agent");
      EXPECT_EQ(j.at("start").get<double>(), reached[agent]) << line;
      EXPECT_GT(j.at("end").get<double>(), j.at("start").get<double>());
      reached[agent] = j.at("end").get<double>();
    }
    if (type == "summary") {
      EXPECT_TRUE(j.at("summary").contains("identity_switches"));
    }
  }
  EXPECT_EQ(counts["header"], 1);
  EXPECT_EQ(counts["summary"], 1);
  EXPECT_GE(counts["instance"], 3);
  ASSERT_EQ(reached.size(), 3u);
  for (const auto& [agent, end] : reached) EXPECT_NEAR(end, 60.0, 1e-6) << agent;
  for (const auto& [agent, n] : truth_per_agent) EXPECT_EQ(n, 600) << agent;  // 10 Hz for 60 s
}

// More than eight agents, or --agents without --continuous, is refused.
TEST(AugurSimCli, ContinuousAgentsAreChecked) {
  int status = 0;
  run_augur_sim("record -o /dev/null --continuous --agents 9", &status);
  EXPECT_NE(status, 0);
  run_augur_sim("record -o /dev/null --agents 2", &status);
  EXPECT_NE(status, 0);
}

// A live continuous run publishes on its own domain (45) and stops after --minutes.
TEST(AugurSimCli, LiveContinuousRunEndsAfterMinutes) {
  int status = 0;
  const std::string out = run_augur_sim(
      "--domain 45 --continuous --agents 2 --minutes 0.5 --seed 3 --no-scan", &status);
  EXPECT_EQ(status, 0) << out;
  EXPECT_NE(out.find("30 simulated s"), std::string::npos) << out;
}

}  // namespace
