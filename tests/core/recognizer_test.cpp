// recognizer_test.cpp: exclusive posterior, the paper's L_i(t), and recogniser sets.
#include "augur/core/recognizer.hpp"

#include <gtest/gtest.h>

#include <limits>

#include "test_support.hpp"

namespace augur {
namespace {

std::shared_ptr<const BehaviorModel> make_model(const std::string& name, const Hmm& hmm,
                                                double expected_length, double threshold) {
  EncoderSpec encoder;
  encoder.name = "external";
  encoder.channel = "test";
  encoder.external_alphabet_size = hmm.num_symbols();
  BehaviorModel model{name, "1", "", encoder, hmm, expected_length, threshold, {}, nullptr};
  return std::make_shared<const BehaviorModel>(with_normalizer(model));
}

// The posterior equals P_i / Σ P_j computed directly, even when the P's underflow as doubles.
TEST(ExclusivePosterior, MatchesDirectRatioAndSurvivesUnderflow) {
  const std::vector<double> direct =
      exclusive_posterior({std::log(0.2), std::log(0.6), std::log(0.2)});
  EXPECT_NEAR(direct[0], 0.2, 1e-15);
  EXPECT_NEAR(direct[1], 0.6, 1e-15);
  const std::vector<double> tiny = exclusive_posterior({-2000.0, -2000.0 + std::log(3.0)});
  // -2000 + log 3 is only known to an ulp of 2000 (2e-13), which bounds the agreement.
  EXPECT_NEAR(tiny[0], 0.25, 1e-12);
  EXPECT_NEAR(tiny[1], 0.75, 1e-12);
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(exclusive_posterior({-inf, -1.0}), (std::vector<double>{0.0, 1.0}));
  EXPECT_EQ(exclusive_posterior({-inf, -inf}), (std::vector<double>{0.0, 0.0}));
  EXPECT_EQ(most_likely({0.0, 0.0}), -1);
  EXPECT_EQ(most_likely({0.3, 0.3, 0.4}), 2);
  EXPECT_EQ(most_likely({0.5, 0.5}), 0);
}

// L_i(t) = P(O)/max P · min(t, T)/T, using the certified upper bound of the normaliser.
TEST(NonexclusiveLikelihood, FollowsThePaperFormula) {
  const std::vector<NormalizerBound> table = {{std::log(0.5), std::log(0.5), true},
                                              {std::log(0.2), std::log(0.25), false}};
  EXPECT_NEAR(nonexclusive_likelihood(std::log(0.25), 1, 4.0, table).value, 0.5 * 1 / 4, 1e-15);
  const Likelihood bounded = nonexclusive_likelihood(std::log(0.1), 2, 4.0, table);
  EXPECT_NEAR(bounded.value, 0.4 * 2 / 4, 1e-15);
  EXPECT_FALSE(bounded.exact);
  // Past T_i the fraction saturates at 1; past the table, the last entry bounds the normaliser.
  EXPECT_NEAR(nonexclusive_likelihood(std::log(0.05), 3, 2.0, table).value, 0.2, 1e-15);
  EXPECT_FALSE(nonexclusive_likelihood(std::log(0.05), 3, 2.0, table).exact);
  EXPECT_EQ(nonexclusive_likelihood(-std::numeric_limits<double>::infinity(), 1, 4.0, table).value,
            0.0);
}

// The normaliser is a precondition: without one L cannot be computed, and that is an error.
TEST(NonexclusiveLikelihood, RequiresANormalizerAndDoesNotHideABadOne) {
  EXPECT_THROW(nonexclusive_likelihood(std::log(0.5), 1, 2.0, {}), std::invalid_argument);
  // log P above the "upper bound": the ratio is reported as it is, not exact, not clamped to 1.
  const std::vector<NormalizerBound> wrong = {{std::log(0.1), std::log(0.1), true}};
  const Likelihood l = nonexclusive_likelihood(std::log(0.3), 1, 1.0, wrong);
  EXPECT_NEAR(l.value, 3.0, 1e-12);
  EXPECT_FALSE(l.exact);
  // Rounding above 1 is clamped, and stays exact.
  const Likelihood rounded = nonexclusive_likelihood(std::log(0.1) + 1e-12, 1, 1.0, wrong);
  EXPECT_EQ(rounded.value, 1.0);
  EXPECT_TRUE(rounded.exact);
}

TEST(RecognizerSet, RefusesAModelWithoutNormalizer) {
  EncoderSpec encoder;
  encoder.name = "external";
  encoder.channel = "test";
  encoder.external_alphabet_size = 2;
  std::mt19937_64 rng(3);
  auto bare = std::make_shared<const BehaviorModel>(BehaviorModel{
      "bare", "1", "", encoder, test::random_sparse_hmm(2, 2, rng), 3.0, 0.5, {}, nullptr});
  try {
    RecognizerSet set({bare});
    FAIL() << "expected augur.recognizer.502";
  } catch (const Error& e) {
    EXPECT_EQ(e.id(), "augur.recognizer.502");
  }
}

// A recogniser set's scores equal independent computations per model after every observation.
TEST(RecognizerSet, ScoresMatchIndependentComputation) {
  std::mt19937_64 rng(17);
  const Hmm first = test::random_sparse_hmm(3, 4, rng, 0.2);
  const Hmm second = test::random_sparse_hmm(2, 4, rng, 0.0);
  auto a = make_model("a", first, 5.0, 0.3);
  auto b = make_model("b", second, 3.0, 0.3);
  RecognizerSet set({a, b});
  EXPECT_EQ(set.most_likely(), -1);
  const Sequence sequence = sample(second, 1, 8, 4)[0].symbols;
  Sequence prefix;
  for (int symbol : sequence) {
    set.observe(symbol);
    prefix.push_back(symbol);
    const double lp_a = std::log(test::brute_force_probability(first, prefix));
    const double lp_b = std::log(test::brute_force_probability(second, prefix));
    const auto& scores = set.scores();
    EXPECT_NEAR(scores[0].log_p, lp_a, 1e-10);
    EXPECT_NEAR(scores[1].log_p, lp_b, 1e-10);
    const double posterior_a = 1.0 / (1.0 + std::exp(lp_b - lp_a));
    EXPECT_NEAR(scores[0].posterior, posterior_a, 1e-12);
    EXPECT_EQ(set.most_likely(), posterior_a > 0.5 ? 0 : 1);
    const double t = static_cast<double>(prefix.size());
    EXPECT_NEAR(scores[1].fraction, t / 3.0, 1e-15);
    // Past the table (6 = 2·T entries) the last entry stands in for the normaliser.
    const std::size_t row = std::min(prefix.size(), b->normalizer.size()) - 1;
    const double expected_L =
        std::exp(lp_b - b->normalizer[row].log_upper) * std::min(t, 3.0) / 3.0;
    EXPECT_NEAR(scores[1].likelihood, expected_L, 1e-10);
    EXPECT_EQ(scores[1].occurring, scores[1].likelihood >= 0.3);
  }
  set.reset();
  EXPECT_EQ(set.length(), 0u);
  EXPECT_EQ(set.scores()[0].log_p, 0.0);
}

// The most likely behavior's prediction is the filter's P(O_t+1 | O_1..t).
TEST(RecognizerSet, PredictsNextSymbol) {
  const Hmm cycle(Eigen::Vector2d(1.0, 0.0), (Eigen::Matrix2d() << 0.0, 1.0, 1.0, 0.0).finished(),
                  (Eigen::Matrix2d() << 1.0, 0.0, 0.0, 1.0).finished());
  RecognizerSet set({make_model("cycle", cycle, 4.0, 0.5)});
  set.observe(0);
  EXPECT_EQ(set.predict_next_symbol(0), Eigen::Vector2d(0.0, 1.0));
  EXPECT_EQ(set.scores()[0].likelihood, 0.25);  // P = max = 1, t/T = 1/4
  set.observe(1);
  set.observe(0);
  set.observe(1);
  EXPECT_EQ(set.scores()[0].likelihood, 1.0);
  EXPECT_TRUE(set.scores()[0].occurring);
}

// Models with different encoders cannot share a set.
TEST(RecognizerSet, RejectsMixedEncoders) {
  std::mt19937_64 rng(1);
  auto a = make_model("a", test::random_sparse_hmm(2, 3, rng), 3.0, 0.5);
  BehaviorModel other = *a;
  other.encoder.channel = "other";
  EXPECT_THROW(RecognizerSet({a, std::make_shared<const BehaviorModel>(other)}), Error);
}

// One-state density models whose normaliser is known in closed form: max_O p(O_1..t) =
// (max_o b(o))^t, so L_i(t) = Π_t b(o_t) / peak^t · min(t, T)/T exactly, within the table and
// past it (where the growth bound, log peak, is exact too).
std::shared_ptr<const DensityBehaviorModel> one_state_model(const std::string& name, double mean,
                                                            double variance, std::size_t table) {
  EncoderSpec encoder = parse_encoder_spec({{"name", "track_features"}, {"features", {"turn_deg", "log_leg_ratio"}}});
  GaussianMixture b{Eigen::VectorXd::Ones(1), Eigen::MatrixXd::Constant(1, 2, mean),
                    Eigen::MatrixXd::Constant(1, 2, variance)};
  DensityHmm hmm(Eigen::VectorXd::Ones(1), Eigen::MatrixXd::Ones(1, 1), {b});
  const double log_peak = -std::log(2.0 * M_PI * variance);  // two features
  std::vector<NormalizerBound> normalizer;
  for (std::size_t t = 1; t <= table; ++t) {
    normalizer.push_back({static_cast<double>(t) * log_peak, static_cast<double>(t) * log_peak, true});
  }
  DensityBehaviorModel model{name, "1", "", encoder, hmm, 3.0, 0.05, normalizer, nullptr};
  return std::make_shared<const DensityBehaviorModel>(model);
}

TEST(DensityRecognizerSet, ScoresMatchTheClosedForm) {
  const auto near = one_state_model("near", 0.0, 0.5, 4);
  const auto far = one_state_model("far", 1.0, 2.0, 4);
  DensityRecognizerSet set({near, far});
  EXPECT_EQ(set.most_likely(), -1);
  EXPECT_DOUBLE_EQ(density_log_growth(near->hmm), -std::log(2.0 * M_PI * 0.5));
  double log_p[2] = {0.0, 0.0};
  for (int t = 1; t <= 6; ++t) {  // past the 4-entry table from t = 5
    const Eigen::Vector2d o(0.1 * t, -0.2);
    set.observe(o);
    for (int i = 0; i < 2; ++i) {
      const auto& model = i == 0 ? near : far;
      log_p[i] += model->hmm.log_density(0, o.data());
      const double log_peak = density_log_growth(model->hmm);
      const double expected_l = std::exp(log_p[i] - t * log_peak) * std::min(t, 3) / 3.0;
      const ModelScore& score = set.scores()[static_cast<std::size_t>(i)];
      EXPECT_TRUE(test::near_relative(score.log_p, log_p[i], 1e-13));
      EXPECT_TRUE(test::near_relative(score.likelihood, expected_l, 1e-12)) << "t " << t;
      EXPECT_EQ(score.normalizer_exact, t <= 4);
      EXPECT_EQ(score.occurring, expected_l >= 0.05);
    }
    const double p_near = 1.0 / (1.0 + std::exp(log_p[1] - log_p[0]));
    EXPECT_NEAR(set.scores()[0].posterior, p_near, 1e-13);
    EXPECT_EQ(set.most_likely(), p_near > 0.5 ? 0 : 1);
  }
  EXPECT_THROW(set.observe(Eigen::Vector2d(NAN, 0.0)), std::invalid_argument);
  EXPECT_THROW(set.observe(Eigen::Vector3d(0.0, 0.0, 0.0)), std::invalid_argument);
  EXPECT_EQ(set.length(), 6u);
  set.reset();
  EXPECT_EQ(set.length(), 0u);
  EXPECT_EQ(set.scores()[0].likelihood, 0.0);
}

TEST(DensityRecognizerSet, RefusesMixedEncodersAndMissingNormalizers) {
  auto other = std::make_shared<DensityBehaviorModel>(*one_state_model("b", 0.0, 1.0, 2));
  other->encoder = parse_encoder_spec({{"name", "track_features"}, {"features", {"log_leg_ratio", "turn_deg"}}});
  try {
    DensityRecognizerSet set({one_state_model("a", 0.0, 1.0, 2), other});
    FAIL() << "mixed encoders accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.id(), "augur.recognizer.501");
  }
  auto bare = std::make_shared<DensityBehaviorModel>(*one_state_model("c", 0.0, 1.0, 2));
  bare->normalizer.clear();
  try {
    DensityRecognizerSet set({bare});
    FAIL() << "model without a normaliser accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.id(), "augur.recognizer.502");
  }
}

}  // namespace
}  // namespace augur
