// continuous_metrics_test.cpp: segmental F1, IoU, false detections and delay on small hand-built
// sets.
#include "augur/sim/continuous_metrics.hpp"

#include <gtest/gtest.h>

namespace augur::sim {
namespace {

DetectionSample sample(std::uint64_t agent, const std::string& behavior, std::uint64_t hypothesis,
                       const std::string& state, double start, double end, double stamp) {
  return {agent, behavior, hypothesis, state, start, end, stamp};
}

// Confirmed instance [start, end] on `agent`, confirmed at `confirmed_at`.
DetectedInstance detected(std::uint64_t agent, const std::string& behavior, double start,
                          double end, double confirmed_at) {
  return {agent, behavior, 0, start, end, confirmed_at};
}

TEST(ContinuousMetrics, IntervalIou) {
  EXPECT_DOUBLE_EQ(interval_iou(0, 10, 5, 15), 5.0 / 15.0);
  EXPECT_DOUBLE_EQ(interval_iou(0, 10, 2, 8), 6.0 / 10.0);
  EXPECT_DOUBLE_EQ(interval_iou(0, 10, 0, 10), 1.0);
  EXPECT_LT(interval_iou(0, 10, 12, 20), 0.0) << "apart: negative, never a match";
}

// Truth on agent 7: rectangle [10, 40], triangle [50, 80], none [40, 50] (never scored); agent 8:
// rectangle [0, 30]. Detections:
//  a. agent 7 rectangle [12, 40]: IoU 28/30 = 0.933 -> TP, delay 41 - 40 = +1;
//  b. agent 7 rectangle [15, 38]: best match is the same (already hit) true instance -> FP;
//  c. agent 7 triangle [60, 95]: IoU 20/45 = 0.444 -> FP at 0.5, TP at 0.25 and 0.10;
//  d. agent 8 triangle [0, 30]: no true triangle on agent 8 -> FP, and a false detection;
//  e. agent 9 rectangle [10, 40]: no truth on agent 9 -> FP, and a false detection.
// At 0.50: TP 1, FP 4, FN 2 (triangle on 7, rectangle on 8): P = 1/5, R = 1/3, F1 = 2PR/(P+R) =
// 0.25. At 0.25: TP 2 (a, c), FP 3, FN 1: P = 2/5, R = 2/3, F1 = 0.5.
TEST(ContinuousMetrics, SegmentalF1AsMsTcnComputesIt) {
  const std::vector<TrueInstance> truth{{7, "rectangle", 10, 40},
                                        {7, "none", 40, 50},
                                        {7, "triangle", 50, 80},
                                        {8, "rectangle", 0, 30}};
  const std::vector<DetectedInstance> d{
      detected(7, "rectangle", 12, 40, 41), detected(7, "rectangle", 15, 38, 39),
      detected(7, "triangle", 60, 95, 70), detected(8, "triangle", 0, 30, 20),
      detected(9, "rectangle", 10, 40, 30)};
  const SegmentalScore half = segmental_score(truth, d, 0.5);
  EXPECT_EQ(half.true_positives, 1);
  EXPECT_EQ(half.false_positives, 4);
  EXPECT_EQ(half.false_negatives, 2);
  EXPECT_DOUBLE_EQ(half.precision, 0.2);
  EXPECT_DOUBLE_EQ(half.recall, 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(half.f1, 0.25);
  ASSERT_EQ(half.delays.size(), 1u);
  EXPECT_DOUBLE_EQ(half.delays[0], 1.0);
  const SegmentalScore quarter = segmental_score(truth, d, 0.25);
  EXPECT_EQ(quarter.true_positives, 2);
  EXPECT_DOUBLE_EQ(quarter.f1, 0.5);
  EXPECT_EQ(false_detections(truth, d), 2);
}

// Only instances that reached `confirmed` count, each with its final interval; their
// confirmation stamp gives the delay. Three instances on agent 3:
//  - hypothesis 1 rectangle: started, confirmed at 25, ended [10, 42] -> counted;
//  - hypothesis 2 rectangle: started, abandoned -> not counted;
//  - hypothesis 3 triangle: started, confirmed at 70 and still under way at the end [55, 71].
// Truth: rectangle [10, 40] (IoU 30/32 = 0.94), triangle [50, 80] (IoU 16/30 = 0.53): both TP,
// delays 25 - 40 = -15 and 70 - 80 = -10 -> median -12.5. 30 agent-minutes (3 agents, 10 min):
// no false detection.
TEST(ContinuousMetrics, ConfirmedInstancesAndTheFiguresOfARun) {
  const std::vector<DetectionSample> samples{sample(3, "rectangle", 1, "started", 10, 20, 20),
                                             sample(3, "rectangle", 2, "started", 30, 31, 31),
                                             sample(3, "rectangle", 1, "confirmed", 10, 25, 25),
                                             sample(3, "rectangle", 2, "abandoned", 30, 33, 33),
                                             sample(3, "rectangle", 1, "ended", 10, 42, 42),
                                             sample(3, "triangle", 3, "started", 55, 60, 60),
                                             sample(3, "triangle", 3, "confirmed", 55, 70, 70),
                                             sample(3, "triangle", 3, "started", 55, 71, 71)};
  const auto instances = confirmed_instances(samples);
  ASSERT_EQ(instances.size(), 2u);
  EXPECT_EQ(instances[0].behavior, "rectangle");
  EXPECT_EQ(instances[0].end, 42.0);
  EXPECT_EQ(instances[0].confirmed_at, 25.0);
  EXPECT_EQ(instances[1].end, 71.0);

  const std::vector<TrueInstance> truth{
      {3, "none", 0, 10}, {3, "rectangle", 10, 40}, {3, "triangle", 50, 80}};
  const auto m =
      continuous_metrics(truth, samples, {"rectangle", "triangle", "hourglass"}, 3, 600.0, 4);
  EXPECT_DOUBLE_EQ(m["f1"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(m["f1_at"]["0.10"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(m["recall"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(m["delay_s"].get<double>(), -12.5);
  EXPECT_DOUBLE_EQ(m["false_per_10min"].get<double>(), 0.0);
  EXPECT_EQ(m["identity_switches"].get<int>(), 4);
  EXPECT_DOUBLE_EQ(m["per_behavior"]["triangle"]["delay_s"].get<double>(), -10.0);
  EXPECT_EQ(m["per_behavior"]["hourglass"]["true_instances"].get<int>(), 0);
  EXPECT_DOUBLE_EQ(m["per_behavior"]["hourglass"]["f1"].get<double>(), 0.0);
  EXPECT_TRUE(m["per_behavior"]["hourglass"]["delay_s"].is_null());
}

// False detections per agent per 10 minutes: 3 false ones over 2 agents x 15 min = 3 agent-10-min.
TEST(ContinuousMetrics, FalseDetectionsPerAgentPerTenMinutes) {
  const std::vector<TrueInstance> truth{{1, "hourglass", 100, 150}};
  std::vector<DetectionSample> samples;
  for (std::uint64_t h = 1; h <= 3; ++h) {
    samples.push_back(sample(1, "rectangle", h, "confirmed", 10.0 * h, 10.0 * h + 5, 10.0 * h + 5));
  }
  samples.push_back(sample(1, "hourglass", 9, "confirmed", 140, 200, 150));  // overlaps: not false
  const auto m = continuous_metrics(truth, samples, {"hourglass", "rectangle"}, 2, 900.0, 0);
  EXPECT_DOUBLE_EQ(m["false_per_10min"].get<double>(), 1.0);
  EXPECT_EQ(m["false_detections"].get<int>(), 3);
  EXPECT_DOUBLE_EQ(m["per_behavior"]["hourglass"]["false_per_10min"].get<double>(), 0.0);
}

// No detections at all (an augurd without spotting): F1 0, recall 0, delay null.
TEST(ContinuousMetrics, NoDetectionsScoreZero) {
  const std::vector<TrueInstance> truth{{1, "hourglass", 100, 150}, {1, "none", 150, 160}};
  const auto m = continuous_metrics(truth, {}, {"hourglass"}, 1, 600.0, 0);
  EXPECT_EQ(m["f1"].get<double>(), 0.0);
  EXPECT_EQ(m["recall"].get<double>(), 0.0);
  EXPECT_EQ(m["precision"].get<double>(), 0.0);
  EXPECT_TRUE(m["delay_s"].is_null());
  EXPECT_EQ(m["true_instances"].get<int>(), 1);
}

// A run of 100 s: agent 1's triangle [80, 100] was cut short by its end (it ends within 0.5 s
// of it), agent 2's rectangle [20, 60] was not. The cut instance and agent 1's triangle
// detection overlapping it go; agent 1's rectangle detection [85, 99] is another behavior and
// stays, as does everything on agent 2.
TEST(ContinuousMetrics, InstancesCutShortByTheEndOfTheRunAreNotScored) {
  std::vector<TrueInstance> truth{
      {1, "none", 0, 80}, {1, "triangle", 80, 99.7}, {2, "rectangle", 20, 60}};
  std::vector<DetectedInstance> found{detected(1, "triangle", 82, 99, 99),
                                      detected(1, "rectangle", 85, 99, 99),
                                      detected(2, "rectangle", 21, 60, 61)};
  EXPECT_EQ(drop_cut_instances(truth, found, 100.0), 1u);
  ASSERT_EQ(truth.size(), 2u);
  EXPECT_EQ(truth[1].behavior, "rectangle");
  ASSERT_EQ(found.size(), 2u);
  EXPECT_EQ(found[0].behavior, "rectangle");
  EXPECT_EQ(found[0].agent_id, 1u);
  EXPECT_EQ(found[1].agent_id, 2u);
}

TEST(ContinuousMetrics, Median) {
  EXPECT_FALSE(median({}).has_value());
  EXPECT_EQ(*median({3.0, -1.0, 2.0}), 2.0);
  EXPECT_EQ(*median({4.0, 1.0, 2.0, 3.0}), 2.5);
}

}  // namespace
}  // namespace augur::sim
