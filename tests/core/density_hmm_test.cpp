// density_hmm_test.cpp: the DensityHmm (Gaussian-mixture emissions) and its algorithms, checked
// against closed forms and brute force over state paths.
#include "augur/core/density_hmm.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "augur/core/density_algorithms.hpp"
#include "augur/core/model.hpp"
#include "density_test_support.hpp"
#include "test_support.hpp"
#include "vector_exp.hpp"  // private (core/src): the forward step's exponential

namespace augur {
namespace {

using test::brute_force_density;
using test::near_relative;
using test::random_density_hmm;

TEST(DensityHmm, RejectsBadParametersNamingTheCell) {
  const DensityHmm good = random_density_hmm(2, 2, 2, 1);
  auto error_of = [&](auto mutate) {
    Eigen::VectorXd pi = good.pi();
    Eigen::MatrixXd A = good.A();
    std::vector<GaussianMixture> emissions = good.emissions();
    mutate(pi, A, emissions);
    auto error = DensityHmm::check(pi, A, emissions);
    EXPECT_TRUE(error.has_value());
    return error ? error->id() + " " + error->location() + " " + error->rule() : std::string();
  };
  EXPECT_EQ(error_of([](auto&, auto&, auto& e) { e[1].variances(0, 1) = 0.0; }),
            "augur.model.205 /emissions/1/variances/0/1 variance 0 is below 1e-300, expected > 0");
  EXPECT_EQ(error_of([](auto&, auto&, auto& e) { e[0].means(1, 0) = NAN; }),
            "augur.model.202 /emissions/0/means/1/0 mean is not a finite number");
  EXPECT_EQ(error_of([](auto&, auto&, auto& e) { e[1].weights(0) = 0.9; }).substr(0, 35),
            "augur.model.204 /emissions/1/weight");
  EXPECT_EQ(error_of([](auto&, auto&, auto& e) { e.pop_back(); }),
            "augur.model.201 /emissions emissions has 1 states, expected 2 (N = size of pi)");
  EXPECT_EQ(error_of([](auto&, auto&, auto& e) { e[1].means.conservativeResize(2, 3); }),
            "augur.model.201 /emissions/1/means means is 2x3, expected 2x2 (K components × D "
            "features)");
  EXPECT_EQ(error_of([](auto&, auto& A, auto&) { A(1, 1) = -0.1; }).substr(0, 24),
            "augur.model.203 /A/1/1 A");
  EXPECT_THROW(DensityHmm(good.pi(), good.A(), {}), Error);
}

TEST(DensityHmm, LogDensityIsTheMixtureOfDiagonalGaussians) {
  const DensityHmm hmm = random_density_hmm(3, 2, 3, 7);
  const double observation[3] = {0.3, -1.2, 2.0};
  for (int j = 0; j < 3; ++j) {
    const GaussianMixture& b = hmm.emissions()[static_cast<std::size_t>(j)];
    double density = 0.0;
    for (int k = 0; k < 2; ++k) {
      double product = b.weights(k);
      for (int d = 0; d < 3; ++d) {
        const double variance = b.variances(k, d);
        const double z = observation[d] - b.means(k, d);
        product *= std::exp(-z * z / (2 * variance)) / std::sqrt(2 * M_PI * variance);
      }
      density += product;
    }
    EXPECT_TRUE(near_relative(hmm.log_density(j, observation), std::log(density), 1e-13));
  }
}

TEST(DensityForward, MatchesBruteForceOverStatePaths) {
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const int n = 1 + static_cast<int>(seed % 3);
    const int k = 1 + static_cast<int>(seed % 2);
    const DensityHmm hmm = random_density_hmm(n, k, 2, seed);
    const FeatureSequence observations = sample(hmm, 1, 5, seed + 100)[0].observations;
    EXPECT_TRUE(near_relative(log_likelihood(hmm, observations),
                              std::log(brute_force_density(hmm, observations)), 1e-12))
        << "seed " << seed;
  }
}

TEST(DensityForward, FilterBatchAndThreadsAgreeBitForBit) {
  const DensityHmm hmm = random_density_hmm(4, 2, 3, 3);
  std::vector<FeatureSequence> sequences;
  for (const SampledFeatures& s : sample(hmm, 25, 40, 9)) sequences.push_back(s.observations);
  const std::vector<double> one = log_likelihoods(hmm, sequences, 1);
  const std::vector<double> three = log_likelihoods(hmm, sequences, 3);
  for (std::size_t s = 0; s < sequences.size(); ++s) {
    DensityForwardFilter filter(hmm);
    double online = 0.0;
    for (Eigen::Index t = 0; t < sequences[s].rows(); ++t) {
      online = filter.observe(sequences[s].row(t).transpose());
    }
    EXPECT_EQ(online, one[s]);
    EXPECT_EQ(three[s], one[s]);
    EXPECT_EQ(log_likelihood(hmm, sequences[s]), one[s]);
  }
}

// Observations far from some states make their densities e^-2000 below the others': the filter
// must step in log space there and still agree with brute force done in log space.
TEST(DensityForward, FarOutliersStepInLogSpaceExactly) {
  Eigen::VectorXd pi(2);
  pi << 0.5, 0.5;
  Eigen::MatrixXd A(2, 2);
  A << 0.9, 0.1, 0.2, 0.8;
  auto gaussian = [](double mean, double variance) {
    GaussianMixture b{Eigen::VectorXd::Ones(1), Eigen::MatrixXd::Constant(1, 1, mean),
                      Eigen::MatrixXd::Constant(1, 1, variance)};
    return b;
  };
  const DensityHmm hmm(pi, A, {gaussian(0.0, 1.0), gaussian(100.0, 1.0)});
  FeatureSequence observations(4, 1);
  observations << 0.0, 100.0, 100.0, 0.0;
  // log p by brute force in log space: the 16 paths' log terms, log-sum-exp'd.
  std::vector<double> terms;
  for (int path = 0; path < 16; ++path) {
    double value = 0.0;
    int previous = -1;
    for (int t = 0; t < 4; ++t) {
      const int state = (path >> t) & 1;
      value += previous < 0 ? std::log(pi(state)) : std::log(A(previous, state));
      value += hmm.log_density(state, observations.row(t).data());
      previous = state;
    }
    terms.push_back(value);
  }
  const double largest = *std::max_element(terms.begin(), terms.end());
  double sum = 0.0;
  for (double term : terms) sum += std::exp(term - largest);
  const double expected = largest + std::log(sum);
  EXPECT_TRUE(near_relative(log_likelihood(hmm, observations), expected, 1e-13));
  DensityForwardFilter filter(hmm);
  filter.observe(observations.row(0).transpose());
  EXPECT_NEAR(filter.state_probabilities()(0), 1.0, 1e-15);
  EXPECT_GT(filter.state_probabilities()(1), 0.0 - 1e-300);
}

// A state that π and A rule out adds nothing, even where its density is e^1077 above the one
// allowed: the log-space steps give it weight exactly 0 (a subnormal weight from exp(-inf) would
// make it count by hundreds of nats).
TEST(DensityForward, ImpossibleStatesWeighNothingWhateverTheirDensity) {
  const DensityHmm hmm = test::alternating_extreme_hmm();
  const FeatureSequence observations = FeatureSequence::Zero(3, 3);
  const double zero[3] = {0.0, 0.0, 0.0};
  // The one possible path alternates 0, 1, 0.
  const double expected = 2.0 * hmm.log_density(0, zero) + hmm.log_density(1, zero);
  EXPECT_TRUE(near_relative(log_likelihood(hmm, observations), expected, 1e-13));
  DensityForwardFilter filter(hmm);
  filter.observe(observations.row(0).transpose());
  EXPECT_EQ(filter.state_probabilities()(1), 0.0);
}

TEST(DensityForward, NonFiniteOrWrongWidthObservationsAreNamed) {
  const DensityHmm hmm = random_density_hmm(2, 1, 3, 5);
  FeatureSequence observations = FeatureSequence::Zero(4, 3);
  observations(2, 1) = NAN;
  try {
    log_likelihood(hmm, observations);
    FAIL() << "NaN accepted";
  } catch (const std::invalid_argument& error) {
    EXPECT_STREQ(error.what(), "step 2, feature 1 is NaN, expected a finite number");
  }
  try {
    log_likelihoods(hmm, {FeatureSequence::Zero(2, 3), FeatureSequence::Zero(2, 2)});
    FAIL() << "wrong width accepted";
  } catch (const std::invalid_argument& error) {
    EXPECT_STREQ(error.what(), "sequence 1: observations have 2 features, expected 3");
  }
  DensityForwardFilter filter(hmm);
  EXPECT_THROW(filter.observe(Eigen::Vector3d(0.0, INFINITY, 0.0)), std::invalid_argument);
  EXPECT_EQ(filter.length(), 0u);
}

TEST(DensityForward, EmptySequenceHasLogLikelihoodZero) {
  const DensityHmm hmm = random_density_hmm(2, 1, 2, 5);
  EXPECT_EQ(log_likelihood(hmm, FeatureSequence(0, 2)), 0.0);
}

TEST(DensityViterbi, MatchesBruteForce) {
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    const DensityHmm hmm = random_density_hmm(3, 2, 2, seed);
    const FeatureSequence observations = sample(hmm, 1, 5, seed)[0].observations;
    const auto [best_path, best_log] = test::brute_force_viterbi(hmm, observations);
    const ViterbiResult result = viterbi(hmm, observations);
    EXPECT_EQ(result.path, best_path) << "seed " << seed;
    EXPECT_TRUE(near_relative(result.log_probability, best_log, 1e-13));
  }
}

TEST(DensityPosterior, MatchesBruteForceMarginals) {
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    const DensityHmm hmm = random_density_hmm(3, 2, 2, seed);
    const FeatureSequence observations = sample(hmm, 1, 4, seed + 50)[0].observations;
    const Eigen::MatrixXd expected = test::brute_force_posteriors(hmm, observations);
    const Eigen::MatrixXd gamma = posterior_states(hmm, observations);
    EXPECT_LT((gamma - expected).cwiseAbs().maxCoeff(), 1e-12) << "seed " << seed;
  }
}

TEST(DensityPredict, StateDistributionAndMomentsMatchTheFilter) {
  const DensityHmm hmm = random_density_hmm(3, 2, 2, 11);
  const FeatureSequence observations = sample(hmm, 1, 6, 12)[0].observations;
  const FeaturePrediction prediction = predict_features(hmm, observations, 3);
  DensityForwardFilter filter(hmm);
  for (Eigen::Index t = 0; t < observations.rows(); ++t)
    filter.observe(observations.row(t).transpose());
  Eigen::RowVectorXd state = filter.state_probabilities().transpose();
  for (int k = 0; k < 3; ++k) {
    state = state * hmm.A();
    EXPECT_LT((prediction.states.row(k) - state).cwiseAbs().maxCoeff(), 1e-14);
    // Moments of the predictive mixture, term by term.
    for (int d = 0; d < 2; ++d) {
      double mean = 0.0, second = 0.0;
      for (int j = 0; j < 3; ++j) {
        const GaussianMixture& b = hmm.emissions()[static_cast<std::size_t>(j)];
        for (int c = 0; c < 2; ++c) {
          mean += state(j) * b.weights(c) * b.means(c, d);
          second += state(j) * b.weights(c) * (b.variances(c, d) + b.means(c, d) * b.means(c, d));
        }
      }
      EXPECT_NEAR(prediction.mean(k, d), mean, 1e-12);
      EXPECT_NEAR(prediction.variance(k, d), second - mean * mean, 1e-12);
    }
  }
  EXPECT_THROW(predict_features(hmm, observations, -1), std::invalid_argument);
}

TEST(DensitySample, SeededAndDistributedAsTheModel) {
  const DensityHmm hmm = random_density_hmm(2, 2, 2, 21);
  const auto first = sample(hmm, 3, 10, 77);
  const auto again = sample(hmm, 3, 10, 77);
  for (std::size_t s = 0; s < first.size(); ++s) {
    EXPECT_EQ(first[s].states, again[s].states);
    EXPECT_EQ(first[s].observations, again[s].observations);
  }
  // Single-step draws: the first observation's mean is Σ_j π_j Σ_k w_jk μ_jk.
  const auto draws = sample(hmm, 20000, 1, 5);
  Eigen::RowVectorXd mean = Eigen::RowVectorXd::Zero(2);
  for (const auto& s : draws) mean += s.observations.row(0);
  mean /= static_cast<double>(draws.size());
  const FeaturePrediction prior = predict_features(hmm, FeatureSequence(0, 2), 1);
  for (int d = 0; d < 2; ++d) {
    const double standard_error = std::sqrt(prior.variance(0, d) / 20000.0);
    EXPECT_NEAR(mean(d), prior.mean(0, d), 5 * standard_error);
  }
}

// The forward step's exponential (core/src/vector_exp.hpp) against libm: within 2 ulp over the
// normal range, exactly 1 at 0, and 0 (not NaN) below it and at -inf.
TEST(DensityNumerics, VectorExpIsWithinTwoUlpOfLibm) {
  double worst_ulps = 0.0;
  for (int i = 0; i <= 400000; i += 4) {
    double in[4], out[4];
    for (int k = 0; k < 4; ++k) in[k] = -708.0 * (i + k) / 400000.0 - 1e-9 * k;
    detail::exp_nonpositive(in, out);
    for (int k = 0; k < 4; ++k) {
      const double expected = std::exp(in[k]);
      const double ulp = std::nextafter(expected, INFINITY) - expected;
      worst_ulps = std::max(worst_ulps, std::abs(out[k] - expected) / ulp);
    }
  }
  EXPECT_LE(worst_ulps, 2.0);
  double in[4] = {0.0, -INFINITY, -800.0, -745.0};
  double out[4];
  detail::exp_nonpositive(in, out);
  EXPECT_EQ(out[0], 1.0);
  EXPECT_EQ(out[1], 0.0);
  EXPECT_EQ(out[2], 0.0);
  EXPECT_EQ(out[3], 0.0);  // below the normal range: flushed
}

TEST(DensityHmmJson, RoundTripsExactly) {
  const DensityHmm hmm = random_density_hmm(3, 2, 2, 31);
  const DensityHmm again =
      density_hmm_from_json(nlohmann::json::parse(density_hmm_to_json(hmm).dump()), "<test>");
  EXPECT_EQ(again.pi(), hmm.pi());
  EXPECT_EQ(again.A(), hmm.A());
  for (std::size_t j = 0; j < 3; ++j) {
    EXPECT_EQ(again.emissions()[j].weights, hmm.emissions()[j].weights);
    EXPECT_EQ(again.emissions()[j].means, hmm.emissions()[j].means);
    EXPECT_EQ(again.emissions()[j].variances, hmm.emissions()[j].variances);
  }
}

TEST(DensityHmmJson, ErrorsNameTheFileAndPointer) {
  auto error_of = [](const std::string& text) {
    try {
      density_hmm_from_json(nlohmann::json::parse(text), "m.json", "/hmm");
    } catch (const Error& error) {
      return std::string(error.what());
    }
    return std::string("accepted");
  };
  const std::string pi_a = R"("pi": [1], "A": [[1]], )";
  EXPECT_EQ(
      error_of("{" + pi_a +
               R"("emissions": [{"weights": [1], "means": [[0, 1]], "variances": [[1, -2]]}]})"),
      "m.json: /hmm/emissions/0/variances/0/1: variance -2 is below 1e-300, expected > 0 "
      "[augur.model.205]");
  EXPECT_EQ(
      error_of("{" + pi_a +
               R"("emissions": [{"weights": [1], "means": [[0, "x"]], "variances": [[1, 2]]}]})"),
      "m.json: /hmm/emissions/0/means/0/1: expected a number, found a string (\"x\") "
      "[augur.model.202]");
  EXPECT_EQ(
      error_of("{" + pi_a +
               R"("emissions": [{"weights": [1], "means": [[0]], "variances": [[1]], "cov": 1}]})"),
      "m.json: /hmm/emissions/0/cov: unknown key \"cov\", expected one of: weights, means, "
      "variances [augur.model.103]");
  EXPECT_EQ(error_of("{" + pi_a + R"("emissions": []})"),
            "m.json: /hmm/emissions: emissions must be a non-empty array with one mixture per "
            "state, found an empty array [augur.model.201]");
  EXPECT_EQ(error_of("{" + pi_a + R"("emissions": [{"weights": [1], "means": [[0]]}]})"),
            "m.json: /hmm/emissions/0: missing required key \"variances\" [augur.model.101]");
}

}  // namespace
}  // namespace augur
