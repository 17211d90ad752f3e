// mirror_test.cpp: mirror symmetry: the encoders' symbol mirror, canonical handedness,
// mirror-tied models (against the base model's own likelihoods), the model-file check, and every
// shipped model scoring a lap and its mirror image the same.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>

#include "augur/core/algorithms.hpp"
#include "augur/core/density_algorithms.hpp"
#include "augur/core/encoder.hpp"
#include "augur/core/mirror.hpp"
#include "augur/core/model.hpp"
#include "density_test_support.hpp"

namespace {

using augur::Sequence;

augur::EncoderSpec turn_leg_ratio() {
  return augur::parse_encoder_spec(nlohmann::json::parse(
      R"({"name": "turn_leg_ratio", "stop_time": 3.0, "leg_ratio_edges": [0.56, 0.8, 1.2, 1.83],
          "leg_progress_edges": [1.2]})"));
}

Sequence mirrored(const Sequence& sequence, const augur::SymbolMirror& mirror) {
  Sequence out;
  for (const int s : sequence) out.push_back(mirror[static_cast<std::size_t>(s)]);
  return out;
}

// A random dense HMM with every probability above 0.
augur::Hmm random_hmm(int states, int symbols, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.05, 1.0);
  auto rows = [&](int r, int c) {
    Eigen::MatrixXd m(r, c);
    for (int i = 0; i < r; ++i) {
      for (int j = 0; j < c; ++j) m(i, j) = u(rng);
      m.row(i) /= m.row(i).sum();
    }
    return m;
  };
  const Eigen::MatrixXd pi = rows(1, states);
  return augur::Hmm(pi.row(0).transpose(), rows(states, states), rows(states, symbols));
}

TEST(MirrorSymbols, TurnsChangeSignAndEverythingElseIsItsOwnImage) {
  const augur::EncoderSpec spec = turn_leg_ratio();
  const auto& p = spec.track;
  const auto mirror = spec.mirror_symbols();
  ASSERT_EQ(static_cast<int>(mirror.size()), spec.alphabet_size());
  // Written out: a +90° turn (bin 3) with ratio bin 2 is symbol 3*6+2 = 20; at -90° (bin 9) 9*6+2 = 56.
  EXPECT_EQ(mirror[20], 56);
  EXPECT_EQ(mirror[56], 20);
  EXPECT_EQ(mirror[0 * 6 + 4], 0 * 6 + 4);  // bin 0 and bin 6 (±180°) are their own images
  EXPECT_EQ(mirror[6 * 6 + 1], 6 * 6 + 1);
  EXPECT_EQ(mirror[static_cast<std::size_t>(p.progress_symbol(0))], p.progress_symbol(0));
  EXPECT_EQ(mirror[static_cast<std::size_t>(p.stop_symbol())], p.stop_symbol());
  for (std::size_t k = 0; k < mirror.size(); ++k) EXPECT_EQ(mirror[static_cast<std::size_t>(mirror[k])], static_cast<int>(k));
  const auto external = augur::parse_encoder_spec(
      nlohmann::json::parse(R"({"name": "external", "channel": "gestures", "alphabet_size": 4})"));
  EXPECT_TRUE(external.mirror_symbols().empty());
}

// A noisy polygon lap and its exact reflection (y -> -y) give mirror-image symbols.
TEST(MirrorSymbols, AReflectedTrackEmitsTheMirrorSymbols) {
  const augur::EncoderSpec spec = turn_leg_ratio();
  const auto mirror = spec.mirror_symbols();
  const std::vector<std::pair<double, double>> polygon = {{0, 0}, {3.5, 0}, {2.5, 1.7321}, {1.0, 1.7321}};
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 0.01);
  std::vector<augur::TrackSample> track;
  double t = 0.0;
  for (std::size_t i = 0; i <= polygon.size(); ++i) {
    const auto [ax, ay] = polygon[i % polygon.size()];
    const auto [bx, by] = polygon[(i + 1) % polygon.size()];
    const double length = std::hypot(bx - ax, by - ay);
    const double vx = 0.3 * (bx - ax) / length, vy = 0.3 * (by - ay) / length;
    for (double s = 0.0; s < length; s += 0.03, t += 0.1) {
      track.push_back({t, ax + (bx - ax) * s / length + noise(rng), ay + (by - ay) * s / length + noise(rng),
                       vx + noise(rng), vy + noise(rng)});
    }
  }
  for (int k = 0; k < 50; ++k, t += 0.1) track.push_back({t, 0.0, 0.0, 0.0, 0.0});  // the end stop
  std::vector<augur::TrackSample> reflected = track;
  for (auto& sample : reflected) {
    sample.y = -sample.y;
    sample.vy = -sample.vy;
  }
  auto encode = [&](const std::vector<augur::TrackSample>& samples) {
    augur::TrackEncoder encoder(spec.track);
    Sequence symbols;
    for (const auto& sample : samples) {
      if (auto symbol = encoder.observe(sample)) symbols.push_back(*symbol);
    }
    return symbols;
  };
  const Sequence original = encode(track);
  ASSERT_GE(original.size(), 5u);  // four turns and "stopped" at least
  EXPECT_EQ(encode(reflected), mirrored(original, mirror));
}

TEST(CanonicalHandedness, ASequenceAndItsMirrorImageBecomeOne) {
  const auto mirror = turn_leg_ratio().mirror_symbols();
  const Sequence clockwise = {56, 8 * 6 + 3, 73, 56};   // -90°, -120°, progress, -90°
  const Sequence counter = mirrored(clockwise, mirror);  // +90°, +120°, ...
  EXPECT_EQ(augur::canonical_handedness(clockwise, mirror), counter);
  EXPECT_EQ(augur::canonical_handedness(counter, mirror), counter);
  // Symbols that are their own images decide nothing; the first handed one decides.
  const Sequence lead = {72, 6 * 6 + 1, 56};
  EXPECT_EQ(augur::canonical_handedness(lead, mirror), (Sequence{72, 6 * 6 + 1, 20}));
  EXPECT_THROW(augur::canonical_handedness({999}, mirror), std::invalid_argument);
}

// P(O | tied) = (P(O | base) + P(mirror(O) | base)) / 2, from the base model's own forward pass.
TEST(MirrorTied, ScoresTheMeanOfBothHandednessesOfTheBase) {
  const augur::EncoderSpec spec = turn_leg_ratio();
  const auto mirror = spec.mirror_symbols();
  const augur::Hmm base = random_hmm(5, spec.alphabet_size(), 3);
  const augur::Hmm tied = augur::mirror_tied(base, mirror);
  ASSERT_EQ(tied.num_states(), 10);
  EXPECT_FALSE(augur::check_mirror_tied(tied, mirror).has_value());
  for (const auto& sampled : augur::sample(base, 20, 12, 11)) {
    const Sequence& o = sampled.symbols;
    const double a = augur::log_likelihood(base, o), b = augur::log_likelihood(base, mirrored(o, mirror));
    const double expected = std::max(a, b) + std::log1p(std::exp(-std::abs(a - b))) - std::log(2.0);
    EXPECT_NEAR(augur::log_likelihood(tied, o), expected, 1e-9);
    EXPECT_NEAR(augur::log_likelihood(tied, mirrored(o, mirror)), augur::log_likelihood(tied, o), 1e-12);
  }
  EXPECT_THROW(augur::mirror_tied(base, {0, 1}), std::invalid_argument);
}

TEST(MirrorTied, TheModelFileCheckNamesTheUntiedCell) {
  const augur::EncoderSpec spec = turn_leg_ratio();
  const augur::Hmm tied = augur::mirror_tied(random_hmm(3, spec.alphabet_size(), 5), spec.mirror_symbols());
  nlohmann::json model = {{"format", "augur.behavior/1"}, {"name", "lap"},         {"version", "1.0.0"},
                          {"encoder", spec.to_json()},    {"hmm", augur::hmm_to_json(tied)},
                          {"expected_length", 5.0},       {"threshold", 0.5},        {"symmetry", "mirror"}};
  const augur::BehaviorModel loaded = augur::behavior_model_from_json(model, "lap.json");
  EXPECT_TRUE(loaded.mirror_symmetric);
  EXPECT_EQ(augur::behavior_model_to_json(loaded).at("symmetry"), "mirror");
  // Move probability between two symbols of state 4 (twin of state 1): still a valid HMM, no longer tied.
  const double moved = model["hmm"]["B"][4][21].get<double>() / 2.0;
  model["hmm"]["B"][4][20] = model["hmm"]["B"][4][20].get<double>() + moved;
  model["hmm"]["B"][4][21] = model["hmm"]["B"][4][21].get<double>() - moved;
  try {
    augur::behavior_model_from_json(model, "lap.json");
    FAIL() << "an untied model was accepted";
  } catch (const augur::Error& e) {
    EXPECT_EQ(e.id(), "augur.model.304");
    EXPECT_EQ(e.source(), "lap.json");
    EXPECT_EQ(e.location(), "/hmm/B/4/20");
  }
  model["symmetry"] = "chiral";
  EXPECT_THROW(augur::behavior_model_from_json(model, "lap.json"), augur::Error);
}

// Every shipped model is mirror-tied, and scores sequences sampled from it and their mirror
// images the same to 1e-9 (symbol models and density models alike).
TEST(MirrorTied, EveryShippedModelScoresALapAndItsMirrorTheSame) {
  int models = 0;
  for (const auto& set : std::filesystem::directory_iterator(AUGUR_SHIPPED_MODELS_DIR)) {
    for (const auto& file : std::filesystem::directory_iterator(set.path())) {
      const nlohmann::json json = augur::read_json_file(file.path().string());
      ++models;
      if (augur::is_density_model_json(json)) {
        const augur::DensityBehaviorModel model =
            augur::density_behavior_model_from_json(json, file.path().string());
        EXPECT_TRUE(model.mirror_symmetric) << file.path();
        const auto signs = model.encoder.mirror_feature_signs();
        for (const auto& sampled : augur::sample(model.hmm, 50, 8, 1)) {
          augur::FeatureSequence image = sampled.observations;
          for (Eigen::Index d = 0; d < image.cols(); ++d) image.col(d) *= signs[static_cast<std::size_t>(d)];
          EXPECT_NEAR(augur::log_likelihood(model.hmm, sampled.observations),
                      augur::log_likelihood(model.hmm, image), 1e-9)
              << file.path();
        }
        continue;
      }
      const augur::BehaviorModel model = augur::behavior_model_from_json(json, file.path().string());
      EXPECT_TRUE(model.mirror_symmetric) << file.path();
      const auto mirror = model.encoder.mirror_symbols();
      for (const auto& sampled : augur::sample(model.hmm, 50, 8, 1)) {
        const double a = augur::log_likelihood(model.hmm, sampled.symbols);
        const double b = augur::log_likelihood(model.hmm, mirrored(sampled.symbols, mirror));
        EXPECT_NEAR(a, b, 1e-9) << file.path();
      }
    }
  }
  EXPECT_GE(models, 18);
}

// A mirror-tied density model: p(O | λ') = (p(O | λ) + p(mirror(O) | λ)) / 2 against the base
// model's own likelihoods, so a sequence and its mirror image score the same; the check finds a
// twin that was changed, at its cell.
TEST(MirrorTiedDensity, ScoresAsTheMeanOfTheBaseOverBothHandednesses) {
  const augur::DensityHmm base = augur::test::random_density_hmm(3, 2, 3, 8);
  const augur::FeatureMirror signs = {-1.0, 1.0, 1.0};
  const augur::DensityHmm tied = augur::mirror_tied(base, signs);
  EXPECT_EQ(tied.num_states(), 6);
  EXPECT_FALSE(augur::check_mirror_tied(tied, signs).has_value());
  for (const auto& sampled : augur::sample(base, 20, 7, 3)) {
    augur::FeatureSequence image = sampled.observations;
    image.col(0) *= -1.0;
    const double lp = augur::log_likelihood(base, sampled.observations);
    const double lp_image = augur::log_likelihood(base, image);
    const double expected = std::log((std::exp(lp) + std::exp(lp_image)) / 2.0);
    EXPECT_NEAR(augur::log_likelihood(tied, sampled.observations), expected, 1e-11);
    EXPECT_NEAR(augur::log_likelihood(tied, image), expected, 1e-11);
    const augur::FeatureSequence canonical = augur::canonical_handedness(sampled.observations, signs);
    EXPECT_EQ(augur::canonical_handedness(image, signs), canonical);
    EXPECT_GT(canonical(0, 0), 0.0);
  }
  std::vector<augur::GaussianMixture> emissions = tied.emissions();
  emissions[4].means(1, 2) += 0.01;
  const auto error = augur::check_mirror_tied(augur::DensityHmm(tied.pi(), tied.A(), emissions), signs);
  ASSERT_TRUE(error.has_value());
  EXPECT_EQ(error->id(), "augur.model.304");
  EXPECT_EQ(error->location(), "/emissions/4/means/1/2");
  EXPECT_THROW(augur::mirror_tied(base, {1.0, 1.0}), std::invalid_argument);
}

}  // namespace
