// experiment_test.cpp: the experiment's oracle and metrics against values worked out by hand.
#include <gtest/gtest.h>

#include <cmath>

#include "augur/sim/behaviors.hpp"
#include "augur/sim/experiment_metrics.hpp"
#include "augur/sim/experiment_summary.hpp"
#include "augur/sim/oracle.hpp"

namespace augur::sim {
namespace {

EncoderSpec spec_of(const char* json) { return parse_encoder_spec(nlohmann::json::parse(json)); }

const char* kHeadingChange = R"({"name": "heading_change", "stop_time": 3.0})";
const char* kTurnLegRatio = R"({"name": "turn_leg_ratio", "stop_time": 3.0, "leg_ratio_edges": [0.56, 0.8, 1.2, 1.83]})";
const char* kTurnLegRatioWithProgress =
    R"({"name": "turn_leg_ratio", "stop_time": 3.0, "leg_ratio_edges": [0.56, 0.8, 1.2, 1.83], "leg_progress_edges": [1.2]})";

// Ideal heading-change symbols of a counter-clockwise rectangle: four 90° turns (bin 3), the
// closing one at 100 %, then "stopped" (12); corners at 3/9, 4.5/9, 7.5/9 and 9/9 of the lap.
TEST(Oracle, IdealSymbolsOfTheRectangle) {
  const auto library = BehaviorLibrary::load(AUGUR_SIM_DIR "/data/behaviors.json");
  PathParams params;
  params.heading = 0.7;
  params.scale = 1.3;
  const IdealSymbols ideal = ideal_symbols(library.find("rectangle"), params, spec_of(kHeadingChange));
  EXPECT_EQ(ideal.symbols, (std::vector<int>{3, 3, 3, 3, 12}));
  const std::vector<double> percent{100.0 / 3, 50.0, 250.0 / 3, 100.0, 100.0};
  ASSERT_EQ(ideal.percent.size(), percent.size());
  for (std::size_t k = 0; k < percent.size(); ++k) EXPECT_NEAR(ideal.percent[k], percent[k], 1e-6) << k;
}

// The paper's encoder: the rectangle is a prefix of the concave box until its closing turn
// (100 %); the concave box is told apart at its first right turn (7 of 12 m); the others at their
// second corner: triangle 6/9, trapezoid 5.5/9, convex box 4/8.387, hourglass 6/12.
// Augur's turn_leg_ratio separates the rectangle (legs 1.5/3) from the concave box (2/3) at
// their second corner: 4.5/9 and 5/12.
TEST(Oracle, OraclePercentsOfBothEncoders) {
  const auto library = BehaviorLibrary::load(AUGUR_SIM_DIR "/data/behaviors.json");
  const auto paper = oracle_percent(library.shapes(), spec_of(kHeadingChange), OracleSetup{});
  const double convex = 100.0 * 4.0 / (2.5 + 1.5 + 2 * std::hypot(1.25, 0.7217) + 1.5);
  const std::map<std::string, double> expected_paper{{"rectangle", 100.0},   {"triangle", 200.0 / 3},
                                                     {"trapezoid", 550.0 / 9}, {"convex_box", convex},
                                                     {"concave_box", 700.0 / 12}, {"hourglass", 50.0}};
  for (const auto& [name, percent] : expected_paper) {
    ASSERT_TRUE(paper.at(name).has_value()) << name;
    EXPECT_NEAR(*paper.at(name), percent, 0.05) << name;
  }
  const auto ours = oracle_percent(library.shapes(), spec_of(kTurnLegRatio), OracleSetup{});
  auto expected_ours = expected_paper;
  expected_ours["rectangle"] = 50.0;
  expected_ours["concave_box"] = 500.0 / 12;
  for (const auto& [name, percent] : expected_ours) {
    ASSERT_TRUE(ours.at(name).has_value()) << name;
    EXPECT_NEAR(*ours.at(name), percent, 0.05) << name;
  }
  // With leg progress at 1.2 the hourglass's second leg (4 m after 2 m; the triangle's and
  // trapezoid's second legs are no longer than their first) is told once it passes 2.4 m: at
  // 4.4 of 12 m. The others are told at a corner, as before. Samples are 3 cm apart: 0.5 % at
  // scale 0.5.
  const auto progress = oracle_percent(library.shapes(), spec_of(kTurnLegRatioWithProgress), OracleSetup{});
  auto expected_progress = expected_ours;
  expected_progress["hourglass"] = 100.0 * 4.4 / 12.0;
  for (const auto& [name, percent] : expected_progress) {
    ASSERT_TRUE(progress.at(name).has_value()) << name;
    EXPECT_NEAR(*progress.at(name), percent, 0.6) << name;
  }
}

// The hard setting (every start vertex): more variants can only make a behavior's oracle later.
// With heading_change the rectangle's four 90° turns are a prefix of the concave box's from its
// sixth vertex (90, 90, 90 then 90, 90, 90 cyclically) until "stopped", and the triangle's 120°
// turns start the trapezoid (from vertex 3: 120, 120, 60) and the hourglass (from vertex 3:
// 120, 120, -120) until its third, closing turn: both at 100 %.
TEST(Oracle, TheHardSettingOracleFromTheConfig) {
  const auto library = BehaviorLibrary::load(AUGUR_SIM_DIR "/data/behaviors.json");
  const OracleSetup paper = oracle_setup(experiment_setting(SimConfig{}, "paper"), library);
  const OracleSetup hard = oracle_setup(experiment_setting(SimConfig{}, "hard"), library);
  EXPECT_FALSE(paper.random_start_vertex);
  EXPECT_TRUE(hard.random_start_vertex);
  EXPECT_EQ(hard.closing_leg, SimConfig{}.experiment.closing_leg);
  const auto easy = oracle_percent(library.shapes(), spec_of(kHeadingChange), paper);
  const auto harder = oracle_percent(library.shapes(), spec_of(kHeadingChange), hard);
  EXPECT_NEAR(harder.at("rectangle").value_or(-1), 100.0, 1e-9);
  EXPECT_NEAR(harder.at("triangle").value_or(-1), 100.0, 1e-9);
  for (const auto& [name, percent] : easy) {
    ASSERT_TRUE(percent.has_value()) << name;
    EXPECT_GE(harder.at(name).value_or(101.0), *percent - 1e-9) << name;
  }
}

EpisodeScores two_model_episode() {
  // Model 0 is the truth. Events at 30 %, 55 % and 100 %.
  EpisodeScores e{"a", {}};
  e.events.push_back({1.0, 30.0, 3, {0.2, 0.4}, {-1.0, -0.5}, {0.3, 0.7}});
  e.events.push_back({2.0, 55.0, 3, {0.6, 0.1}, {-1.0, -3.0}, {0.9, 0.1}});
  e.events.push_back({3.0, 100.0, 12, {0.9, 0.0}, {-1.1, -9.0}, {1.0, 0.0}});
  return e;
}

TEST(ExperimentMetrics, CurvesHoldTheLatestEvent) {
  const auto curve = likelihood_curve(two_model_episode(), 2);
  ASSERT_EQ(curve.size(), 101u);
  EXPECT_EQ(curve[29], (std::vector<double>{0.0, 0.0}));
  EXPECT_EQ(curve[30], (std::vector<double>{0.2, 0.4}));
  EXPECT_EQ(curve[54], (std::vector<double>{0.2, 0.4}));
  EXPECT_EQ(curve[55], (std::vector<double>{0.6, 0.1}));
  EXPECT_EQ(curve[100], (std::vector<double>{0.9, 0.0}));
  EXPECT_EQ(highest_from_percent(curve, 0), 55);
  EXPECT_FALSE(highest_from_percent(curve, 1).has_value());
  const auto mean = mean_curve({curve, likelihood_curve(EpisodeScores{"a", {}}, 2)});
  EXPECT_DOUBLE_EQ(mean[60][0], 0.3);
}

TEST(ExperimentMetrics, FirstObservationAndPosteriorAtPercent) {
  const auto e = two_model_episode();
  EXPECT_FALSE(highest_from_first_observation(e, 0));
  EXPECT_FALSE(most_likely_at(e, 25.0).has_value());  // nothing observed by 25 %
  EXPECT_EQ(most_likely_at(e, 40.0), 1u);
  EXPECT_EQ(most_likely_at(e, 100.0), 0u);
  auto early = e;
  early.events[0].likelihood = {0.5, 0.4};
  EXPECT_TRUE(highest_from_first_observation(early, 0));
}

// A tie or an all-zero posterior is no answer, as in augurd.
TEST(ExperimentMetrics, ATieOrAZeroPosteriorIsNone) {
  auto e = two_model_episode();
  e.events.back().posterior = {0.5, 0.5};
  EXPECT_FALSE(most_likely_at(e, 100.0).has_value());
  e.events.back().posterior = {0.0, 0.0};
  EXPECT_FALSE(most_likely_at(e, 100.0).has_value());
}

// On a mean curve, "from the first observation" starts where some L first rises above 0.
TEST(ExperimentMetrics, HighestFromTheFirstEventOfAMeanCurve) {
  std::vector<std::vector<double>> curve(101, std::vector<double>{0.0, 0.0});
  for (int p = 20; p <= 100; ++p) curve[static_cast<std::size_t>(p)] = {0.5, 0.3};
  EXPECT_TRUE(highest_from_first_event(curve, 0));
  EXPECT_FALSE(highest_from_first_event(curve, 1));
  curve[20] = {0.3, 0.3};  // a tie at the first event
  EXPECT_FALSE(highest_from_first_event(curve, 0));
  EXPECT_FALSE(highest_from_first_event(std::vector<std::vector<double>>(101, {0.0, 0.0}), 0));
}

// The interval worked out by hand: values 0.9, 1.0, 0.8: mean 0.9, s = 0.1, t(0.975, 2) = 4.303,
// half-width 4.303 * 0.1 / sqrt(3) = 0.24843; the upper end is clipped to 1.
TEST(ExperimentSummary, StudentIntervalOverSeeds) {
  const Interval i = mean_interval({0.9, 1.0, 0.8}, 0.0, 1.0);
  EXPECT_EQ(i.n, 3u);
  EXPECT_NEAR(i.mean, 0.9, 1e-12);
  ASSERT_TRUE(i.low && i.high);
  EXPECT_NEAR(*i.low, 0.9 - 0.248434, 1e-5);
  EXPECT_EQ(*i.high, 1.0);
  const Interval one = mean_interval({0.7}, 0.0, 1.0);
  EXPECT_EQ(one.mean, 0.7);
  EXPECT_FALSE(one.low.has_value());
  const Interval five = mean_interval({1, 2, 3, 4, 5}, 0.0, 10.0);  // s = 1.5811, t(4) = 2.776
  EXPECT_NEAR(*five.high - five.mean, 2.776 * 1.58113883 / std::sqrt(5.0), 1e-6);
}

// Two seeds combined: accuracies are the mean of the seeds', the mean curve is over every episode,
// and the claims are counted on the mean curves, with the oracle beside them but not in the verdict.
TEST(ExperimentSummary, SeedsCombineAndClaimsUseTheMeanCurves) {
  ExperimentDescription d;
  d.setting = "paper";
  d.encoder = "test";
  d.episodes_per_behavior = 2;
  d.models = {"a", "b"};
  d.oracle_percent = {{"a", 50.0}, {"b", std::nullopt}};
  auto figures_of = [](std::uint64_t seed, double a_right, double a_level) {
    SeedFigures f;
    f.seed = seed;
    f.confusion = {{1, 1, 0}, {0, 2, 0}};
    f.laps = 4;
    std::vector<std::vector<double>> curve(101, std::vector<double>{0.0, 0.0});
    for (int p = 10; p <= 100; ++p) curve[static_cast<std::size_t>(p)] = {a_level, 0.2};
    f.behaviors["a"] = {2, 0, {{25, a_right}, {40, a_right}, {100, a_right}}, curve, {}, 0};
    std::vector<std::vector<double>> b_curve(101, std::vector<double>{0.0, 0.0});
    for (int p = 60; p <= 100; ++p) b_curve[static_cast<std::size_t>(p)] = {0.1, 0.9};
    f.behaviors["b"] = {2, 1, {{25, 0.0}, {40, 0.0}, {100, 1.0}}, b_curve, {}, 0};
    return f;
  };
  const ExperimentSummary s = summarize(d, {figures_of(1, 0.5, 0.4), figures_of(2, 1.0, 0.0)});
  const BehaviorSummary& a = s.behaviors.at("a");
  EXPECT_NEAR(a.accuracy.at(100).mean, 0.75, 1e-12);
  EXPECT_NEAR(a.mean_curve[50][0], 0.2, 1e-12);  // (0.4 + 0.0) / 2
  EXPECT_EQ(a.mean_curve_highest_from, std::nullopt);  // 0.2 vs 0.2: a tie is not highest
  EXPECT_EQ(a.seeds_never_highest, 1u);
  const BehaviorSummary& b = s.behaviors.at("b");
  EXPECT_EQ(b.mean_curve_highest_from, 60);
  EXPECT_TRUE(b.mean_curve_highest_from_first_event);
  EXPECT_TRUE(b.leads_before_oracle);  // no oracle percent: the symbols never tell it apart
  EXPECT_EQ(b.laps_split, 2u);
  EXPECT_EQ(s.confusion[0][0], 2);
  EXPECT_NEAR(s.accuracy_100.mean, (0.75 + 1.0) / 2, 1e-12);
  const nlohmann::json json = summary_json(s);
  EXPECT_EQ(json["seeds"], (nlohmann::json{1, 2}));
  EXPECT_EQ(json["claims"][0]["behaviors_meeting"], 0);  // nobody by 40 %
  EXPECT_EQ(json["claims"][0]["met"], false);
  EXPECT_EQ(json["claims"][2]["behaviors_meeting"], 1);  // b from its first event: half of two
  EXPECT_EQ(json["claims"][2]["met"], true);
  const std::string md = summary_markdown(s);
  EXPECT_NE(md.find("| b | 60 % |"), std::string::npos) << md;
  EXPECT_NE(md.find("t/T_i"), std::string::npos);
}

TEST(ExperimentMetrics, SymbolMatchCountsMissedAndSpurious) {
  const auto m = match_symbols({3, 3, 3, 3, 12}, {3, 5, 3, 3, 12});
  EXPECT_EQ(m.matched, 4u);
  EXPECT_EQ(m.missed, 1u);
  EXPECT_EQ(m.spurious, 1u);
  const auto none = match_symbols({3, 3}, {});
  EXPECT_EQ(none.missed, 2u);
  EXPECT_EQ(none.spurious, 0u);
}

}  // namespace
}  // namespace augur::sim
