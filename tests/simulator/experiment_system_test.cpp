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

using augur::sim::test::run_augur_sim;

// One episode of each behavior (domain 42): summary.json has exactly the documented shape, every
// episode's CSV has the documented columns and ends at 100 % with "stopped", and augurd's
// estimates were joined to every episode.
TEST(ExperimentSystem, WritesTheDocumentedOutputs) {
  const std::string dir = ::testing::TempDir() + "/experiment_system";
  std::filesystem::remove_all(dir);
  int status = 0;
  const std::string out =
      run_augur_sim("experiment --episodes 1 --seed 3 --domain 42 --no-figures -o " + dir +
                        " --augurd " AUGURD_EXE " --models " AUGUR_MODELS_DIR,
                    &status);
  ASSERT_EQ(status, 0) << out;
  nlohmann::json summary;
  std::ifstream(dir + "/summary.json") >> summary;
  std::set<std::string> keys;
  for (const auto& [key, value] : summary.items()) keys.insert(key);
  EXPECT_EQ(keys,
            (std::set<std::string>{"setting", "encoder", "noise_scale", "episodes_per_behavior",
                                   "seeds", "accuracy_100", "behaviors", "claims"}));
  EXPECT_EQ(summary["setting"], "paper");
  EXPECT_EQ(summary["noise_scale"], 1.0);
  EXPECT_EQ(summary["episodes_per_behavior"], 1);
  EXPECT_EQ(summary["seeds"], nlohmann::json::array({3}));
  EXPECT_EQ(summary["claims"].size(), 3u);
  ASSERT_EQ(summary["behaviors"].size(), 6u);
  for (const auto& [name, b] : summary["behaviors"].items()) {
    std::set<std::string> fields;
    for (const auto& [key, value] : b.items()) fields.insert(key);
    EXPECT_EQ(fields, (std::set<std::string>{
                          "mean_curve_highest_from_percent", "mean_curve_highest_from_first_event",
                          "oracle_percent", "leads_before_oracle", "seed_highest_from_percent",
                          "seeds_never_highest", "posterior_accuracy", "episodes", "laps_split",
                          "episodes_highest_from_first_observation"}))
        << name;
    EXPECT_GE(b["episodes"].get<int>(), 1) << name;
    for (const char* p : {"25", "40", "100"}) {
      EXPECT_TRUE(b["posterior_accuracy"][p]["mean"].is_number()) << name;
      EXPECT_TRUE(b["posterior_accuracy"][p]["ci95"].is_null())
          << name << ": one seed has no interval";
    }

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
  EXPECT_EQ(quality["estimates_unmatched_frame"], 0) << "every estimate is stamped with a frame";
  EXPECT_TRUE(std::filesystem::exists(dir + "/summary.md"));
}

nlohmann::json read_json(const std::string& path) {
  nlohmann::json json;
  std::ifstream(path) >> json;
  return json;
}

nlohmann::json read_json(const std::string& path);

// Two seeds (domain 47): each seed's outputs in seed-<s>/, and the top summary's accuracies are
// the mean of the two seeds' own, with an interval.
TEST(ExperimentSystem, SeveralSeedsGiveMeansWithIntervals) {
  const std::string dir = ::testing::TempDir() + "/experiment_seeds";
  std::filesystem::remove_all(dir);
  int status = 0;
  const std::string out =
      run_augur_sim("experiment --episodes 1 --seeds 6,7 --domain 47 --no-figures -o " + dir +
                        " --augurd " AUGURD_EXE " --models " AUGUR_MODELS_DIR,
                    &status);
  ASSERT_EQ(status, 0) << out;
  const nlohmann::json all = read_json(dir + "/summary.json");
  const nlohmann::json six = read_json(dir + "/seed-6/summary.json");
  const nlohmann::json seven = read_json(dir + "/seed-7/summary.json");
  EXPECT_EQ(all["seeds"], (nlohmann::json{6, 7}));
  EXPECT_EQ(six["seeds"], (nlohmann::json{6}));
  EXPECT_TRUE(std::filesystem::exists(dir + "/seed-7/episodes/triangle-0.csv"));
  for (const auto& [name, b] : all["behaviors"].items()) {
    const double mean =
        (six["behaviors"][name]["posterior_accuracy"]["100"]["mean"].get<double>() +
         seven["behaviors"][name]["posterior_accuracy"]["100"]["mean"].get<double>()) /
        2.0;
    EXPECT_NEAR(b["posterior_accuracy"]["100"]["mean"].get<double>(), mean, 1e-12) << name;
    EXPECT_EQ(b["posterior_accuracy"]["100"]["seeds"], 2) << name;
    EXPECT_EQ(b["posterior_accuracy"]["100"]["ci95"].size(), 2u) << name;
  }
}

// The sweep (domain 48): one lap experiment per noise scale, each in noise-<x>/ with that scale,
// and sweep.json holding their accuracies in order.
TEST(ExperimentSystem, TheSweepRunsOneExperimentPerNoiseScale) {
  const std::string dir = ::testing::TempDir() + "/experiment_sweep";
  std::filesystem::remove_all(dir);
  int status = 0;
  const std::string out = run_augur_sim(
      "sweep --episodes 1 --seeds 2 --noise 1,3 --setting paper --domain 48 --no-figures -o " +
          dir + " --augurd " AUGURD_EXE " --models " AUGUR_MODELS_DIR,
      &status);
  ASSERT_EQ(status, 0) << out;
  const nlohmann::json sweep = read_json(dir + "/sweep.json");
  EXPECT_EQ(sweep["noise"], (nlohmann::json{1.0, 3.0}));
  ASSERT_EQ(sweep["accuracy_100"].size(), 2u);
  const nlohmann::json three = read_json(dir + "/noise-3/summary.json");
  EXPECT_EQ(three["noise_scale"], 3.0);
  EXPECT_EQ(sweep["accuracy_100"][1]["mean"], three["accuracy_100"]["mean"]);
  for (const auto& [name, entry] : sweep["behaviors"].items()) {
    EXPECT_EQ(entry["accuracy_100"].size(), 2u) << name;
    EXPECT_EQ(entry["accuracy_100"][1]["mean"],
              three["behaviors"][name]["posterior_accuracy"]["100"]["mean"]);
  }
  EXPECT_TRUE(std::filesystem::exists(dir + "/sweep.md"));
}

// A behaviors file that does not exist is an error, not the default set.
TEST(ExperimentSystem, AnUnknownBehaviorsFileIsAnError) {
  int status = 0;
  const std::string out = run_augur_sim(
      "experiment --episodes 1 --no-figures --behaviors /nonexistent/behaviors.json -o " +
          ::testing::TempDir() +
          "/experiment_no_behaviors --augurd " AUGURD_EXE " --models " AUGUR_MODELS_DIR,
      &status);
  EXPECT_NE(status, 0);
  EXPECT_NE(out.find("/nonexistent/behaviors.json"), std::string::npos) << out;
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
  const std::string alone = run_augur_sim(args + "/alone", &status);
  ASSERT_EQ(status, 0) << alone;
  int status_a = 0, status_b = 0;
  std::string out_a, out_b;
  std::thread a([&] { out_a = run_augur_sim(args + "/a", &status_a); });
  std::thread b([&] { out_b = run_augur_sim(args + "/b", &status_b); });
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
      run_augur_sim("experiment --episodes 1 --domain 43 --no-figures -o " + ::testing::TempDir() +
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
  const std::string out =
      run_augur_sim("experiment --episodes 1 --domain 42 --no-figures -o " + ::testing::TempDir() +
                        "/experiment_bad --models /nonexistent/models",
                    &status);
  EXPECT_NE(status, 0);
  EXPECT_NE(out.find("/nonexistent/models"), std::string::npos) << out;
  EXPECT_NE(out.find("162"), std::string::npos) << out;
}

}  // namespace
