// cli_test.cpp: the augur-sim binary: `record` writes the documented JSON Lines; bad input fails cleanly.
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "process_support.hpp"

namespace {

std::string run(const std::string& args, int* status) {
  return augur::sim::test::run_program(AUGUR_SIM_EXE, args, status);
}

// `record` writes a header, then per episode an episode line, truth and track lines and an end.
TEST(AugurSimCli, RecordWritesSelfDescribingLines) {
  const std::string file = ::testing::TempDir() + "/sim_cli_record.jsonl";
  int status = 0;
  const std::string out = run("record -o " + file + " --episodes 2 --seed 5 --behavior triangle", &status);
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
      for (const char* key : {"t", "episode", "agent_id", "x", "y", "vx", "vy"}) EXPECT_TRUE(j.contains(key)) << key;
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
  const std::string out = run("record -o /dev/null --episodes 1 --behavior circle", &status);
  EXPECT_NE(status, 0);
  EXPECT_NE(out.find("[augur.sim.115] --behavior: unknown behavior \"circle\", expected one of: "), std::string::npos) << out;
}

// A live run publishes on its own domain (41) on loopback and ends after --episodes.
TEST(AugurSimCli, LiveRunEndsAfterEpisodes) {
  int status = 0;
  const std::string out = run("--domain 41 --episodes 1 --behavior rectangle --seed 2", &status);
  EXPECT_EQ(status, 0) << out;
  EXPECT_NE(out.find("episode 0: done"), std::string::npos) << out;
}

}  // namespace
