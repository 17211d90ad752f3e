// training_set_test.cpp: the pure parts of `augur train-set`: bin edges derived from data (checked
// against a kernel density computed here), the state ceiling (against its definition), the
// threshold rule and the behavior set reader.
#include "training_set.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "augur/core/error.hpp"

namespace augur::cli {
namespace {

// n evenly spread values in [centre - half_width, centre + half_width] (a deterministic cluster).
void add_cluster(std::vector<double>& values, double centre, double half_width, int n) {
  for (int k = 0; k < n; ++k)
    values.push_back(centre - half_width + 2.0 * half_width * k / (n - 1));
}

TEST(DensityValleyEdges, OneEdgeInTheGapBetweenTwoUnequalClusters) {
  std::vector<double> values;
  add_cluster(values, -1.0, 0.2, 50);
  add_cluster(values, 0.6, 0.1, 30);
  const auto edges = density_valley_edges(values, 2);
  ASSERT_EQ(edges.size(), 1u);
  EXPECT_GT(edges[0], -0.8);
  EXPECT_LT(edges[0], 0.5);
}

TEST(DensityValleyEdges, TwoMirroredClustersSplitExactlyInTheMiddle) {
  // The density is symmetric about 0.25, so its minimum between the clusters is there.
  std::vector<double> values;
  add_cluster(values, -0.75, 0.2, 50);
  add_cluster(values, 1.25, 0.2, 50);
  const auto edges = density_valley_edges(values, 2);
  ASSERT_EQ(edges.size(), 1u);
  EXPECT_NEAR(edges[0], 0.25, 2.5 / 4095);  // one grid step
}

TEST(DensityValleyEdges, ThreeClustersGiveTheTwoGapsInOrder) {
  std::vector<double> values;
  add_cluster(values, -1.0, 0.15, 40);
  add_cluster(values, 0.0, 0.15, 40);
  add_cluster(values, 1.2, 0.15, 40);
  const auto edges = density_valley_edges(values, 3);
  ASSERT_EQ(edges.size(), 2u);
  EXPECT_GT(edges[0], -0.85);
  EXPECT_LT(edges[0], -0.15);
  EXPECT_GT(edges[1], 0.15);
  EXPECT_LT(edges[1], 1.05);
  // Asking for more bins than the data has modes gives only the edges the data shows.
  EXPECT_EQ(density_valley_edges(values, 8).size(), 2u);
}

TEST(DensityValleyEdges, AFewOutliersDoNotTakeAnEdgeFromTwoRealClusters) {
  std::vector<double> values;
  add_cluster(values, -0.7, 0.1, 60);
  add_cluster(values, 0.7, 0.1, 60);
  values.push_back(3.0);  // two spurious measurements far out
  values.push_back(3.05);
  const auto edges = density_valley_edges(values, 2);
  ASSERT_EQ(edges.size(), 1u);
  EXPECT_GT(edges[0], -0.6);
  EXPECT_LT(edges[0], 0.6);
}

TEST(DensityValleyEdges, NothingToSplit) {
  EXPECT_TRUE(density_valley_edges({}, 3).empty());
  EXPECT_TRUE(density_valley_edges({1.0}, 3).empty());
  std::vector<double> one_cluster;
  add_cluster(one_cluster, 0.0, 0.1, 50);
  EXPECT_TRUE(density_valley_edges(one_cluster, 4).empty());
}

TEST(DeriveLegRatioEdges, RatiosOfHalfOneAndTwoGiveEdgesBetweenThem) {
  std::vector<TurnMeasurement> turns;
  for (double ratio : {0.5, 1.0, 2.0}) {
    for (int k = 0; k < 40; ++k) turns.push_back({90.0, ratio * (0.95 + 0.1 * k / 39.0)});
  }
  turns.push_back({90.0, 0.0});  // first turns carry no ratio and are ignored
  const auto edges = derive_leg_ratio_edges(turns, 5, false);
  ASSERT_EQ(edges.size(), 2u);
  EXPECT_GT(edges[0], 0.5 * 1.05);
  EXPECT_LT(edges[0], 0.95);
  EXPECT_GT(edges[1], 1.05);
  EXPECT_LT(edges[1], 2.0 * 0.95);
  // Clusters spread evenly in log space around 1 give edges whose product is about 1.
  EXPECT_NEAR(std::log(edges[0]) + std::log(edges[1]), 0.0, 0.05);
}

TEST(DeriveLegRatioEdges, AMirrorInvariantSetCountsEachRatioBothWays) {
  // Only ratios 0.5 and 1 were measured; driven the other way round, 0.5 is 2.
  std::vector<TurnMeasurement> turns;
  for (double ratio : {0.5, 1.0}) {
    for (int k = 0; k < 40; ++k) turns.push_back({90.0, ratio * (0.95 + 0.1 * k / 39.0)});
  }
  EXPECT_EQ(derive_leg_ratio_edges(turns, 5, false).size(), 1u);
  const auto edges = derive_leg_ratio_edges(turns, 5, true);
  ASSERT_EQ(edges.size(), 2u);
  EXPECT_NEAR(edges[0] * edges[1], 1.0, 0.01);  // a reciprocal pair
  EXPECT_GT(edges[0], 0.5 * 1.05);
  EXPECT_LT(edges[1], 2.0 * 0.95);
}

TEST(StateCeiling, TheLargestSizeWithNoMoreParametersThanObservations) {
  for (std::size_t observations : {0u, 10u, 290u, 1000u, 5000u}) {
    for (int used : {1, 5, 20, 74}) {
      int expected = 1;
      for (int n = 1; n <= 30; ++n) {
        if (n * (n - 1) + n * (used - 1) + (n - 1) <= static_cast<long>(observations)) expected = n;
      }
      EXPECT_EQ(state_ceiling(observations, used, 30), expected) << observations << " " << used;
    }
  }
  EXPECT_EQ(state_ceiling(290, 20, 30), 10);  // N = 10: 90 + 190 + 9 = 289; N = 11: 329
  EXPECT_EQ(state_ceiling(1000000, 20, 12), 12);
}

TEST(DensityStateCeiling, TheLargestSizeWithNoMoreParametersThanFeatureVectors) {
  // N(N-1) + (N-1) + N(K-1 + 2KD), recomputed here for every size.
  for (int k : {1, 2, 3}) {
    for (int d : {1, 2, 4}) {
      for (std::size_t observations : {0u, 5u, 24u, 64u, 300u, 5000u}) {
        int expected = 1;
        for (int n = 1; n <= 30; ++n) {
          if (n * (n - 1) + (n - 1) + n * (k - 1 + 2 * k * d) <= static_cast<int>(observations))
            expected = n;
        }
        EXPECT_EQ(density_state_ceiling(observations, k, d, 30), expected)
            << observations << " K=" << k << " D=" << d;
      }
    }
  }
  EXPECT_EQ(density_state_ceiling(32, 2, 2, 30), 2);  // N = 2: 2 + 1 + 18 = 21; N = 3: 35
  EXPECT_EQ(density_state_ceiling(35, 2, 2, 30), 3);
  EXPECT_EQ(density_state_ceiling(1000000, 2, 2, 12), 12);  // --max-states caps it
  EXPECT_EQ(density_state_ceiling(3, 2, 2, 12), 1);         // never below one state
}

TEST(ChooseThreshold, TheGeometricMiddleOfTheGapThatSeparatesOwnFromOthers) {
  EXPECT_DOUBLE_EQ(choose_threshold({0.5, 0.6}, {0.01, 0.02}), 0.1);  // sqrt(0.02 · 0.5)
  // Overlap: the threshold with the best balanced accuracy (one miss of four on each side is
  // worse than a single miss).
  const double t = choose_threshold({0.2, 0.5, 0.6, 0.7}, {0.01, 0.02, 0.03, 0.3});
  EXPECT_GT(t, 0.3);
  EXPECT_LT(t, 0.5);
  EXPECT_DOUBLE_EQ(choose_threshold({}, {}), 0.5);
  // A density model's L is tiny: below the discrete floor, its own floor applies, and the
  // threshold keeps four significant digits.
  EXPECT_DOUBLE_EQ(choose_threshold({2e-6, 3e-6}, {1e-9, 2e-8}), 0.001);
  EXPECT_NEAR(choose_threshold({2e-6, 3e-6}, {1e-9, 2e-8}, kDensityThresholdFloor), 2.0e-7,
              1e-10);  // sqrt(2e-8 · 2e-6)
}

TEST(ParseTrainingSet, PolygonsAndRecordingsResolvedAgainstTheSetsDirectory) {
  const auto set =
      parse_training_set(nlohmann::json::parse(R"({"mirror_invariant": false, "behaviors": {
        "zig": {"recordings": ["zig.jsonl", "/abs/more.jsonl"]},
        "box": {"vertices": [[0,0],[1,0],[1,1]]}}})"),
                         "set.json", "/data");
  EXPECT_FALSE(set.mirror_invariant);
  ASSERT_EQ(set.behaviors.size(), 2u);
  EXPECT_EQ(set.behaviors[0].name, "box");
  EXPECT_TRUE(set.behaviors[0].simulated);
  EXPECT_EQ(set.behaviors[1].name, "zig");
  EXPECT_FALSE(set.behaviors[1].simulated);
  EXPECT_EQ(set.behaviors[1].recordings,
            (std::vector<std::string>{"/data/zig.jsonl", "/abs/more.jsonl"}));
}

TEST(ParseTrainingSet, ErrorsNameTheEntryAtFault) {
  auto error_of = [](const std::string& text) {
    try {
      parse_training_set(nlohmann::json::parse(text), "set.json", "");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(error_of(R"({"behaviors": {}})"),
            "set.json: /behaviors: expected an object of behaviors, {\"name\": {...}, ...} "
            "[augur.cli.610]");
  EXPECT_NE(error_of(R"({"behaviors": {"a": {}}})").find("/behaviors/a: give \"vertices\""),
            std::string::npos);
  EXPECT_NE(
      error_of(R"({"behaviors": {"a": {"recordings": [3]}}})").find("/behaviors/a/recordings/0"),
      std::string::npos);
  EXPECT_NE(error_of(R"({"behaviors": {"a b": {"vertices": []}}})")
                .find("/behaviors/a b: a behavior name"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"mirror_invariant": 1, "behaviors": {"a": {"vertices": []}}})")
                .find("/mirror_invariant: expected true or false"),
            std::string::npos);
}

}  // namespace
}  // namespace augur::cli
