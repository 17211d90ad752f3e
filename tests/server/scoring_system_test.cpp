// scoring_system_test.cpp: estimates published by augurd agree with batch HMM math done here.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>

#include "augur/core/algorithms.hpp"
#include "augur/core/density_algorithms.hpp"
#include "augur/core/feature_encoder.hpp"
#include "augur/core/model.hpp"
#include "system_support.hpp"

namespace augur::test {
namespace {

/// P(O_{t+1} | O_1..t) by the plain (unscaled) forward recursion, written out here.
std::vector<double> next_symbol_by_enumeration(const Hmm& hmm, const std::vector<int>& symbols) {
  Eigen::VectorXd alpha = hmm.pi().cwiseProduct(hmm.B().col(symbols[0]));
  for (std::size_t t = 1; t < symbols.size(); ++t) {
    alpha = (hmm.A().transpose() * alpha).cwiseProduct(hmm.B().col(symbols[t]));
  }
  const Eigen::VectorXd next_state = hmm.A().transpose() * (alpha / alpha.sum());
  std::vector<double> next;
  for (int k = 0; k < hmm.num_symbols(); ++k) next.push_back(next_state.dot(hmm.B().col(k)));
  return next;
}

// Every estimate of an observation stream carries, for each model, the batch log P of the
// symbols so far, the exclusive posterior, t / T as the fraction, and the most likely model's
// next-symbol distribution.
TEST(ScoringSystem, ObservationEstimatesMatchBatchScoring) {
  TempDir models;
  const ModelSpec alpha{"alpha", external_encoder(4), 3, 4, 41, 5.0};
  const ModelSpec beta{"beta", external_encoder(4), 2, 4, 42, 10.0};
  write_model(models.file("alpha.json"), alpha);
  write_model(models.file("beta.json"), beta);
  Daemon daemon(65, models.path(), {"--workers", "3", "--recognition", "episodes"});
  TestBus bus(65);
  bus.wait_for_daemon();

  const std::vector<int> symbols{3, 0, 0, 2, 1, 3, 3, 0};
  for (std::size_t i = 0; i < symbols.size(); ++i)
    bus.publish_observation(12345, "test", symbols[i], i + 1, 100.0 + i);
  const auto estimates = bus.take_estimates(symbols.size());
  ASSERT_EQ(estimates.size(), symbols.size()) << daemon.log();

  const Hmm hmms[2] = {model_hmm(alpha), model_hmm(beta)};
  const double lengths[2] = {5.0, 10.0};
  for (std::size_t t = 1; t <= symbols.size(); ++t) {
    const auto& estimate = estimates[t - 1];
    const std::vector<int> prefix(symbols.begin(), symbols.begin() + static_cast<long>(t));
    EXPECT_EQ(estimate.at("agent_id"), 12345u);
    EXPECT_EQ(estimate.at("episode"), 1);
    EXPECT_EQ(estimate.at("t"), t);
    EXPECT_EQ(estimate.at("symbol"), symbols[t - 1]);
    double log_p[2];
    for (int m = 0; m < 2; ++m) {
      const auto& score = estimate.at("scores")[static_cast<std::size_t>(m)];
      log_p[m] = log_likelihood(hmms[m], prefix);
      EXPECT_NEAR(score.at("log_p").get<double>(), log_p[m], 1e-9);
      EXPECT_NEAR(score.at("fraction").get<double>(), t / lengths[m], 1e-12);
      EXPECT_GE(score.at("likelihood").get<double>(), 0.0);
      EXPECT_LE(score.at("likelihood").get<double>(), 1.0 + 1e-12);
    }
    const double posterior_alpha = 1.0 / (1.0 + std::exp(log_p[1] - log_p[0]));
    EXPECT_NEAR(estimate.at("scores")[0].at("posterior").get<double>(), posterior_alpha, 1e-9);
    const int best = posterior_alpha >= 0.5 ? 0 : 1;
    EXPECT_EQ(estimate.at("most_likely"), best == 0 ? "alpha" : "beta");
    const auto expected_next = next_symbol_by_enumeration(hmms[best], prefix);
    for (std::size_t k = 0; k < expected_next.size(); ++k) {
      EXPECT_NEAR(estimate.at("next_symbol_probabilities")[k].get<double>(), expected_next[k],
                  1e-9);
    }
  }
}

/// Drives a square of 2 m sides at 0.5 m/s, 20 Hz, counter-clockwise from heading 0.
std::vector<std::pair<double, TestBus::TrackState>> square_track(std::uint64_t agent,
                                                                 double start) {
  std::vector<std::pair<double, TestBus::TrackState>> samples;
  double t = start;
  const double speed = 0.5;
  const double pi = 3.14159265358979323846;
  for (int leg = 0; leg < 5; ++leg) {
    const double heading = leg * pi / 2;
    for (int i = 0; i < 80; ++i, t += 0.05) {
      samples.push_back({t, {agent, 0, 0, speed * std::cos(heading), speed * std::sin(heading)}});
    }
  }
  return samples;
}

// Tracks are encoded with the model's heading-change encoder: a square gives one symbol per
// corner (90° = symbol 3 with 30° bins), scored like the batch log-likelihood. (Scored inline
// on the DDS thread: --workers 0.)
TEST(ScoringSystem, TracksAreEncodedAndScored) {
  TempDir models;
  const ModelSpec square{"square", {{"name", "heading_change"}}, 2, 12, 51, 4.0};
  write_model(models.file("square.json"), square);
  Daemon daemon(66, models.path(), {"--workers", "0"});
  TestBus bus(66);
  bus.wait_for_daemon();

  for (const auto& [t, track] : square_track(77, 1000.0)) bus.publish_tracks({track}, t);
  const auto estimates = bus.take_estimates(4);
  ASSERT_EQ(estimates.size(), 4u) << daemon.log();
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(estimates[i].at("symbol"), 3);
    EXPECT_EQ(estimates[i].at("t"), i + 1);
    EXPECT_EQ(estimates[i].at("header").at("frame_id"), "map");
    EXPECT_NEAR(estimates[i].at("scores")[0].at("log_p").get<double>(),
                log_likelihood(model_hmm(square), std::vector<int>(i + 1, 3)), 1e-9);
  }
}

// Many agents interleaved in the same frames are scored independently, whichever worker owns them.
TEST(ScoringSystem, AgentsInterleavedInFramesAreIndependent) {
  TempDir models;
  const ModelSpec alpha{"alpha", external_encoder(3), 2, 3, 61};
  write_model(models.file("alpha.json"), alpha);
  Daemon daemon(67, models.path(), {"--workers", "4"});
  TestBus bus(67);
  bus.wait_for_daemon();
  constexpr int kAgents = 20;
  constexpr int kSteps = 5;
  for (int step = 0; step < kSteps; ++step) {
    for (int agent = 0; agent < kAgents; ++agent) {
      bus.publish_observation(static_cast<std::uint64_t>(agent), "test",
                              static_cast<std::uint32_t>((agent + step) % 3),
                              static_cast<std::uint64_t>(step + 1), 1.0 + step);
    }
  }
  const auto estimates = bus.take_estimates(kAgents * kSteps);
  ASSERT_EQ(estimates.size(), static_cast<std::size_t>(kAgents * kSteps));
  const Hmm hmm = model_hmm(alpha);
  for (const auto& estimate : estimates) {
    if (estimate.at("t") != kSteps) continue;
    const int agent = estimate.at("agent_id").get<int>();
    std::vector<int> symbols;
    for (int step = 0; step < kSteps; ++step) symbols.push_back((agent + step) % 3);
    EXPECT_NEAR(estimate.at("scores")[0].at("log_p").get<double>(), log_likelihood(hmm, symbols),
                1e-9);
  }
}

// A density model (Gaussian emissions over turn_deg and log_leg_ratio) is fed the feature vector
// of each corner of a track: one estimate per corner, with no symbol, in the episodes mode, its
// log p that of the features the track encoder measures (a turn within a degree of 90°, a leg
// ratio of 1 after the first) under the model's density. (Spotted in the continuous mode:
// ContinuousExperimentSystem.SpotsTheDensityModels.)
TEST(ScoringSystem, DensityModelsScoreTheFeaturesOfTracks) {
  TempDir models;
  const nlohmann::json model = {
      {"format", "augur.behavior/1"},
      {"name", "corners"},
      {"version", "1"},
      {"encoder", {{"name", "track_features"}, {"features", {"turn_deg", "log_leg_ratio"}}}},
      {"hmm",
       {{"pi", {1.0}},
        {"A", {{1.0}}},
        {"emissions",
         {{{"weights", {1.0}}, {"means", {{90.0, 0.0}}}, {"variances", {{25.0, 0.01}}}}}}}},
      {"expected_length", 4},
      {"threshold", 0.01}};
  write_file(models.file("corners.json"), model.dump());
  Daemon daemon(171, models.path(), {"--workers", "0", "--recognition", "episodes"});
  TestBus bus(171);
  bus.wait_for_daemon();

  // A 2 m square at 0.5 m/s, 20 Hz, positions integrated from the velocity.
  std::vector<std::pair<double, TestBus::TrackState>> samples;
  std::vector<TrackSample> track;
  double x = 0.0, y = 0.0, t = 500.0;
  for (int leg = 0; leg < 5; ++leg) {
    const double heading = leg * M_PI / 2;
    for (int i = 0; i < 80; ++i, t += 0.05) {
      const double vx = 0.5 * std::cos(heading), vy = 0.5 * std::sin(heading);
      samples.push_back({t, {9, x, y, vx, vy}});
      track.push_back({t, x, y, vx, vy});
      x += vx * 0.05;
      y += vy * 0.05;
    }
  }
  for (const auto& [when, state] : samples) bus.publish_tracks({state}, when);
  const auto estimates = bus.take_estimates(4);
  ASSERT_EQ(estimates.size(), 4u) << daemon.log();

  const DensityBehaviorModel density = density_behavior_model_from_json(model, "corners.json");
  FeatureEncoder encoder(density.encoder);
  std::vector<Eigen::VectorXd> features;
  for (const TrackSample& sample : track) {
    if (auto f = encoder.observe(sample)) features.push_back(*f);
  }
  ASSERT_EQ(features.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR(features[i](0), 90.0, 1.0);
    EXPECT_NEAR(features[i](1), 0.0, 0.05);
    FeatureSequence prefix(static_cast<Eigen::Index>(i + 1), 2);
    for (std::size_t k = 0; k <= i; ++k)
      prefix.row(static_cast<Eigen::Index>(k)) = features[k].transpose();
    const auto& estimate = estimates[i];
    EXPECT_EQ(estimate.at("encoder"), "track_features");
    EXPECT_EQ(estimate.at("symbol"), 4294967295u);
    EXPECT_EQ(estimate.at("t"), i + 1);
    EXPECT_EQ(estimate.at("scores")[0].at("model"), "corners");
    EXPECT_NEAR(estimate.at("scores")[0].at("log_p").get<double>(),
                log_likelihood(density.hmm, prefix), 1e-9);
    EXPECT_GT(estimate.at("scores")[0].at("likelihood").get<double>(), 0.0);
    EXPECT_LE(estimate.at("scores")[0].at("likelihood").get<double>(), 1.0 + 1e-12);
    EXPECT_TRUE(estimate.at("next_symbol_probabilities").empty());
  }
}

#if defined(AUGUR_DENSITY_PLUGIN_PATH) && defined(AUGUR_DENSITY_PLUGIN_JSON)
// An exported density plugin (plugin ABI 1.1, feature vectors) is served like the density model
// file it came from: augurd feeds it the track_features encoder's vectors, and each estimate gives
// it the JSON model's log p, L, posterior and flags, bit for bit (the JSON model is served beside
// it under another name, so both are scored on the same vectors in the same estimate).
TEST(ScoringSystem, ExportedDensityPluginScoresLikeItsJsonModel) {
  TempDir models;
  std::filesystem::copy_file(AUGUR_DENSITY_PLUGIN_PATH, models.file("rectangle.so"));
  nlohmann::json twin = read_json_file(AUGUR_DENSITY_PLUGIN_JSON);
  twin["name"] = "rectangle_json";
  write_file(models.file("rectangle_json.json"), twin.dump());
  Daemon daemon(172, models.path(), {"--workers", "0"});
  TestBus bus(172);
  bus.wait_for_daemon();
  const auto catalog =
      bus.wait_for_catalog([](const nlohmann::json& c) { return c.at("models").size() == 2; });
  ASSERT_TRUE(catalog.has_value()) << daemon.log();
  for (const auto& model : catalog->at("models")) {
    EXPECT_EQ(model.at("status"), "loaded") << model.dump();
    EXPECT_EQ(model.at("kind"), model.at("name") == "rectangle" ? "so" : "json") << model.dump();
  }
  EXPECT_EQ(catalog->at("models")[0].at("encoder"), catalog->at("models")[1].at("encoder"));

  // Two laps of a 3 x 1.5 m rectangle at 0.5 m/s, 20 Hz, with a 100° corner in the second lap,
  // positions integrated from the velocity.
  std::vector<std::pair<double, TestBus::TrackState>> samples;
  std::vector<TrackSample> track;
  double x = 0.0, y = 0.0, t = 500.0, heading = 0.0;
  const double legs[9] = {3.0, 1.5, 3.0, 1.5, 3.0, 1.5, 3.0, 1.5, 3.0};
  for (int leg = 0; leg < 9; ++leg) {
    for (int i = 0; i < static_cast<int>(legs[leg] / 0.025); ++i, t += 0.05) {
      const double vx = 0.5 * std::cos(heading), vy = 0.5 * std::sin(heading);
      samples.push_back({t, {11, x, y, vx, vy}});
      track.push_back({t, x, y, vx, vy});
      x += vx * 0.05;
      y += vy * 0.05;
    }
    heading += (leg == 5 ? 100.0 : 90.0) * M_PI / 180.0;
  }
  for (const auto& [when, state] : samples) bus.publish_tracks({state}, when);

  const DensityBehaviorModel density = load_density_behavior_model(AUGUR_DENSITY_PLUGIN_JSON);
  FeatureEncoder encoder(density.encoder);
  std::vector<Eigen::VectorXd> features;
  for (const TrackSample& sample : track) {
    if (auto f = encoder.observe(sample)) features.push_back(*f);
  }
  ASSERT_EQ(features.size(), 8u);
  const auto estimates = bus.take_estimates(features.size());
  ASSERT_EQ(estimates.size(), features.size()) << daemon.log();
  std::size_t first_episode = 0;
  for (std::size_t i = 0; i < estimates.size(); ++i) {
    const auto& estimate = estimates[i];
    EXPECT_EQ(estimate.at("encoder"), "track_features");
    EXPECT_EQ(estimate.at("symbol"), 4294967295u);
    ASSERT_EQ(estimate.at("scores").size(), 2u) << estimate.dump();
    const auto& plugin = estimate.at("scores")[0];
    const auto& json = estimate.at("scores")[1];
    ASSERT_EQ(plugin.at("model"), "rectangle");
    ASSERT_EQ(json.at("model"), "rectangle_json");
    for (const char* field :
         {"log_p", "likelihood", "posterior", "fraction", "occurring", "normalizer_exact"}) {
      EXPECT_EQ(plugin.at(field), json.at(field)) << field << " at t = " << estimate.at("t");
    }
    // And both are what core computes for the vectors the encoder measures (first episode).
    if (estimate.at("episode") != estimates[0].at("episode")) continue;
    ASSERT_EQ(estimate.at("t"), i + 1);
    ++first_episode;
    FeatureSequence prefix(static_cast<Eigen::Index>(i + 1), 2);
    for (std::size_t k = 0; k <= i; ++k) {
      prefix.row(static_cast<Eigen::Index>(k)) = features[k].transpose();
    }
    EXPECT_NEAR(plugin.at("log_p").get<double>(), log_likelihood(density.hmm, prefix), 1e-9);
  }
  EXPECT_GE(first_episode, 4u);  // a whole lap in one episode
}
#endif

#if defined(AUGUR_RAW_PLUGIN_PATH) && defined(AUGUR_SYMBOL_PLUGIN_PATH)
// Compiled .so models are served like JSON ones: listed with kind "so"; a plugin that consumes
// raw track samples gets the agent's track and publishes one estimate per event it detects.
TEST(ScoringSystem, PluginModelsAreServed) {
  TempDir models;
  std::filesystem::copy_file(AUGUR_RAW_PLUGIN_PATH, models.file("square_cdhmm.so"));
  std::filesystem::copy_file(AUGUR_SYMBOL_PLUGIN_PATH, models.file("zigzag_demo.so"));
  Daemon daemon(68, models.path());
  TestBus bus(68);
  bus.wait_for_daemon();
  const auto catalog =
      bus.wait_for_catalog([](const nlohmann::json& c) { return c.at("models").size() == 2; });
  ASSERT_TRUE(catalog.has_value()) << daemon.log();
  std::string raw_model;
  for (const auto& model : catalog->at("models")) {
    EXPECT_EQ(model.at("kind"), "so");
    EXPECT_EQ(model.at("status"), "loaded") << model.dump();
    if (model.at("encoder") == "raw") raw_model = model.at("name");
  }
  ASSERT_FALSE(raw_model.empty());

  for (const auto& [t, track] : square_track(5, 10.0)) bus.publish_tracks({track}, t);
  std::vector<nlohmann::json> raw;
  for (const auto& estimate : bus.take_estimates(100, 3s)) {  // zigzag_demo may publish too
    if (estimate.at("encoder") == "raw") raw.push_back(estimate);
  }
  ASSERT_EQ(raw.size(), 4u) << daemon.log();
  for (std::size_t i = 0; i < raw.size(); ++i) {
    EXPECT_EQ(raw[i].at("t"), i + 1);
    ASSERT_EQ(raw[i].at("scores").size(), 1u);
    EXPECT_EQ(raw[i].at("scores")[0].at("model"), raw_model);
    EXPECT_EQ(raw[i].at("most_likely"), raw_model);
    EXPECT_EQ(raw[i].at("next_symbol_probabilities").size(), 12u);
  }
}
#endif

#if defined(AUGUR_RAW_PLUGIN_PATH) && defined(AUGUR_RAW_TWIN_PLUGIN_PATH)
// Two raw-sample plugins at once: each publishes its own estimates, and each estimate names its
// own model as the most likely (it used to name the first model's for both).
TEST(ScoringSystem, TwoRawPluginsEachNameTheirOwnModel) {
  TempDir models;
  std::filesystem::copy_file(AUGUR_RAW_PLUGIN_PATH, models.file("square_cdhmm.so"));
  std::filesystem::copy_file(AUGUR_RAW_TWIN_PLUGIN_PATH, models.file("square_cdhmm_twin.so"));
  Daemon daemon(69, models.path());
  TestBus bus(69);
  bus.wait_for_daemon();
  ASSERT_TRUE(
      bus.wait_for_catalog([](const nlohmann::json& c) { return c.at("models").size() == 2; })
          .has_value())
      << daemon.log();
  for (const auto& [t, track] : square_track(5, 10.0)) bus.publish_tracks({track}, t);
  std::map<std::string, int> by_model;
  for (const auto& estimate : bus.take_estimates(8, 5s)) {
    ASSERT_EQ(estimate.at("scores").size(), 1u);
    const std::string model = estimate.at("scores")[0].at("model");
    EXPECT_EQ(estimate.at("most_likely"), model);
    ++by_model[model];
  }
  EXPECT_EQ(by_model["square_cdhmm"], 4) << daemon.log();
  EXPECT_EQ(by_model["square_cdhmm_twin"], 4) << daemon.log();
}
#endif

}  // namespace
}  // namespace augur::test
