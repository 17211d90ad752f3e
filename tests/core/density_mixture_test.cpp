// density_mixture_test.cpp: accuracy of the density forward step for Gaussian mixtures (K > 1),
// whose linear step sums the components' exponentials with no logarithm per state
// (DensityTables::mixture_emissions): log p and α̂ after every step against the forward algorithm
// in long double log space, and against the step before it (log-sum-exp over the components), on
// random models with components e^700 and more apart, observations 30 to 10^4 σ away and
// structural zeros in A.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "augur/core/density_algorithms.hpp"
#include "augur/core/density_hmm.hpp"
#include "density_filter_reference.hpp"
#include "density_test_support.hpp"

namespace augur {
namespace {

using Long = long double;
constexpr Long kLongMinusInfinity = -std::numeric_limits<Long>::infinity();

Long log_sum_exp(const std::vector<Long>& x) {
  Long largest = kLongMinusInfinity;
  for (Long value : x) largest = std::max(largest, value);
  if (largest == kLongMinusInfinity) return largest;
  Long sum = 0.0L;
  for (Long value : x) sum += std::exp(value - largest);
  return largest + std::log(sum);
}

// The forward algorithm in long double log space, straight from the parameters: log b_j(o) by
// log-sum-exp over the components, log α_t(j) and log p(O_1..t) after every step.
class LongDoubleForward {
 public:
  explicit LongDoubleForward(const DensityHmm& hmm) : hmm_(hmm) {}

  void add(const double* o) {
    const int n = hmm_.num_states();
    std::vector<Long> log_b(static_cast<std::size_t>(n));
    for (int j = 0; j < n; ++j) {
      const GaussianMixture& mixture = hmm_.emissions()[static_cast<std::size_t>(j)];
      std::vector<Long> parts;
      for (int k = 0; k < hmm_.num_components(); ++k) {
        Long part = std::log(static_cast<Long>(mixture.weights(k)));
        for (int d = 0; d < hmm_.num_dimensions(); ++d) {
          const Long variance = mixture.variances(k, d);
          const Long z = static_cast<Long>(o[d]) - static_cast<Long>(mixture.means(k, d));
          part -= 0.5L * std::log(2.0L * 3.14159265358979323846264338327950288L * variance) +
                  0.5L * z * z / variance;
        }
        parts.push_back(part);
      }
      log_b[static_cast<std::size_t>(j)] = log_sum_exp(parts);
    }
    std::vector<Long> next(static_cast<std::size_t>(n));
    for (int j = 0; j < n; ++j) {
      Long from = 0.0L;
      if (log_alpha_.empty()) {
        from = std::log(static_cast<Long>(hmm_.pi()(j)));
      } else {
        std::vector<Long> terms;
        for (int i = 0; i < n; ++i) {
          terms.push_back(log_alpha_[static_cast<std::size_t>(i)] +
                          std::log(static_cast<Long>(hmm_.A()(i, j))));
        }
        from = log_sum_exp(terms);
      }
      next[static_cast<std::size_t>(j)] = from + log_b[static_cast<std::size_t>(j)];
    }
    const Long step = log_sum_exp(next);
    for (Long& value : next) value -= step;
    log_alpha_ = next;
    log_p_ += step;
    magnitude_ += std::fabs(step);
  }

  Long log_p() const { return log_p_; }
  /// Σ_t |log c_t|: the scale of the rounding of log p, which sums the steps.
  Long magnitude() const { return magnitude_; }
  Long alpha(int j) const { return std::exp(log_alpha_[static_cast<std::size_t>(j)]); }

 private:
  const DensityHmm& hmm_;
  std::vector<Long> log_alpha_;
  Long log_p_ = 0.0L;
  Long magnitude_ = 0.0L;
};

// A random model of N states with K components whose weights and spreads are drawn to be extreme
// by `kind`: 0 as random_density_hmm; 1 weights e^700 and more apart (1 and 1e-305 .. 1e-320,
// subnormal included); 2 variances 1e-300 beside 1 (densities e^1000 and more apart at the same
// mean); 3 components ±150 apart (one underflows while another carries the state); and with about
// a third of A's entries (and some of π's) structural zeros where `sparse`.
DensityHmm extreme_mixture_hmm(int n, int k, int d, std::uint64_t seed, int kind, bool sparse) {
  const DensityHmm base = test::random_density_hmm(n, k, d, seed);
  std::mt19937_64 rng(seed * 31 + 7);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  Eigen::VectorXd pi = base.pi();
  Eigen::MatrixXd A = base.A();
  std::vector<GaussianMixture> emissions = base.emissions();
  for (int j = 0; j < n; ++j) {
    GaussianMixture& mixture = emissions[static_cast<std::size_t>(j)];
    for (int c = 0; c < k; ++c) {
      if (kind == 1 && c % 2 == 1)
        mixture.weights(c) = std::pow(10.0, -305.0 - 15.0 * uniform(rng));
      if (kind == 2 && c % 2 == 1) mixture.variances.row(c).setConstant(1e-300);
      if (kind == 3) mixture.means.row(c).array() += 150.0 * static_cast<double>(c % 3) - 150.0;
    }
    mixture.weights /= mixture.weights.sum();
  }
  if (sparse) {
    auto thin = [&](auto row) {
      for (Eigen::Index i = 0; i < row.size(); ++i) {
        if (uniform(rng) < 0.35) row(i) = 0.0;
      }
      if (row.sum() == 0.0) row(static_cast<Eigen::Index>(rng() % row.size())) = 1.0;
      row /= row.sum();
    };
    thin(pi.array());
    for (Eigen::Index i = 0; i < n; ++i) thin(A.row(i).array());
  }
  return DensityHmm(pi, A, emissions);
}

// Sequences drawn from the model, lengths 1..max_length, with about `outlier_share` of the
// observations moved 30 to 10^4 σ away (σ = 1.5, the largest spread of random_density_hmm) in
// every feature; with kind 2 some observations sit exactly on a tight component's mean.
std::vector<FeatureSequence> mixture_sequences(const DensityHmm& hmm, int count, int max_length,
                                               std::uint64_t seed, double outlier_share) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::vector<FeatureSequence> sequences;
  for (int s = 0; s < count; ++s) {
    const int length = 1 + static_cast<int>(rng() % static_cast<std::uint64_t>(max_length));
    FeatureSequence x = sample(hmm, 1, length, rng())[0].observations;
    for (Eigen::Index t = 0; t < x.rows(); ++t) {
      const double u = uniform(rng);
      if (u < outlier_share) {
        const double sigmas = 30.0 * std::pow(1e4 / 30.0, uniform(rng));
        x.row(t).array() += (uniform(rng) < 0.5 ? -1.5 : 1.5) * sigmas;
      } else if (u < 2 * outlier_share) {
        const auto j =
            static_cast<std::size_t>(rng() % static_cast<std::uint64_t>(hmm.num_states()));
        const auto c =
            static_cast<Eigen::Index>(rng() % static_cast<std::uint64_t>(hmm.num_components()));
        x.row(t) = hmm.emissions()[j].means.row(c);
      }
    }
    sequences.push_back(std::move(x));
  }
  return sequences;
}

struct Agreement {
  long steps = 0;
  long log_space_steps = 0;  // by the frozen reference (the same decisions as the filter)
  double worst_log_p = 0.0;  // the largest |error| of log p over its scale
  double worst_alpha = 0.0;  // the largest |error| of α̂(j)
};

// The filter after every observation against the long double forward algorithm.
::testing::AssertionResult agrees_with_long_double(const DensityHmm& hmm, const FeatureSequence& x,
                                                   Agreement& agreement) {
  DensityForwardFilter filter(hmm);
  test::ReferenceDensityFilter reference(hmm);
  LongDoubleForward exact(hmm);
  for (Eigen::Index t = 0; t < x.rows(); ++t) {
    filter.add(x.row(t).data());
    reference.add(x.row(t).data());
    exact.add(x.row(t).data());
    ++agreement.steps;
    if (exact.log_p() == kLongMinusInfinity) {
      if (!filter.impossible()) return ::testing::AssertionFailure() << "step " << t << " possible";
      break;
    }
    const double error =
        static_cast<double>(std::fabs(static_cast<Long>(filter.log_likelihood()) - exact.log_p()) /
                            (1.0L + exact.magnitude()));
    agreement.worst_log_p = std::max(agreement.worst_log_p, error);
    if (!(error <= 1e-12)) {
      return ::testing::AssertionFailure()
             << "step " << t << ": log p " << filter.log_likelihood() << ", long double "
             << static_cast<double>(exact.log_p()) << " (scale "
             << static_cast<double>(exact.magnitude()) << ")";
    }
    for (int j = 0; j < hmm.num_states(); ++j) {
      const double alpha_error = static_cast<double>(
          std::fabs(static_cast<Long>(filter.state_probabilities()(j)) - exact.alpha(j)));
      agreement.worst_alpha = std::max(agreement.worst_alpha, alpha_error);
      if (!(alpha_error <= 1e-12)) {
        return ::testing::AssertionFailure()
               << "step " << t << ", state " << j << ": " << filter.state_probabilities()(j)
               << ", long double " << static_cast<double>(exact.alpha(j));
      }
    }
  }
  agreement.log_space_steps += static_cast<long>(reference.log_steps());
  return ::testing::AssertionSuccess();
}

TEST(DensityMixture, StepsMatchTheLongDoubleForwardAlgorithm) {
  // N = 2..20 (the register layouts of 4, 8, 12 and 16 padded states, and the general one),
  // K = 2, 3, 4, every kind of extreme model, dense and sparse.
  Agreement agreement;
  int sequences = 0;
  for (int n : {2, 5, 8, 13, 16, 20}) {
    for (int k : {2, 3, 4}) {
      for (int kind = 0; kind < 4; ++kind) {
        const auto seed = static_cast<std::uint64_t>(1000 * n + 100 * k + 10 * kind);
        const int d = 1 + static_cast<int>(seed / 10 % 4);
        const bool sparse = (n + k + kind) % 2 == 0;
        const DensityHmm hmm = extreme_mixture_hmm(n, k, d, seed, kind, sparse);
        for (const FeatureSequence& x : mixture_sequences(hmm, 6, 60, seed + 1, 0.04)) {
          EXPECT_TRUE(agrees_with_long_double(hmm, x, agreement))
              << "N=" << n << " K=" << k << " D=" << d << " kind " << kind
              << (sparse ? " sparse" : "");
          ++sequences;
        }
      }
    }
  }
  EXPECT_EQ(sequences, 6 * 3 * 4 * 6);
  // Most steps linear (the path under test), some in log space (the outliers).
  EXPECT_GT(agreement.steps - agreement.log_space_steps, agreement.steps * 3 / 4);
  EXPECT_GT(agreement.log_space_steps, 100);
  std::printf("%ld steps, %ld in log space; worst log p error %.3g of its scale, α̂ %.3g\n",
              agreement.steps, agreement.log_space_steps, agreement.worst_log_p,
              agreement.worst_alpha);
}

// A state carried by one component while the other underflows: exp(c_jk − best) is 0 for the
// far component, and the step stays linear (the floor test reads the largest component).
TEST(DensityMixture, AnUnderflowingComponentLeavesTheStepLinear) {
  Eigen::VectorXd pi = Eigen::VectorXd::Constant(2, 0.5);
  Eigen::MatrixXd A(2, 2);
  A << 0.9, 0.1,  //
      0.2, 0.8;
  std::vector<GaussianMixture> emissions;
  for (double offset : {0.0, 1.0}) {
    GaussianMixture mixture{Eigen::VectorXd::Constant(2, 0.5), Eigen::MatrixXd(2, 1),
                            Eigen::MatrixXd::Ones(2, 1)};
    mixture.means << offset, 400.0 + offset;
    emissions.push_back(mixture);
  }
  const DensityHmm hmm(pi, A, emissions);
  FeatureSequence x(200, 1);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> normal(0.5, 1.0);
  for (Eigen::Index t = 0; t < x.rows(); ++t) x(t, 0) = normal(rng) + (t % 50 < 25 ? 0.0 : 400.0);
  Agreement agreement;
  EXPECT_TRUE(agrees_with_long_double(hmm, x, agreement));
  EXPECT_EQ(agreement.log_space_steps, 0);
}

// Against the step before it (log-sum-exp over the components, libm exp and log): the same
// numbers to rounding, and the same decisions on impossibility.
TEST(DensityMixture, AgreesWithTheLogSumExpStepToRounding) {
  double worst = 0.0;
  for (int n : {3, 8, 17}) {
    for (int k : {2, 3, 4}) {
      for (int kind = 0; kind < 4; ++kind) {
        const auto seed = static_cast<std::uint64_t>(7000 + 100 * n + 10 * k + kind);
        const DensityHmm hmm = extreme_mixture_hmm(n, k, 3, seed, kind, kind % 2 == 1);
        for (const FeatureSequence& x : mixture_sequences(hmm, 8, 80, seed + 3, 0.03)) {
          DensityForwardFilter filter(hmm);
          test::ReferenceDensityFilter before(hmm, test::MixtureStep::kLogSumExp);
          Long scale = 1.0L;
          for (Eigen::Index t = 0; t < x.rows(); ++t) {
            const double previous = before.log_likelihood();
            filter.add(x.row(t).data());
            before.add(x.row(t).data());
            ASSERT_EQ(filter.impossible(), before.impossible()) << "step " << t;
            if (before.impossible()) break;
            scale += std::fabs(static_cast<Long>(before.log_likelihood()) - previous);
            const double error = static_cast<double>(
                std::fabs(static_cast<Long>(filter.log_likelihood()) - before.log_likelihood()) /
                scale);
            worst = std::max(worst, error);
            ASSERT_LE(error, 1e-13)
                << "N=" << n << " K=" << k << " kind " << kind << ", step " << t;
          }
        }
      }
    }
  }
  std::printf("worst log p difference %.3g of its scale\n", worst);
}

}  // namespace
}  // namespace augur
