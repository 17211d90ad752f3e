// continuous_experiment_system_test.cpp: `augur-sim experiment --setting continuous` end to end
// with the real augurd.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <tuple>
#include <vector>

#include "process_support.hpp"

namespace {

using augur::sim::test::run_augur_sim;

std::vector<nlohmann::json> read_lines(const std::string& path) {
  std::vector<nlohmann::json> lines;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line))
    if (!line.empty()) lines.push_back(nlohmann::json::parse(line));
  return lines;
}

// Two simulated minutes of two agents through augurd, with a shipped model set: every documented
// file and key is there, truth.jsonl (received over DDS) is the simulator's own truth (the
// segments of a recording with the same seed), every detected instance over DDS has a life cycle
// that begins with `started`, and augurd found a behavior that was driven (IoU >= 0.5, computed
// here).
void expect_the_documented_outputs(const std::string& model_set, int domain) {
  const std::string dir = ::testing::TempDir() + "/continuous_experiment_system_" + model_set;
  std::filesystem::remove_all(dir);
  int status = 0;
  const std::string out = run_augur_sim(
      "experiment --setting continuous --agents 2 --minutes 2 --seed 3 --domain " +
          std::to_string(domain) + " -o " + dir + " --augurd " AUGURD_EXE " --models " +
          AUGUR_MODEL_SETS_DIR + "/" + model_set,
      &status);
  ASSERT_EQ(status, 0) << out;
  for (const char* file : {"truth.jsonl", "detections.jsonl", "continuous.json", "summary.md",
                           "augurd.log", "timeline-agent-1.png", "timeline-agent-2.png"})
    EXPECT_TRUE(std::filesystem::exists(dir + "/" + file)) << file;

  nlohmann::json m;
  std::ifstream(dir + "/continuous.json") >> m;
  for (const char* key : {"f1", "f1_at", "precision", "recall", "false_per_10min", "delay_s",
                          "identity_switches", "per_behavior"})
    EXPECT_TRUE(m.contains(key)) << key;
  for (const char* threshold : {"0.10", "0.25", "0.50"})
    EXPECT_TRUE(m["f1_at"].contains(threshold)) << threshold;
  for (const char* behavior :
       {"concave_box", "convex_box", "hourglass", "rectangle", "trapezoid", "triangle"}) {
    ASSERT_TRUE(m["per_behavior"].contains(behavior)) << behavior;
    for (const char* key : {"f1", "f1_at", "precision", "recall", "false_per_10min", "delay_s"})
      EXPECT_TRUE(m["per_behavior"][behavior].contains(key)) << behavior << " " << key;
  }
  EXPECT_EQ(m["f1"], m["f1_at"]["0.50"]);

  const auto detections = read_lines(dir + "/detections.jsonl");
  for (const auto& d : detections)
    for (const char* key : {"agent_id", "behavior", "state", "start", "end"})
      EXPECT_TRUE(d.contains(key)) << key;
  ASSERT_FALSE(detections.empty()) << "augurd published no detection";
  std::map<std::tuple<std::uint64_t, std::string, std::uint64_t>, std::vector<std::string>> life;
  for (const auto& d : detections)
    life[{d.at("agent_id"), d.at("behavior"), d.at("hypothesis")}].push_back(d.at("state"));
  for (const auto& [key, states] : life) EXPECT_EQ(states.front(), "started") << std::get<1>(key);
  EXPECT_GE(m["f1"].get<double>(), 0.0);
  EXPECT_LE(m["f1"].get<double>(), 1.0);

  // The simulator's own truth: a recording of the same run.
  const std::string recording = dir + "/same_run.jsonl";
  run_augur_sim("record -o " + recording + " --continuous --agents 2 --minutes 2 --seed 3",
                &status);
  ASSERT_EQ(status, 0);
  using Key = std::tuple<std::uint64_t, std::string, double, double>;
  std::vector<Key> expected, received;
  for (const auto& line : read_lines(recording))
    if (line.at("type") == "segment")
      expected.emplace_back(line.at("track_id"), line.at("behavior"), line.at("start"),
                            line.at("end"));
  for (const auto& line : read_lines(dir + "/truth.jsonl"))
    received.emplace_back(line.at("agent_id"), line.at("behavior"), line.at("start"),
                          line.at("end"));
  ASSERT_EQ(received.size(), expected.size());
  ASSERT_GE(expected.size(), 4u);
  std::sort(expected.begin(), expected.end());
  std::sort(received.begin(), received.end());
  int behaviors = 0;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(std::get<0>(received[i]), std::get<0>(expected[i])) << i;
    EXPECT_EQ(std::get<1>(received[i]), std::get<1>(expected[i])) << i;
    EXPECT_NEAR(std::get<2>(received[i]), std::get<2>(expected[i]), 1e-8)
        << i;  // DDS stamps are in ns
    EXPECT_NEAR(std::get<3>(received[i]), std::get<3>(expected[i]), 1e-8) << i;
    behaviors += std::get<1>(expected[i]) != "none" ? 1 : 0;
  }
  EXPECT_EQ(m["true_instances"].get<int>() + m["cut_instances"].get<int>(), behaviors);

  // A confirmed detection matches a driven behavior (IoU >= 0.5 with a true instance of the same
  // behavior on the same track id), by brute force over both files.
  bool found = false;
  for (const auto& d : detections) {
    if (d.at("state") != "ended") continue;
    for (const auto& t : read_lines(dir + "/truth.jsonl")) {
      if (t.at("agent_id") != d.at("agent_id") || t.at("behavior") != d.at("behavior")) continue;
      const double d0 = d.at("start"), d1 = d.at("end"), t0 = t.at("start"), t1 = t.at("end");
      const double overlap = std::min(d1, t1) - std::max(d0, t0);
      found = found || overlap / (std::max(d1, t1) - std::min(d0, t0)) >= 0.5;
    }
  }
  EXPECT_TRUE(found) << "no detection matches a driven behavior";
}

TEST(ContinuousExperimentSystem, WritesTheDocumentedOutputs) {
  expect_the_documented_outputs("turn_leg_ratio", 46);
}

// The density models, spotted over feature vectors (domain 174).
TEST(ContinuousExperimentSystem, SpotsTheDensityModels) {
  expect_the_documented_outputs("track_features", 174);
}

}  // namespace
