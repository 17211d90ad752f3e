// density_training_test.cpp: Baum-Welch for a DensityHmm (against brute force over state and
// component paths), its floor and conventions, the k-means and random initial models, restarts
// and model selection.
#include "augur/core/density_training.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>

#include "augur/core/density_algorithms.hpp"
#include "augur/core/mirror.hpp"
#include "density_test_support.hpp"

namespace augur {
namespace {

// `count` sequences sampled from `hmm`, cut to lengths 1..length.
std::vector<FeatureSequence> sampled(const DensityHmm& hmm, int count, int length,
                                     std::uint64_t seed) {
  std::vector<FeatureSequence> sequences;
  std::mt19937_64 rng(seed);
  for (const SampledFeatures& s : sample(hmm, count, length, seed)) {
    const auto cut = static_cast<Eigen::Index>(1 + rng() % static_cast<std::uint64_t>(length));
    sequences.push_back(s.observations.topRows(cut));
  }
  return sequences;
}

// Options without any floor but kMinVariance (pure EM).
DensityBaumWelchOptions unfloored(int iterations) {
  DensityBaumWelchOptions options;
  options.max_iterations = iterations;
  options.variance_floor.absolute = 0.0;
  options.variance_floor.relative = 0.0;
  return options;
}

// Every parameter identical, bit for bit.
bool identical(const DensityHmm& a, const DensityHmm& b) {
  if (a.pi() != b.pi() || a.A() != b.A()) return false;
  for (std::size_t j = 0; j < a.emissions().size(); ++j) {
    const GaussianMixture& x = a.emissions()[j];
    const GaussianMixture& y = b.emissions()[j];
    if (x.weights != y.weights || x.means != y.means || x.variances != y.variances) return false;
  }
  return true;
}

double max_difference(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).cwiseAbs().maxCoeff();
}

bool all_finite(const DensityHmm& hmm) {
  bool finite = hmm.pi().allFinite() && hmm.A().allFinite();
  for (const GaussianMixture& b : hmm.emissions()) {
    finite = finite && b.weights.allFinite() && b.means.allFinite() && b.variances.allFinite();
  }
  return finite;
}

// A well-separated model: state j emits around 8·e_j (j = 1, 2) or the origin, variance 1,
// sticky transitions.
DensityHmm separated_model(int n) {
  Eigen::VectorXd pi = Eigen::VectorXd::Constant(n, 1.0 / n);
  Eigen::MatrixXd A = Eigen::MatrixXd::Constant(n, n, 0.2 / (n - 1));
  A.diagonal().setConstant(0.8);
  std::vector<GaussianMixture> emissions;
  for (int j = 0; j < n; ++j) {
    GaussianMixture b{Eigen::VectorXd::Ones(1), Eigen::MatrixXd::Zero(1, 2),
                      Eigen::MatrixXd::Ones(1, 2)};
    b.means(0, 0) = 8.0 * (j % 2);
    b.means(0, 1) = 8.0 * (j / 2);
    emissions.push_back(b);
  }
  return DensityHmm(pi, A, emissions);
}

std::vector<FeatureSequence> observations_of(const std::vector<SampledFeatures>& samples) {
  std::vector<FeatureSequence> sequences;
  for (const SampledFeatures& s : samples) sequences.push_back(s.observations);
  return sequences;
}

// ---------------------------------------------------------------------------------------------
// One iteration against brute force

// One EM iteration equals the update computed from the posteriors of every joint path of states
// and components (Rabiner's eqs. 40 and 52-54 by enumeration), with sequence weights.
TEST(DensityBaumWelch, OneIterationMatchesBruteForce) {
  for (int n = 2; n <= 3; ++n) {
    for (int k = 1; k <= 2; ++k) {
      SCOPED_TRACE("N = " + std::to_string(n) + ", K = " + std::to_string(k));
      const DensityHmm truth = test::random_density_hmm(n, k, 2, 100 + 10 * n + k);
      const DensityHmm start = test::random_density_hmm(n, k, 2, 200 + 10 * n + k);
      std::vector<FeatureSequence> data = observations_of(sample(truth, 3, 4, 7));
      data[1] = data[1].topRows(1).eval();  // lengths 4, 1, 4
      const std::vector<double> weights = {0.5, 2.0, 1.25};
      DensityBaumWelchOptions options = unfloored(1);
      options.weights = weights;
      const DensityBaumWelchResult result = density_baum_welch(start, data, options);
      const test::BruteForceUpdate expected = test::brute_force_update(start, data, weights);
      ASSERT_EQ(result.iterations, 1);
      EXPECT_NEAR(result.loglik_history[0], expected.log_likelihood, 1e-10);
      EXPECT_LT(max_difference(result.model.pi(), expected.pi), 1e-10);
      EXPECT_LT(max_difference(result.model.A(), expected.A), 1e-10);
      for (int j = 0; j < n; ++j) {
        const GaussianMixture& got = result.model.emissions()[static_cast<std::size_t>(j)];
        const GaussianMixture& want = expected.emissions[static_cast<std::size_t>(j)];
        EXPECT_LT(max_difference(got.weights, want.weights), 1e-10) << "state " << j;
        EXPECT_LT(max_difference(got.means, want.means), 1e-10) << "state " << j;
        EXPECT_LT(max_difference(got.variances, want.variances), 1e-10) << "state " << j;
      }
      // L_1 is the log-likelihood of the data under the updated model.
      const DensityHmm updated(expected.pi, expected.A, expected.emissions);
      EXPECT_NEAR(result.loglik_history[1],
                  test::brute_force_update(updated, data, weights).log_likelihood, 1e-10);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Monotone likelihood, threads, zeros, frozen parts

// Without pseudocounts the log-likelihood never decreases, over 50 iterations, without a floor
// and with one that is active (a constrained M-step).
TEST(DensityBaumWelch, LogLikelihoodIsMonotone) {
  for (std::uint64_t trial = 0; trial < 3; ++trial) {
    const DensityHmm truth = test::random_density_hmm(3, 2, 2, 300 + trial);
    const std::vector<FeatureSequence> data = sampled(truth, 30, 40, 400 + trial);
    for (double floor : {0.0, 0.8}) {
      SCOPED_TRACE("trial " + std::to_string(trial) + ", floor " + std::to_string(floor));
      DensityBaumWelchOptions options = unfloored(50);
      options.variance_floor.absolute = floor;
      DensityInitOptions init;
      init.variance_floor = options.variance_floor;  // a start that satisfies the floor
      const DensityHmm start = kmeans_density_hmm(3, 2, data, trial, init);
      const DensityBaumWelchResult result = density_baum_welch(start, data, options);
      ASSERT_EQ(result.loglik_history.size(), 51u);
      for (std::size_t k = 1; k < result.loglik_history.size(); ++k) {
        EXPECT_GE(result.loglik_history[k],
                  result.loglik_history[k - 1] - 1e-9 * std::abs(result.loglik_history[k - 1]))
            << "iteration " << k;
      }
      EXPECT_GT(result.loglik_history.back(), result.loglik_history.front());
      if (floor > 0.0) {
        double smallest = std::numeric_limits<double>::infinity();
        for (const GaussianMixture& b : result.model.emissions()) {
          smallest = std::min(smallest, b.variances.minCoeff());
        }
        EXPECT_EQ(smallest, floor);  // the floor was active
      }
      const std::vector<double> final_log_p = log_likelihoods(result.model, data);
      EXPECT_NEAR(result.loglik_history.back(),
                  std::accumulate(final_log_p.begin(), final_log_p.end(), 0.0),
                  1e-9 * std::abs(result.loglik_history.back()));
    }
  }
}

// The thread count does not change a bit of the result (sequences in fixed chunks).
TEST(DensityBaumWelch, ThreadCountDoesNotChangeResults) {
  const DensityHmm truth = test::random_density_hmm(3, 2, 3, 11);
  const std::vector<FeatureSequence> data = sampled(truth, 75, 30, 12);  // 3 chunks
  const DensityHmm start = kmeans_density_hmm(3, 2, data, 13);
  DensityBaumWelchOptions options;
  options.max_iterations = 8;
  options.pseudocount = 0.1;
  const DensityBaumWelchResult one = density_baum_welch(start, data, options);
  for (int threads : {2, 3, 8}) {
    options.threads = threads;
    const DensityBaumWelchResult many = density_baum_welch(start, data, options);
    EXPECT_TRUE(identical(one.model, many.model)) << threads << " threads";
    EXPECT_EQ(one.loglik_history, many.loglik_history) << threads << " threads";
  }
}

// Structural zeros of π, A and the weights stay exactly 0, pseudocounts included, and a
// component of weight 0 keeps its mean and variances.
TEST(DensityBaumWelch, StructuralZerosStayZero) {
  const DensityHmm random = test::random_density_hmm(3, 2, 2, 21);
  Eigen::VectorXd pi = random.pi();
  Eigen::MatrixXd A = random.A();
  std::vector<GaussianMixture> emissions = random.emissions();
  pi(1) = 0.0;
  A(0, 2) = 0.0;
  A(2, 2) = 0.0;
  emissions[1].weights(0) = 0.0;
  for (int i = 0; i < 3; ++i) A.row(i) /= A.row(i).sum();
  pi /= pi.sum();
  emissions[1].weights /= emissions[1].weights.sum();
  const DensityHmm start(pi, A, emissions);
  const std::vector<FeatureSequence> data =
      sampled(test::random_density_hmm(3, 2, 2, 22), 20, 20, 23);
  DensityBaumWelchOptions options;
  options.max_iterations = 10;
  options.pseudocount = 0.5;
  const DensityBaumWelchResult result = density_baum_welch(start, data, options);
  EXPECT_EQ(result.model.pi()(1), 0.0);
  EXPECT_EQ(result.model.A()(0, 2), 0.0);
  EXPECT_EQ(result.model.A()(2, 2), 0.0);
  EXPECT_GT(result.model.A()(0, 1), 0.0);
  const GaussianMixture& b = result.model.emissions()[1];
  EXPECT_EQ(b.weights(0), 0.0);
  EXPECT_EQ(b.weights(1), 1.0);
  EXPECT_EQ(b.means.row(0), start.emissions()[1].means.row(0));
  EXPECT_EQ(b.variances.row(0), start.emissions()[1].variances.row(0));
  EXPECT_NE(b.means.row(1), start.emissions()[1].means.row(1));
}

// A frozen part keeps its initial values; the others are trained.
TEST(DensityBaumWelch, FrozenPartsStayUnchanged) {
  const DensityHmm start = test::random_density_hmm(2, 2, 2, 31);
  const std::vector<FeatureSequence> data =
      sampled(test::random_density_hmm(2, 2, 2, 32), 20, 20, 33);
  auto emissions_equal = [](const DensityHmm& a, const DensityHmm& b) {
    for (std::size_t j = 0; j < a.emissions().size(); ++j) {
      const GaussianMixture& x = a.emissions()[j];
      const GaussianMixture& y = b.emissions()[j];
      if (x.weights != y.weights || x.means != y.means || x.variances != y.variances) return false;
    }
    return true;
  };
  for (int frozen = 0; frozen < 3; ++frozen) {
    DensityBaumWelchOptions options;
    options.max_iterations = 5;
    options.freeze_pi = frozen == 0;
    options.freeze_A = frozen == 1;
    options.freeze_emissions = frozen == 2;
    const DensityHmm model = density_baum_welch(start, data, options).model;
    EXPECT_EQ(model.pi() == start.pi(), frozen == 0) << "frozen " << frozen;
    EXPECT_EQ(model.A() == start.A(), frozen == 1) << "frozen " << frozen;
    EXPECT_EQ(emissions_equal(model, start), frozen == 2) << "frozen " << frozen;
  }
}

// A component without responsibility (a mean 10^6 standard deviations from every observation)
// keeps its mean and variances; without a pseudocount its weight becomes 0, with one it stays
// positive; no value is NaN.
TEST(DensityBaumWelch, ComponentWithoutResponsibilityIsKept) {
  const DensityHmm random = test::random_density_hmm(2, 2, 2, 41);
  std::vector<GaussianMixture> emissions = random.emissions();
  emissions[0].means.row(1).setConstant(1e6);
  emissions[0].variances.row(1).setConstant(1.0);
  const DensityHmm start(random.pi(), random.A(), emissions);
  const std::vector<FeatureSequence> data = sampled(random, 10, 20, 42);
  for (double pseudocount : {0.0, 0.5}) {
    DensityBaumWelchOptions options;
    options.max_iterations = 5;
    options.weights_pseudocount = pseudocount;
    const DensityBaumWelchResult result = density_baum_welch(start, data, options);
    const GaussianMixture& b = result.model.emissions()[0];
    EXPECT_EQ(b.means.row(1), emissions[0].means.row(1));
    EXPECT_EQ(b.variances.row(1), emissions[0].variances.row(1));
    EXPECT_EQ(b.weights(1) == 0.0, pseudocount == 0.0);
    EXPECT_TRUE(all_finite(result.model));
    for (double value : result.loglik_history) EXPECT_TRUE(std::isfinite(value));
  }
}

// ---------------------------------------------------------------------------------------------
// The variance floor

// The floor is max(absolute, relative · pooled variance, kMinVariance) per feature.
TEST(DensityBaumWelch, EffectiveFloorTakesTheLarger) {
  FeatureSequence a(3, 2), b(2, 2);
  a << 0, 10, 1, 10, 2, 10;
  b << 3, 10, 4, 10;
  const std::vector<FeatureSequence> data = {a, b};  // variances 2 and 0
  VarianceFloor floor;
  floor.absolute = 0.01;
  floor.relative = 0.1;
  EXPECT_EQ(effective_variance_floor(floor, 2, data), Eigen::Vector2d(0.2, 0.01));
  floor.per_feature = {0.5, 0.0};
  EXPECT_EQ(effective_variance_floor(floor, 2, data), Eigen::Vector2d(0.5, kMinVariance));
  // Weights: sequence b alone (weight 0 for a): variance 0.25 in feature 0.
  floor.per_feature.clear();
  EXPECT_EQ(effective_variance_floor(floor, 2, data, {0.0, 1.0}), Eigen::Vector2d(0.025, 0.01));
}

// A sequence that repeats one value pulls a state onto it. Without a floor that state's
// variances collapse (towards kMinVariance, the likelihood growing without bound); with the
// floor they stop at it, and everything stays finite.
TEST(DensityBaumWelch, FloorPreventsCollapseOntoARepeatedValue) {
  const DensityHmm truth = test::random_density_hmm(2, 1, 2, 51);
  std::vector<FeatureSequence> data = sampled(truth, 20, 30, 52);
  data.push_back(FeatureSequence::Constant(40, 2, 5.0));
  const DensityHmm start = kmeans_density_hmm(3, 1, data, 53);

  const DensityBaumWelchResult collapsed = density_baum_welch(start, data, unfloored(30));
  double smallest = std::numeric_limits<double>::infinity();
  for (const GaussianMixture& b : collapsed.model.emissions()) {
    smallest = std::min(smallest, b.variances.minCoeff());
  }
  EXPECT_LT(smallest, 1e-20);

  DensityBaumWelchOptions options;
  options.max_iterations = 30;
  const DensityBaumWelchResult floored = density_baum_welch(start, data, options);
  const Eigen::VectorXd expected_floor = effective_variance_floor(options.variance_floor, 2, data);
  EXPECT_EQ(floored.variance_floor, expected_floor);
  bool active = false;
  for (const GaussianMixture& b : floored.model.emissions()) {
    for (int d = 0; d < 2; ++d) {
      EXPECT_GE(b.variances.col(d).minCoeff(), expected_floor(d));
      active = active || b.variances.col(d).minCoeff() == expected_floor(d);
    }
  }
  EXPECT_TRUE(active);
  EXPECT_TRUE(all_finite(floored.model));
  for (double value : floored.loglik_history) EXPECT_TRUE(std::isfinite(value));

  // Only the repeated value: an absolute floor holds on its own (the data variance is 0).
  DensityBaumWelchOptions alone;
  alone.max_iterations = 5;
  alone.variance_floor.absolute = 0.01;
  const std::vector<FeatureSequence> constant = {FeatureSequence::Constant(10, 2, 5.0)};
  const DensityBaumWelchResult single =
      density_baum_welch(kmeans_density_hmm(2, 2, constant, 1), constant, alone);
  for (const GaussianMixture& b : single.model.emissions()) {
    EXPECT_EQ(b.variances, Eigen::MatrixXd::Constant(2, 2, 0.01));
    EXPECT_EQ(b.means, Eigen::MatrixXd::Constant(2, 2, 5.0));
  }
}

// Observations astronomically far out stay finite or make their sequence impossible (skipped):
// never a NaN.
TEST(DensityBaumWelch, ExtremeValuesGiveNoNaN) {
  const DensityHmm truth = test::random_density_hmm(2, 2, 2, 61);
  std::vector<FeatureSequence> data = sampled(truth, 10, 20, 62);
  data[3](0, 0) = 1e100;
  data[5](0, 1) = -1e-300;
  data.push_back(FeatureSequence::Constant(3, 2, 1e-200));
  DensityBaumWelchOptions options;
  options.max_iterations = 10;
  const DensityBaumWelchResult result =
      density_baum_welch(kmeans_density_hmm(2, 2, data, 63), data, options);
  EXPECT_TRUE(all_finite(result.model));
  for (double value : result.loglik_history) EXPECT_FALSE(std::isnan(value));
  // Beyond the range of the squared distance: impossible under every state, skipped.
  data.push_back(FeatureSequence::Constant(2, 2, 1e200));
  const DensityBaumWelchResult skipping = density_baum_welch(truth, data, options);
  EXPECT_EQ(skipping.skipped_sequences, std::vector<std::size_t>{data.size() - 1});
  EXPECT_TRUE(all_finite(skipping.model));
}

// ---------------------------------------------------------------------------------------------
// Sequences, options and errors

// Empty sequences, sequences of weight 0 and impossible ones are skipped; none usable is
// augur.train.301.
TEST(DensityBaumWelch, SkipsUnusableSequences) {
  const DensityHmm truth = test::random_density_hmm(2, 1, 2, 71);
  std::vector<FeatureSequence> data = sampled(truth, 4, 10, 72);
  data[0].resize(0, 2);
  data[3] = FeatureSequence::Constant(2, 2, 1e200);
  DensityBaumWelchOptions options;
  options.max_iterations = 3;
  options.weights = {1.0, 1.0, 0.0, 1.0};
  const DensityBaumWelchResult result = density_baum_welch(truth, data, options);
  EXPECT_EQ(result.skipped_sequences, (std::vector<std::size_t>{0, 2, 3}));
  EXPECT_NEAR(result.loglik_history[0], log_likelihood(truth, data[1]), 1e-9);
  options.weights = {1.0, 0.0, 0.0, 1.0};
  try {
    density_baum_welch(truth, data, options);
    ADD_FAILURE() << "expected augur.train.301";
  } catch (const Error& e) {
    EXPECT_EQ(e.id(), "augur.train.301");
  }
}

// A value that is not finite is refused naming the sequence, the step and the feature, by the
// trainer and by the initialisers.
TEST(DensityBaumWelch, RejectsNaNNamingTheSequence) {
  const DensityHmm truth = test::random_density_hmm(2, 1, 2, 81);
  std::vector<FeatureSequence> data = sampled(truth, 3, 10, 82);
  data[1] = FeatureSequence::Zero(4, 2);
  data[1](2, 1) = std::nan("");
  const std::string message = "sequence 1: step 2, feature 1 is NaN, expected a finite number";
  auto expect_message = [&](auto call) {
    try {
      call();
      ADD_FAILURE() << "expected std::invalid_argument";
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()), message);
    }
  };
  expect_message([&] { density_baum_welch(truth, data); });
  expect_message([&] { kmeans_density_hmm(2, 1, data, 1); });
  expect_message([&] { random_density_hmm(2, 1, data, 1); });
  DensityTrainingOptions training;
  training.states = 2;
  expect_message([&] { train_density(data, training); });
  DensitySelectionOptions selection;  // named by its index before the held-out split
  selection.criterion = SelectionCriterion::heldout;
  selection.heldout_every = 2;
  expect_message([&] { select_density_model(data, selection); });
  data[1] = FeatureSequence::Zero(4, 3);
  try {
    density_baum_welch(truth, data);
    ADD_FAILURE() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "sequence 1: observations have 3 features, expected 2");
  }
}

// Invalid options are refused with augur.train.302 naming the option, before any work.
TEST(DensityBaumWelch, RejectsInvalidOptionsNamingThem) {
  const DensityHmm hmm = test::random_density_hmm(2, 1, 2, 91);
  const std::vector<FeatureSequence> data = sampled(hmm, 2, 5, 92);
  auto expect_refused = [&](auto call, const std::string& location) {
    try {
      call();
      ADD_FAILURE() << "expected augur.train.302 for " << location;
    } catch (const Error& e) {
      EXPECT_EQ(e.id(), "augur.train.302") << location;
      EXPECT_EQ(e.location(), location);
    }
  };
  auto refused = [&](DensityBaumWelchOptions options, const std::string& location) {
    expect_refused([&] { density_baum_welch(hmm, data, options); }, location);
    EXPECT_TRUE(check_options(options, data.size(), 2).has_value());
  };
  DensityBaumWelchOptions options;
  options.max_iterations = -1;
  refused(options, "max_iterations");
  options = {};
  options.tolerance = std::nan("");
  refused(options, "tolerance");
  options = {};
  options.pseudocount = -1.0;
  refused(options, "pseudocount");
  options = {};
  options.A_pseudocount = std::numeric_limits<double>::infinity();
  refused(options, "A_pseudocount");
  options = {};
  options.weights_pseudocount = -0.5;
  refused(options, "weights_pseudocount");
  options = {};
  options.threads = 0;
  refused(options, "threads");
  options = {};
  options.weights = {1.0};
  refused(options, "weights");
  options.weights = {1.0, -1.0};
  refused(options, "weights/1");
  options = {};
  options.variance_floor.absolute = -1e-3;
  refused(options, "variance_floor/absolute");
  options = {};
  options.variance_floor.per_feature = {1.0, 1.0, 1.0};
  refused(options, "variance_floor/per_feature");
  options.variance_floor.per_feature = {1.0, std::nan("")};
  refused(options, "variance_floor/per_feature/1");
  options = {};
  options.variance_floor.relative = -2.0;
  refused(options, "variance_floor/relative");
  EXPECT_FALSE(check_options(DensityBaumWelchOptions{}, data.size(), 2).has_value());

  DensityInitOptions init;
  expect_refused([&] { kmeans_density_hmm(0, 1, data, 1, init); }, "states");
  expect_refused([&] { kmeans_density_hmm(2, 0, data, 1, init); }, "components");
  expect_refused([&] { random_density_hmm(2, 0, data, 1, init); }, "components");
  init.kmeans_iterations = -1;
  expect_refused([&] { kmeans_density_hmm(2, 1, data, 1, init); }, "kmeans_iterations");
  init = {};
  init.label_pseudocount = 0.0;
  expect_refused([&] { kmeans_density_hmm(2, 1, data, 1, init); }, "label_pseudocount");
  init = {};
  init.weights = {1.0, 2.0, 3.0};
  expect_refused([&] { kmeans_density_hmm(2, 1, data, 1, init); }, "weights");

  DensityTrainingOptions training;
  training.restarts = 0;
  expect_refused([&] { train_density(data, training); }, "restarts");
  training = {};
  training.components = 0;
  expect_refused([&] { train_density(data, training); }, "components");
  training = {};
  training.baum_welch.threads = 0;
  expect_refused([&] { train_density(data, training); }, "threads");

  DensitySelectionOptions selection;
  selection.min_states = 3;
  selection.max_states = 2;
  expect_refused([&] { select_density_model(data, selection); }, "states");
  selection = {};
  selection.max_components = 0;
  expect_refused([&] { select_density_model(data, selection); }, "components");
  selection = {};
  selection.criterion = SelectionCriterion::heldout;
  selection.heldout_every = 1;
  expect_refused([&] { select_density_model(data, selection); }, "heldout_every");
  selection.heldout_every = 5;  // 2 sequences: none held out
  expect_refused([&] { select_density_model(data, selection); }, "heldout_every");
}

// The tolerance stops training once the relative improvement falls below it.
TEST(DensityBaumWelch, ToleranceStopsAndCallbacksSeeEveryIteration) {
  const DensityHmm truth = separated_model(3);
  const std::vector<FeatureSequence> data = observations_of(sample(truth, 20, 30, 101));
  DensityBaumWelchOptions options;
  options.max_iterations = 500;
  options.tolerance = 1e-6;
  std::vector<double> seen;
  options.on_iteration = [&](int k, double loglik) {
    EXPECT_EQ(k, static_cast<int>(seen.size()));
    seen.push_back(loglik);
  };
  const DensityBaumWelchResult result =
      density_baum_welch(kmeans_density_hmm(3, 1, data, 1), data, options);
  EXPECT_TRUE(result.converged);
  EXPECT_LT(result.iterations, 500);
  EXPECT_EQ(seen, result.loglik_history);
  const std::size_t last = result.loglik_history.size() - 1;
  EXPECT_LT(result.loglik_history[last] - result.loglik_history[last - 1],
            1e-6 * std::abs(result.loglik_history[last - 1]));
}

// ---------------------------------------------------------------------------------------------
// Initialisation, recovery, restarts, selection

// k-means is reproducible from its seed; another seed may give another model; both are valid
// and their variances floored.
TEST(DensityInit, KMeansIsReproducibleFromItsSeed) {
  const DensityHmm truth = test::random_density_hmm(3, 2, 3, 111);
  const std::vector<FeatureSequence> data = sampled(truth, 30, 20, 112);
  const DensityHmm a = kmeans_density_hmm(4, 2, data, 7);
  const DensityHmm b = kmeans_density_hmm(4, 2, data, 7);
  EXPECT_TRUE(identical(a, b));
  bool any_differs = false;
  for (std::uint64_t seed = 8; seed < 12; ++seed) {
    any_differs = any_differs || !identical(a, kmeans_density_hmm(4, 2, data, seed));
  }
  EXPECT_TRUE(any_differs);
  EXPECT_TRUE(identical(random_density_hmm(4, 2, data, 3), random_density_hmm(4, 2, data, 3)));
  EXPECT_FALSE(identical(random_density_hmm(4, 2, data, 3), random_density_hmm(4, 2, data, 4)));
  const Eigen::VectorXd floor = effective_variance_floor(VarianceFloor{}, 3, data);
  for (const DensityHmm& model : {a, random_density_hmm(4, 2, data, 3)}) {
    EXPECT_EQ(model.num_states(), 4);
    EXPECT_EQ(model.num_components(), 2);
    EXPECT_EQ(model.num_dimensions(), 3);
    EXPECT_GT(model.pi().minCoeff(), 0.0);
    EXPECT_GT(model.A().minCoeff(), 0.0);
    for (const GaussianMixture& mixture : model.emissions()) {
      EXPECT_GT(mixture.weights.minCoeff(), 0.0);
      for (int d = 0; d < 3; ++d) EXPECT_GE(mixture.variances.col(d).minCoeff(), floor(d));
    }
  }
  // More clusters than distinct observations: still a valid model.
  const std::vector<FeatureSequence> two = {FeatureSequence::Constant(3, 3, 1.0),
                                            FeatureSequence::Constant(2, 3, -1.0)};
  EXPECT_EQ(kmeans_density_hmm(4, 3, two, 1).num_states(), 4);
}

// Sampled from a well-separated model, 200 sequences: trained from k-means, the means match the
// true ones up to a permutation of the states within 5 standard errors (σ/√n_j, σ = 1, n_j the
// observations of state j), and so do the variances (σ²·√(2/n_j)) and the self-transitions
// (√(a(1−a)/n_j)).
TEST(DensityTraining, RecoversTheMeansOfASeparatedModel) {
  const DensityHmm truth = separated_model(3);
  const std::vector<SampledFeatures> samples = sample(truth, 200, 30, 121);
  std::vector<double> visits(3, 0.0);
  for (const SampledFeatures& s : samples) {
    for (int state : s.states) visits[static_cast<std::size_t>(state)] += 1.0;
  }
  DensityTrainingOptions options;
  options.states = 3;
  options.baum_welch.max_iterations = 100;
  options.baum_welch.tolerance = 1e-9;
  const DensityTrainingResult trained = train_density(observations_of(samples), options);
  const DensityHmm& model = trained.best.model;
  std::vector<bool> taken(3, false);
  for (int j = 0; j < 3; ++j) {
    const Eigen::RowVectorXd mean = truth.emissions()[static_cast<std::size_t>(j)].means.row(0);
    int match = 0;
    for (int i = 1; i < 3; ++i) {
      if ((model.emissions()[static_cast<std::size_t>(i)].means.row(0) - mean).norm() <
          (model.emissions()[static_cast<std::size_t>(match)].means.row(0) - mean).norm()) {
        match = i;
      }
    }
    EXPECT_FALSE(taken[static_cast<std::size_t>(match)]) << "two true states match state " << match;
    taken[static_cast<std::size_t>(match)] = true;
    const double tolerance = 5.0 / std::sqrt(visits[static_cast<std::size_t>(j)]);
    const GaussianMixture& learned = model.emissions()[static_cast<std::size_t>(match)];
    EXPECT_LT((learned.means.row(0) - mean).cwiseAbs().maxCoeff(), tolerance) << "state " << j;
    EXPECT_LT((learned.variances.row(0).array() - 1.0).abs().maxCoeff(),
              5.0 * std::sqrt(2.0 / visits[static_cast<std::size_t>(j)]))
        << "state " << j;
    EXPECT_NEAR(model.A()(match, match), 0.8,
                5.0 * std::sqrt(0.8 * 0.2 / visits[static_cast<std::size_t>(j)]))
        << "state " << j;
  }
}

// Restarts: one initial model per seed, the best final log-likelihood kept.
TEST(DensityTraining, RestartsKeepTheBest) {
  const DensityHmm truth = test::random_density_hmm(3, 1, 2, 131);
  const std::vector<FeatureSequence> data = sampled(truth, 20, 20, 132);
  for (DensityRestartInit init : {DensityRestartInit::kmeans, DensityRestartInit::random}) {
    DensityTrainingOptions options;
    options.states = 3;
    options.restarts = 4;
    options.restart_init = init;
    options.baum_welch.max_iterations = 10;
    std::vector<double> reported;
    options.on_restart = [&](int r, double loglik) {
      EXPECT_EQ(r, static_cast<int>(reported.size()));
      reported.push_back(loglik);
    };
    const DensityTrainingResult result = train_density(data, options);
    ASSERT_EQ(result.restart_logliks.size(), 4u);
    EXPECT_EQ(reported, result.restart_logliks);
    const auto best =
        std::max_element(result.restart_logliks.begin(), result.restart_logliks.end());
    EXPECT_EQ(result.best_restart, static_cast<int>(best - result.restart_logliks.begin()));
    EXPECT_EQ(result.best.loglik_history.back(), *best);
    // Restart 0 is k-means with the seed itself.
    DensityBaumWelchOptions plain = options.baum_welch;
    EXPECT_EQ(density_baum_welch(kmeans_density_hmm(3, 1, data, options.seed), data, plain)
                  .loglik_history.back(),
              result.restart_logliks[0]);
  }
}

// Free parameters: π and A as for a discrete HMM; per state K − 1 weights and 2·K·D means and
// variances; structural zeros (and their components) are not parameters.
TEST(DensityTraining, FreeParameters) {
  const DensityHmm full = test::random_density_hmm(3, 2, 2, 141);
  EXPECT_EQ(free_parameters(full), 2 + 3 * 2 + 3 * (1 + 2 * 2 * 2));
  Eigen::MatrixXd A = full.A();
  A(0, 1) = 0.0;
  A.row(0) /= A.row(0).sum();
  std::vector<GaussianMixture> emissions = full.emissions();
  emissions[2].weights << 0.0, 1.0;
  EXPECT_EQ(free_parameters(DensityHmm(full.pi(), A, emissions)), 35 - 1 - 1 - 4);
}

// On clearly separated data, held-out likelihood picks the true number of states; the held-out
// sequences follow select_model's rule.
TEST(DensityTraining, SelectionPicksTheTrueNumberOfStates) {
  const DensityHmm truth = separated_model(3);
  const std::vector<FeatureSequence> data = observations_of(sample(truth, 60, 30, 151));
  DensitySelectionOptions options;
  options.min_states = 1;
  options.max_states = 5;
  options.criterion = SelectionCriterion::heldout;
  options.heldout_every = 4;
  options.training.baum_welch.max_iterations = 60;
  options.training.baum_welch.tolerance = 1e-8;
  const DensitySelectionResult result = select_density_model(data, options);
  EXPECT_EQ(result.best_states, 3);
  EXPECT_EQ(result.best_components, 1);
  ASSERT_EQ(result.candidates.size(), 5u);
  for (std::size_t h = 0; h < result.heldout.size(); ++h) {
    EXPECT_EQ(result.heldout[h] % 4, 3u);
  }
  EXPECT_EQ(result.heldout.size(), 15u);
  EXPECT_EQ(result.best.best.model.num_states(), 3);
  for (int n = 1; n <= 3; ++n) {  // no parameter of these has become 0
    EXPECT_EQ(result.candidates[static_cast<std::size_t>(n - 1)].parameters,
              (n - 1) + n * (n - 1) + n * 4);
  }
  // BIC agrees, and K = 1..2 per N is tried (N ascending, then K).
  options.criterion = SelectionCriterion::bic;
  options.max_states = 4;
  options.max_components = 2;
  const DensitySelectionResult bic = select_density_model(data, options);
  EXPECT_EQ(bic.best_states, 3);
  EXPECT_EQ(bic.best_components, 1);
  ASSERT_EQ(bic.candidates.size(), 8u);
  EXPECT_EQ(bic.candidates[1].states, 1);
  EXPECT_EQ(bic.candidates[1].components, 2);
  EXPECT_TRUE(bic.heldout.empty());
}

}  // namespace
}  // namespace augur

namespace augur {
namespace {

// Heavy tails: b'(o) = (1 − ε) b(o) + ε b_c(o), where b_c is b with every standard deviation
// times c, computed from the formula at points near and far (40 σ) from the means.
TEST(HeavyTails, DensityIsTheContaminatedMixture) {
  const DensityHmm hmm = test::random_density_hmm(3, 2, 2, 151);
  const HeavyTails tails{0.1, 10.0};
  const DensityHmm heavy = with_heavy_tails(hmm, tails);
  ASSERT_EQ(heavy.num_components(), 4);
  EXPECT_EQ(heavy.pi(), hmm.pi());
  EXPECT_EQ(heavy.A(), hmm.A());
  std::vector<GaussianMixture> inflated = hmm.emissions();
  for (GaussianMixture& mixture : inflated) mixture.variances *= 100.0;
  const DensityHmm broad(hmm.pi(), hmm.A(), inflated);
  for (int state = 0; state < 3; ++state) {
    const GaussianMixture& b = hmm.emissions()[static_cast<std::size_t>(state)];
    for (double distance : {0.0, 0.7, 3.0, 40.0}) {
      const Eigen::RowVectorXd o =
          b.means.row(0) + distance * b.variances.row(0).cwiseSqrt();
      const double expected = 0.9 * test::direct_density(hmm, state, o.data()) +
                              0.1 * test::direct_density(broad, state, o.data());
      ASSERT_GT(expected, 0.0);
      EXPECT_NEAR(heavy.log_density(state, o.data()), std::log(expected), 1e-12)
          << "state " << state << ", " << distance << " sigma";
    }
  }
}

// Far from every mean the tails bound the cost. 40 σ out in both of D = 2 features costs the plain
// Gaussian 2 · 40²/2 = 1600 nats against its mean; with tails (ε = 0.1, c = 10, so the tail is
// 4 σ_c out) log(0.9 + 0.1/c²) − log(0.1/c²) + 2 · 4²/2 = 22.9 nats.
TEST(HeavyTails, BoundThePenaltyOfAnOutlier) {
  const DensityHmm hmm = test::random_density_hmm(1, 1, 2, 152);
  const DensityHmm heavy = with_heavy_tails(hmm, {0.1, 10.0});
  const GaussianMixture& b = hmm.emissions()[0];
  const Eigen::RowVectorXd at_mean = b.means.row(0);
  const Eigen::RowVectorXd outlier = at_mean + 40.0 * b.variances.row(0).cwiseSqrt();
  const auto cost = [&](const DensityHmm& model) {
    return model.log_density(0, at_mean.data()) - model.log_density(0, outlier.data());
  };
  EXPECT_NEAR(cost(hmm), 1600.0, 1e-9);
  EXPECT_NEAR(cost(heavy), std::log(0.901) - std::log(0.001) + 16.0, 1e-9);
}

TEST(HeavyTails, WeightZeroOrScaleOneLeaveTheModel) {
  const DensityHmm hmm = test::random_density_hmm(2, 2, 3, 153);
  EXPECT_TRUE(identical(with_heavy_tails(hmm, {0.0, 10.0}), hmm));
  EXPECT_TRUE(identical(with_heavy_tails(hmm, {0.3, 1.0}), hmm));
}

TEST(HeavyTails, MirrorTiedModelsStayTied) {
  const FeatureMirror signs = {-1.0, 1.0};
  const DensityHmm tied = mirror_tied(test::random_density_hmm(2, 2, 2, 154), signs);
  ASSERT_FALSE(check_mirror_tied(tied, signs).has_value());
  const auto error = check_mirror_tied(with_heavy_tails(tied, {0.1, 10.0}), signs);
  EXPECT_FALSE(error.has_value()) << error->what();
}

TEST(HeavyTails, RejectsInvalidTailsNamingThem) {
  const DensityHmm hmm = test::random_density_hmm(2, 1, 1, 155);
  const auto rejects = [&](HeavyTails tails, const std::string& option) {
    ASSERT_TRUE(check_heavy_tails(tails).has_value());
    try {
      with_heavy_tails(hmm, tails);
      ADD_FAILURE() << "accepted weight " << tails.weight << ", scale " << tails.scale;
    } catch (const Error& e) {
      EXPECT_EQ(e.id(), "augur.train.302");
      EXPECT_EQ(e.location(), option);
    }
  };
  rejects({1.0, 10.0}, "tail_weight");
  rejects({-0.1, 10.0}, "tail_weight");
  rejects({std::nan(""), 10.0}, "tail_weight");
  rejects({0.1, 0.5}, "tail_scale");
  rejects({0.1, std::numeric_limits<double>::infinity()}, "tail_scale");
  EXPECT_FALSE(check_heavy_tails({0.0, 1.0}).has_value());
  // Variances near the largest double overflow when inflated.
  std::vector<GaussianMixture> huge = hmm.emissions();
  for (GaussianMixture& mixture : huge) mixture.variances.setConstant(1e300);
  try {
    with_heavy_tails(DensityHmm(hmm.pi(), hmm.A(), huge), {0.1, 1e10});
    ADD_FAILURE() << "an overflowing tail variance was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.location(), "tail_scale");
  }
}

}  // namespace
}  // namespace augur
