// experiment_system_test.cpp: `augur-sim experiment` end to end: the real augurd over loopback DDS.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <thread>

#include "augur/dds/participant.hpp"
#include "process_support.hpp"

namespace {

std::string run(const std::string& args, int* status) {
  return augur::sim::test::run_program(AUGUR_SIM_EXE, args, status);
}

// One episode of each behavior (domain 42): summary.json has exactly the documented shape, every
// episode's CSV has the documented columns and ends at 100 % with "stopped", and augurd's
// estimates were joined to every episode.
TEST(ExperimentSystem, WritesTheDocumentedOutputs) {
  const std::string dir = ::testing::TempDir() + "/experiment_system";
  std::filesystem::remove_all(dir);
  int status = 0;
  const std::string out = run("experiment --episodes 1 --seed 3 --domain 42 --no-figures -o " + dir +
                                  " --augurd " AUGURD_EXE " --models " AUGUR_MODELS_DIR,
                              &status);
  ASSERT_EQ(status, 0) << out;
  nlohmann::json summary;
  std::ifstream(dir + "/summary.json") >> summary;
  std::set<std::string> keys;
  for (const auto& [key, value] : summary.items()) keys.insert(key);
  EXPECT_EQ(keys, (std::set<std::string>{"setting", "encoder", "episodes_per_behavior", "seed", "behaviors"}));
  EXPECT_EQ(summary["setting"], "paper");
  EXPECT_EQ(summary["episodes_per_behavior"], 1);
  EXPECT_EQ(summary["seed"], 3);
  ASSERT_EQ(summary["behaviors"].size(), 6u);
  for (const auto& [name, b] : summary["behaviors"].items()) {
    std::set<std::string> fields;
    for (const auto& [key, value] : b.items()) fields.insert(key);
    EXPECT_EQ(fields, (std::set<std::string>{"mean_curve_highest_from_percent", "episodes_highest_from_percent",
                                             "highest_from_first_observation", "posterior_accuracy", "oracle_percent"}))
        << name;
    EXPECT_EQ(b["episodes_highest_from_percent"].size(), 1u);
    for (const char* p : {"25", "40", "100"}) EXPECT_TRUE(b["posterior_accuracy"][p].is_number()) << name;

    std::ifstream csv(dir + "/episodes/" + name + "-0.csv");
    std::string header, line, last;
    std::getline(csv, header);
    EXPECT_EQ(header.rfind("time,percent,symbol,", 0), 0u) << header;
    EXPECT_NE(header.find(name + "_L," + name + "_logp," + name + "_posterior"), std::string::npos);
    int rows = 0;
    while (std::getline(csv, line)) {
      last = line;
      ++rows;
    }
    ASSERT_GE(rows, 3) << name << ": estimates joined to the episode";
    std::stringstream fields_of_last(last);
    std::string time, percent, symbol;
    std::getline(fields_of_last, time, ',');
    std::getline(fields_of_last, percent, ',');
    std::getline(fields_of_last, symbol, ',');
    EXPECT_EQ(std::stod(percent), 100.0) << name;
    EXPECT_EQ(symbol, "73") << name
                            << ": the last event is \"stopped\" (12 x 6 turns, 1 leg progress)";
  }
  nlohmann::json quality;
  std::ifstream(dir + "/encoder.json") >> quality;
  EXPECT_GT(quality["estimates_received"].get<int>(), 20);
  EXPECT_TRUE(std::filesystem::exists(dir + "/summary.md"));
}

nlohmann::json read_json(const std::string& path) {
  nlohmann::json json;
  std::ifstream(path) >> json;
  return json;
}

// Without --domain, experiments started side by side each take a free domain: each gets
// exactly the estimates an experiment alone gets (mixed, each daemon would score both
// simulators' tracks, which share agent ids) and the same summary.
TEST(ExperimentSystem, ExperimentsSideBySideDoNotMix) {
  const std::string base = ::testing::TempDir() + "/experiment_side_by_side";
  std::filesystem::remove_all(base);
  const std::string args = "experiment --episodes 1 --seed 5 --no-figures --augurd " AUGURD_EXE
                           " --models " AUGUR_MODELS_DIR " -o " +
                           base;
  int status = 0;
  const std::string alone = run(args + "/alone", &status);
  ASSERT_EQ(status, 0) << alone;
  int status_a = 0, status_b = 0;
  std::string out_a, out_b;
  std::thread a([&] { out_a = run(args + "/a", &status_a); });
  std::thread b([&] { out_b = run(args + "/b", &status_b); });
  a.join();
  b.join();
  ASSERT_EQ(status_a, 0) << out_a;
  ASSERT_EQ(status_b, 0) << out_b;
  const auto expected = read_json(base + "/alone/encoder.json").at("estimates_received");
  EXPECT_GT(expected.get<int>(), 20);
  EXPECT_EQ(read_json(base + "/a/encoder.json").at("estimates_received"), expected);
  EXPECT_EQ(read_json(base + "/b/encoder.json").at("estimates_received"), expected);
  EXPECT_EQ(read_json(base + "/a/summary.json"), read_json(base + "/alone/summary.json"));
  EXPECT_EQ(read_json(base + "/b/summary.json"), read_json(base + "/alone/summary.json"));
}

// A --domain that other participants are on is refused before augurd starts, naming it.
TEST(ExperimentSystem, ANamedDomainInUseIsAClearError) {
  const augur::dds::Participant other(43, "");
  int status = 0;
  const std::string out =
      run("experiment --episodes 1 --domain 43 --no-figures -o " + ::testing::TempDir() +
              "/experiment_busy --augurd " AUGURD_EXE " --models " AUGUR_MODELS_DIR,
          &status);
  EXPECT_NE(status, 0);
  EXPECT_NE(out.find("domain 43"), std::string::npos) << out;
  EXPECT_NE(out.find("165"), std::string::npos) << out;
  EXPECT_FALSE(std::filesystem::exists(::testing::TempDir() + "/experiment_busy/augurd.log"))
      << "augurd never started";
}

// A missing model directory is a clear error naming it, and no augurd is left behind.
TEST(ExperimentSystem, MissingModelSetIsAClearError) {
  int status = 0;
  const std::string out = run("experiment --episodes 1 --domain 42 --no-figures -o " + ::testing::TempDir() +
                                  "/experiment_bad --models /nonexistent/models",
                              &status);
  EXPECT_NE(status, 0);
  EXPECT_NE(out.find("/nonexistent/models"), std::string::npos) << out;
  EXPECT_NE(out.find("162"), std::string::npos) << out;
}

}  // namespace
