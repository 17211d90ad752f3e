// normalizer_test.cpp: compute_normalizer against brute-force enumeration of every sequence.
#include "augur/core/normalizer.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <random>
#include <vector>

namespace augur {
namespace {

constexpr double kRelative = 1e-12;  // |P_found / P_brute - 1|, i.e. |log difference|

/// A uniform double in [0, 1) from a local, fixed-seed generator (no std distributions, so the
/// models are the same on every platform).
double uniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

/// A random stochastic row; with `zero_probability` > 0 some entries are structural zeros, but
/// never all of them.
Eigen::RowVectorXd random_row(std::mt19937_64& rng, int size, double zero_probability) {
  Eigen::RowVectorXd row(size);
  for (int k = 0; k < size; ++k) {
    row(k) = uniform(rng) < zero_probability ? 0.0 : 0.05 + uniform(rng);
  }
  if (row.sum() == 0.0) row(static_cast<int>(rng() % static_cast<std::uint64_t>(size))) = 1.0;
  return row / row.sum();
}

Hmm random_model(int n, int m, std::uint64_t seed, double zero_probability) {
  std::mt19937_64 rng(seed);
  Eigen::VectorXd pi = random_row(rng, n, zero_probability).transpose();
  Eigen::MatrixXd A(n, n);
  Eigen::MatrixXd B(n, m);
  for (int i = 0; i < n; ++i) A.row(i) = random_row(rng, n, zero_probability);
  for (int i = 0; i < n; ++i) B.row(i) = random_row(rng, m, zero_probability);
  return Hmm(pi, A, B);
}

/// max over all M^t sequences of P(O_1..t), for t = 1..max_length, by depth-first enumeration
/// with the unscaled forward recursion α_{t+1}(j) = Σ_i α_t(i) a_ij b_j(o) (Rabiner 1989,
/// eqs. 19-20). Independent of the code under test: no scaling, no bounds, no pruning.
std::vector<double> brute_force_max(const Hmm& hmm, int max_length) {
  const int n = hmm.num_states();
  const int m = hmm.num_symbols();
  std::vector<double> best(static_cast<std::size_t>(max_length) + 1, 0.0);
  std::function<void(const std::vector<double>&, int)> visit = [&](const std::vector<double>& alpha,
                                                                  int length) {
    double total = 0.0;
    for (double a : alpha) total += a;
    if (total > best[static_cast<std::size_t>(length)]) best[static_cast<std::size_t>(length)] = total;
    if (length == max_length) return;
    for (int o = 0; o < m; ++o) {
      std::vector<double> next(static_cast<std::size_t>(n), 0.0);
      for (int j = 0; j < n; ++j) {
        double sum = 0.0;
        for (int i = 0; i < n; ++i) sum += alpha[static_cast<std::size_t>(i)] * hmm.A()(i, j);
        next[static_cast<std::size_t>(j)] = sum * hmm.B()(j, o);
      }
      visit(next, length + 1);
    }
  };
  for (int o = 0; o < m; ++o) {
    std::vector<double> alpha(static_cast<std::size_t>(n));
    for (int j = 0; j < n; ++j) alpha[static_cast<std::size_t>(j)] = hmm.pi()(j) * hmm.B()(j, o);
    visit(alpha, 1);
  }
  return best;
}

/// Exact results equal the brute-force maximum within kRelative, with upper == lower.
void expect_exact_match(const Hmm& hmm, int max_length, const std::string& label) {
  const std::vector<double> brute = brute_force_max(hmm, max_length);
  const std::vector<NormalizerBound> bounds =
      compute_normalizer(hmm, static_cast<std::size_t>(max_length));
  ASSERT_EQ(bounds.size(), static_cast<std::size_t>(max_length)) << label;
  for (int t = 1; t <= max_length; ++t) {
    const NormalizerBound& bound = bounds[static_cast<std::size_t>(t - 1)];
    const double expected = std::log(brute[static_cast<std::size_t>(t)]);
    EXPECT_TRUE(bound.exact) << label << " t=" << t;
    EXPECT_NEAR(bound.log_lower, expected, kRelative) << label << " t=" << t;
    EXPECT_EQ(bound.log_upper, bound.log_lower) << label << " t=" << t;
  }
}

void expect_monotone(const std::vector<NormalizerBound>& bounds, const std::string& label) {
  for (std::size_t i = 1; i < bounds.size(); ++i) {
    EXPECT_LE(bounds[i].log_lower, bounds[i - 1].log_lower) << label << " t=" << i + 1;
    EXPECT_LE(bounds[i].log_upper, bounds[i - 1].log_upper) << label << " t=" << i + 1;
  }
}

// Every N ≤ 4, M ≤ 4, t ≤ 7 on dense random models agrees with enumeration.
TEST(Normalizer, MatchesBruteForceOnDenseModels) {
  for (int n = 1; n <= 4; ++n) {
    for (int m = 1; m <= 4; ++m) {
      for (std::uint64_t seed = 1; seed <= 4; ++seed) {
        const Hmm hmm = random_model(n, m, 1000 * seed + 10 * n + m, 0.0);
        expect_exact_match(hmm, 7, "dense N=" + std::to_string(n) + " M=" + std::to_string(m) +
                                       " seed=" + std::to_string(seed));
      }
    }
  }
}

// The same with structural zeros in π, A and B (impossible symbols, absorbing states).
TEST(Normalizer, MatchesBruteForceOnSparseModels) {
  for (int n = 1; n <= 4; ++n) {
    for (int m = 1; m <= 4; ++m) {
      for (std::uint64_t seed = 1; seed <= 6; ++seed) {
        const Hmm hmm = random_model(n, m, 7777 * seed + 10 * n + m, 0.5);
        expect_exact_match(hmm, 7, "sparse N=" + std::to_string(n) + " M=" + std::to_string(m) +
                                       " seed=" + std::to_string(seed));
      }
    }
  }
}

// Longer sequences (t ≤ 10), where the multi-symbol lookahead of the bound is fully used.
TEST(Normalizer, MatchesBruteForceAtLength10) {
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    for (double zeros : {0.0, 0.4}) {
      expect_exact_match(random_model(3, 3, 555 * seed, zeros), 10,
                         "N=3 M=3 seed=" + std::to_string(seed) + " zeros=" + std::to_string(zeros));
    }
  }
}

// A symbol that no state can emit (a zero column of B) is never chosen and causes no NaN.
TEST(Normalizer, SymbolImpossibleInEveryState) {
  Eigen::VectorXd pi(3);
  pi << 0.5, 0.5, 0.0;
  Eigen::MatrixXd A(3, 3);
  A << 0.1, 0.9, 0.0,  //
      0.0, 0.3, 0.7,   //
      1.0, 0.0, 0.0;
  Eigen::MatrixXd B(3, 4);
  B << 0.6, 0.0, 0.4, 0.0,  //
      0.2, 0.0, 0.3, 0.5,   //
      0.0, 0.0, 0.0, 1.0;
  expect_exact_match(Hmm(pi, A, B), 7, "zero column");
}

// Exact ties everywhere (uniform emissions): max = M^-t, found without expanding the tree.
TEST(Normalizer, UniformEmissionsTieEverywhere) {
  const int n = 4;
  const int m = 5;
  std::mt19937_64 rng(42);
  Eigen::VectorXd pi = random_row(rng, n, 0.0).transpose();
  Eigen::MatrixXd A(n, n);
  for (int i = 0; i < n; ++i) A.row(i) = random_row(rng, n, 0.0);
  const Eigen::MatrixXd B = Eigen::MatrixXd::Constant(n, m, 1.0 / m);
  const std::vector<NormalizerBound> bounds = compute_normalizer(Hmm(pi, A, B), 300);
  for (std::size_t t = 1; t <= bounds.size(); ++t) {
    EXPECT_TRUE(bounds[t - 1].exact) << "t=" << t;
    EXPECT_NEAR(bounds[t - 1].log_lower, -static_cast<double>(t) * std::log(m), 1e-12 * t)
        << "t=" << t;
  }
}

// A deterministic cycle emits one sequence with probability 1 at every length.
TEST(Normalizer, DeterministicModelHasProbabilityOne) {
  Eigen::VectorXd pi(3);
  pi << 1.0, 0.0, 0.0;
  Eigen::MatrixXd A(3, 3);
  A << 0, 1, 0,  //
      0, 0, 1,   //
      1, 0, 0;
  Eigen::MatrixXd B(3, 3);
  B << 0, 0, 1,  //
      1, 0, 0,   //
      0, 1, 0;
  const std::vector<NormalizerBound> bounds = compute_normalizer(Hmm(pi, A, B), 50);
  ASSERT_EQ(bounds.size(), 50u);
  for (const NormalizerBound& bound : bounds) {
    EXPECT_TRUE(bound.exact);
    EXPECT_EQ(bound.log_lower, 0.0);
    EXPECT_EQ(bound.log_upper, 0.0);
  }
}

// Under a tiny node budget the bounds still bracket the true maximum, and say they are not exact.
TEST(Normalizer, BudgetGivesCertifiedBounds) {
  int inexact = 0;
  for (std::size_t budget : {0, 1, 2, 5, 20}) {
    for (std::uint64_t seed = 1; seed <= 5; ++seed) {
      for (double zeros : {0.0, 0.4}) {
        const Hmm hmm = random_model(4, 4, 31 * seed + budget, zeros);
        const std::vector<double> brute = brute_force_max(hmm, 7);
        NormalizerOptions options;
        options.node_budget = budget;
        options.beam_width = 1;
        const std::vector<NormalizerBound> bounds = compute_normalizer(hmm, 7, options);
        ASSERT_EQ(bounds.size(), 7u);
        const std::string label = "budget=" + std::to_string(budget) +
                                  " seed=" + std::to_string(seed) + " zeros=" + std::to_string(zeros);
        for (std::size_t t = 1; t <= 7; ++t) {
          const NormalizerBound& bound = bounds[t - 1];
          const double expected = std::log(brute[t]);
          EXPECT_LE(bound.log_lower, expected + kRelative) << label << " t=" << t;
          EXPECT_GE(bound.log_upper, expected - kRelative) << label << " t=" << t;
          if (bound.exact) {
            EXPECT_NEAR(bound.log_lower, expected, kRelative) << label << " t=" << t;
            EXPECT_EQ(bound.log_upper, bound.log_lower) << label << " t=" << t;
          } else {
            EXPECT_GT(bound.log_upper, bound.log_lower) << label << " t=" << t;
            ++inexact;
          }
        }
        expect_monotone(bounds, label);
      }
    }
  }
  EXPECT_GT(inexact, 20);  // the budget path really was taken
}

// max_{t+1} ≤ max_t, for exact results on larger models than enumeration can reach.
TEST(Normalizer, MonotoneNonIncreasingInLength) {
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    for (double zeros : {0.0, 0.3}) {
      const Hmm hmm = random_model(5, 6, 99 * seed, zeros);
      NormalizerOptions options;
      options.node_budget = 20000;  // some lengths run out of it: both kinds of result are checked
      const std::vector<NormalizerBound> bounds = compute_normalizer(hmm, 25, options);
      ASSERT_EQ(bounds.size(), 25u);
      expect_monotone(bounds, "seed=" + std::to_string(seed) + " zeros=" + std::to_string(zeros));
      for (const NormalizerBound& bound : bounds) {
        EXPECT_TRUE(std::isfinite(bound.log_lower));
        EXPECT_LE(bound.log_lower, bound.log_upper);
      }
    }
  }
}

// Long horizons stay finite (the search is scaled, nothing underflows to 0).
TEST(Normalizer, LongHorizonDoesNotUnderflow) {
  const Hmm hmm = random_model(3, 3, 5, 0.0);
  const std::vector<NormalizerBound> bounds = compute_normalizer(hmm, 3000);
  ASSERT_EQ(bounds.size(), 3000u);
  EXPECT_TRUE(std::isfinite(bounds.back().log_lower));
  EXPECT_LT(bounds.back().log_lower, -745.0);  // below the smallest positive double
  EXPECT_TRUE(std::isfinite(bounds.back().log_upper));
  expect_monotone(bounds, "long");
}

// Length 0 asks for nothing.
TEST(Normalizer, ZeroLengthIsEmpty) {
  EXPECT_TRUE(compute_normalizer(random_model(2, 2, 1, 0.0), 0).empty());
}

}  // namespace
}  // namespace augur
