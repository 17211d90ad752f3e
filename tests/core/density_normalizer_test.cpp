// density_normalizer_test.cpp: compute_density_normalizer and check_density_normalizer against
// brute force over grids of feature sequences, closed forms, and tampered tables.
#include "augur/core/density_normalizer.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "augur/core/density_algorithms.hpp"
#include "density_test_support.hpp"

namespace augur {
namespace {

constexpr double kNegInf = -std::numeric_limits<double>::infinity();

/// |x| · 1e-12, at least 1e-12: the rounding allowed between two evaluations of one log p.
double rounding(double x) {
  return 1e-12 * std::max(1.0, std::abs(x));
}

/// The maximum of log p(O_1..t) over every sequence of points of a grid, for t = 1..max_length,
/// by depth-first enumeration with the unscaled forward recursion (Rabiner 1989, eqs. 19-20) on
/// densities computed directly from the formula: independent of the code under test.
///
/// The grid spans, in every feature d, [min μ_d, max μ_d] over all components in `points_per_dim`
/// steps of h_d, plus every component mean. Every stationary point of p, the maximum included, is
/// a fixed point of the EM map o_s ← (Σ r Λ)^-1 Σ r Λ μ, so each of its o_s lies in that box; and
/// ∇² log p ≥ −max Λ (log p is a log-sum-exp of concave quadratics with Hessians −Λ_c, plus a
/// covariance term ≥ 0), so the grid point nearest the maximiser, at most h_d / 2 away in every
/// coordinate, is at most slack() = t Σ_d max_c λ_cd h_d² / 8 below it.
struct Grid {
  std::vector<std::vector<double>> points;
  std::vector<double> spacing;    // h_d
  std::vector<double> precision;  // max_c λ_cd

  Grid(const DensityHmm& hmm, int points_per_dim) {
    const int dims = hmm.num_dimensions();
    std::vector<double> lo(dims, std::numeric_limits<double>::infinity());
    std::vector<double> hi(dims, -std::numeric_limits<double>::infinity());
    precision.assign(dims, 0.0);
    std::vector<std::vector<double>> means;
    for (const GaussianMixture& b : hmm.emissions()) {
      for (int c = 0; c < hmm.num_components(); ++c) {
        std::vector<double> mean(dims);
        for (int d = 0; d < dims; ++d) {
          mean[d] = b.means(c, d);
          lo[d] = std::min(lo[d], mean[d]);
          hi[d] = std::max(hi[d], mean[d]);
          precision[d] = std::max(precision[d], 1.0 / b.variances(c, d));
        }
        means.push_back(mean);
      }
    }
    for (int d = 0; d < dims; ++d) spacing.push_back((hi[d] - lo[d]) / (points_per_dim - 1));
    std::vector<int> index(dims, 0);
    while (true) {
      std::vector<double> point(dims);
      for (int d = 0; d < dims; ++d) point[d] = lo[d] + spacing[d] * index[d];
      points.push_back(point);
      int d = 0;
      while (d < dims && ++index[d] == points_per_dim) index[d++] = 0;
      if (d == dims) break;
    }
    points.insert(points.end(), means.begin(), means.end());
  }

  double slack(std::size_t t) const {
    double per_step = 0.0;
    for (std::size_t d = 0; d < spacing.size(); ++d) {
      per_step += precision[d] * spacing[d] * spacing[d] / 8.0;
    }
    return static_cast<double>(t) * per_step;
  }

  /// max over grid sequences of log p(O_1..t), index t = 1..max_length.
  std::vector<double> maximum(const DensityHmm& hmm, int max_length) const {
    const int n = hmm.num_states();
    std::vector<std::vector<double>> b(points.size(), std::vector<double>(n));
    for (std::size_t p = 0; p < points.size(); ++p) {
      for (int j = 0; j < n; ++j) b[p][j] = test::direct_density(hmm, j, points[p].data());
    }
    std::vector<double> best(max_length + 1, 0.0);
    std::function<void(const std::vector<double>&, int)> visit =
        [&](const std::vector<double>& alpha, int length) {
          double total = 0.0;
          for (double a : alpha) total += a;
          best[length] = std::max(best[length], total);
          if (length == max_length) return;
          std::vector<double> predicted(n, 0.0);
          for (int i = 0; i < n; ++i) {
            for (int j = 0; j < n; ++j) predicted[j] += alpha[i] * hmm.A()(i, j);
          }
          std::vector<double> next(n);
          for (std::size_t p = 0; p < points.size(); ++p) {
            for (int j = 0; j < n; ++j) next[j] = predicted[j] * b[p][j];
            visit(next, length + 1);
          }
        };
    for (std::size_t p = 0; p < points.size(); ++p) {
      std::vector<double> alpha(n);
      for (int j = 0; j < n; ++j) alpha[j] = hmm.pi()(j) * b[p][j];
      visit(alpha, 1);
    }
    std::vector<double> logs(max_length + 1);
    for (int t = 1; t <= max_length; ++t) logs[t] = std::log(best[t]);
    return logs;
  }
};

/// The bounds bracket the grid maximum, and log_lower is at least as good as the grid.
void expect_brackets_grid(const std::vector<NormalizerBound>& bounds, const Grid& grid,
                          const std::vector<double>& grid_max, const std::string& label) {
  for (std::size_t t = 1; t <= bounds.size(); ++t) {
    const NormalizerBound& bound = bounds[t - 1];
    const std::string at = label + " t=" + std::to_string(t);
    ASSERT_TRUE(std::isfinite(bound.log_lower)) << at;
    ASSERT_TRUE(std::isfinite(bound.log_upper)) << at;
    EXPECT_LE(bound.log_lower, bound.log_upper) << at;
    EXPECT_LE(grid_max[t], bound.log_upper + rounding(bound.log_upper)) << at;
    // The ascent finds at least what the grid finds (up to rounding), and never more than the
    // maximum, which is within slack() of the grid.
    EXPECT_GE(bound.log_lower, grid_max[t] - 1e-9) << at;
    EXPECT_LE(bound.log_lower, grid_max[t] + grid.slack(t) + rounding(grid_max[t])) << at;
    if (bound.exact) {
      EXPECT_EQ(bound.log_lower, bound.log_upper) << at;
    }
  }
}

/// A DensityHmm with the given means (N × K × D, row c = j·K + k), variances and random π, A,
/// weights.
DensityHmm model_with_means(const std::vector<std::vector<double>>& means, int n, int k,
                            const std::vector<double>& variances, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  auto row = [&](int size) {
    Eigen::VectorXd values(size);
    for (int i = 0; i < size; ++i) values(i) = uniform(rng) + 0.05;
    return Eigen::VectorXd(values / values.sum());
  };
  const int d = static_cast<int>(means[0].size());
  Eigen::VectorXd pi = row(n);
  Eigen::MatrixXd A(n, n);
  for (int i = 0; i < n; ++i) A.row(i) = row(n).transpose();
  std::vector<GaussianMixture> emissions;
  for (int j = 0; j < n; ++j) {
    GaussianMixture b{row(k), Eigen::MatrixXd(k, d), Eigen::MatrixXd(k, d)};
    for (int c = 0; c < k; ++c) {
      for (int f = 0; f < d; ++f) {
        b.means(c, f) = means[static_cast<std::size_t>(j * k + c)][static_cast<std::size_t>(f)];
        b.variances(c, f) = variances[static_cast<std::size_t>(j * k + c)];
      }
    }
    emissions.push_back(b);
  }
  return DensityHmm(pi, A, emissions);
}

/// A model whose N·K components sit on distinct corners of a lattice of pitch `pitch` (with
/// variances in [0.5, 1): pitch 10 is at least 10 standard deviations).
DensityHmm separated_model(int n, int k, int d, double pitch, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<std::vector<double>> means;
  std::vector<double> variances;
  std::vector<int> cells;  // 3^d lattice corners (d = 1: a row of 9)
  const int corners = d == 1 ? 9 : (d == 2 ? 9 : 27);
  for (int c = 0; c < corners; ++c) cells.push_back(c);
  std::shuffle(cells.begin(), cells.end(), rng);
  for (int c = 0; c < n * k; ++c) {
    std::vector<double> mean(d, 0.0);
    int cell = cells[static_cast<std::size_t>(c)];
    for (int f = 0; f < d; ++f) {
      mean[f] = pitch * (cell % 3) + 0.1 * f;
      cell /= 3;
    }
    if (d == 1) mean[0] = pitch * cells[static_cast<std::size_t>(c)];
    means.push_back(mean);
    variances.push_back(0.5 + 0.5 * std::uniform_real_distribution<double>(0.0, 1.0)(rng));
  }
  return model_with_means(means, n, k, variances, seed + 1);
}

// Tiny random models (states overlapping) against the grid: N ≤ 3, K ≤ 2, D ≤ 2, t ≤ 3.
TEST(DensityNormalizer, BracketsTheGridMaximumOnTinyModels) {
  int exact = 0;
  int total = 0;
  for (int n = 1; n <= 3; ++n) {
    for (int k = 1; k <= 2; ++k) {
      for (int d = 1; d <= 2; ++d) {
        for (std::uint64_t seed = 1; seed <= 4; ++seed) {
          const DensityHmm hmm = test::random_density_hmm(n, k, d, 100 * seed + 10 * n + k + d);
          const int length = d == 1 ? 3 : 2;
          const Grid grid(hmm, d == 1 ? 61 : 25);
          const std::vector<double> grid_max = grid.maximum(hmm, length);
          const std::vector<NormalizerBound> bounds = compute_density_normalizer(hmm, length);
          ASSERT_EQ(bounds.size(), static_cast<std::size_t>(length));
          expect_brackets_grid(bounds, grid, grid_max,
                               "N=" + std::to_string(n) + " K=" + std::to_string(k) +
                                   " D=" + std::to_string(d) + " seed=" + std::to_string(seed));
          for (const NormalizerBound& bound : bounds) exact += bound.exact;
          total += length;
        }
      }
    }
  }
  EXPECT_GT(exact, 0);      // N = 1, K = 1 at least is exact
  EXPECT_LT(exact, total);  // and overlapping models are not: both kinds were checked
}

// Length 3 in two features on a coarser grid (the grid has 9² + NK points per step).
TEST(DensityNormalizer, BracketsTheGridMaximumAtLength3In2D) {
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    for (int k = 1; k <= 2; ++k) {
      const DensityHmm hmm = test::random_density_hmm(2, k, 2, 77 * seed + k);
      const Grid grid(hmm, 9);
      expect_brackets_grid(compute_density_normalizer(hmm, 3), grid, grid.maximum(hmm, 3),
                           "K=" + std::to_string(k) + " seed=" + std::to_string(seed));
    }
  }
}

// Well separated states (≥ 10 standard deviations): every length is exact, and the value is
// the grid's (the maximiser sits at component means, which the grid holds).
TEST(DensityNormalizer, ExactOnWellSeparatedModels) {
  for (int k = 1; k <= 2; ++k) {
    for (int d = 1; d <= 3; ++d) {
      for (std::uint64_t seed = 1; seed <= 3; ++seed) {
        const DensityHmm hmm = separated_model(3, k, d, 12.0, 31 * seed + 7 * k + d);
        const std::string label =
            "K=" + std::to_string(k) + " D=" + std::to_string(d) + " seed=" + std::to_string(seed);
        const std::vector<NormalizerBound> bounds = compute_density_normalizer(hmm, 20);
        ASSERT_EQ(bounds.size(), 20u);
        for (std::size_t t = 1; t <= 20; ++t) {
          EXPECT_TRUE(bounds[t - 1].exact) << label << " t=" << t;
          EXPECT_EQ(bounds[t - 1].log_lower, bounds[t - 1].log_upper) << label << " t=" << t;
        }
        if (d == 1) {
          const Grid grid(hmm, 31);
          const std::vector<double> grid_max = grid.maximum(hmm, 2);
          for (std::size_t t = 1; t <= 2; ++t) {
            EXPECT_NEAR(bounds[t - 1].log_lower, grid_max[t], 1e-9) << label << " t=" << t;
          }
        }
      }
    }
  }
}

// Moderately separated states (about 4 standard deviations): the first bound over the starting
// boxes is loose by nats; refinement closes the gap to below 1e-4 (exact for some lengths; the
// rest is the one-box-lookahead bound's slack that the node budget cannot search away).
TEST(DensityNormalizer, RefinementClosesTheGapOnModeratelySeparatedModels) {
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const DensityHmm hmm = separated_model(3, 2, 2, 4.0, 500 + seed);
    DensityNormalizerOptions unrefined;
    unrefined.max_rounds = 0;
    const std::vector<NormalizerBound> first = compute_density_normalizer(hmm, 10, unrefined);
    const std::vector<NormalizerBound> bounds = compute_density_normalizer(hmm, 10);
    double first_gap = 0.0;
    for (std::size_t t = 1; t <= 10; ++t) {
      const NormalizerBound& bound = bounds[t - 1];
      first_gap = std::max(first_gap, first[t - 1].log_upper - first[t - 1].log_lower);
      EXPECT_LT(bound.log_upper - bound.log_lower, 1e-4) << "seed=" << seed << " t=" << t;
      EXPECT_LE(bound.log_upper, first[t - 1].log_upper + 1e-12) << "seed=" << seed;
      EXPECT_GE(bound.log_lower, first[t - 1].log_lower - 1e-12) << "seed=" << seed;
    }
    EXPECT_TRUE(bounds[0].exact) << "seed=" << seed;
    EXPECT_GT(first_gap, 0.1) << "seed=" << seed;
  }
}

// Without refinement and search the bounds are certified but not exact, and still bracket the
// grid maximum.
TEST(DensityNormalizer, TinyBudgetGivesCertifiedBounds) {
  int inexact = 0;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    const DensityHmm hmm = separated_model(2, 2, 1, 3.0, 900 + seed);
    DensityNormalizerOptions options;
    options.max_rounds = 0;
    options.node_budget = 0;
    options.beam_width = 1;
    const std::vector<NormalizerBound> bounds = compute_density_normalizer(hmm, 3, options);
    const Grid grid(hmm, 61);
    expect_brackets_grid(bounds, grid, grid.maximum(hmm, 3), "seed=" + std::to_string(seed));
    for (const NormalizerBound& bound : bounds) {
      if (!bound.exact) {
        EXPECT_GT(bound.log_upper, bound.log_lower);
        ++inexact;
      }
    }
  }
  EXPECT_GT(inexact, 6);  // the inexact path really was taken
}

/// Σ_d log (2π σ²_d)^-1/2 + log w: the log peak of one component.
double log_peak(const GaussianMixture& b, int c) {
  double value = std::log(b.weights(c));
  for (Eigen::Index d = 0; d < b.variances.cols(); ++d) {
    value -= 0.5 * std::log(2.0 * M_PI * b.variances(c, d));
  }
  return value;
}

// N = 1: p(O) = Π_t b(o_t), so the maximum is t · log max b, with max b at the mean for K = 1
// and (to far below 1e-9) at the heavier peak of two components 20 standard deviations apart.
TEST(DensityNormalizer, SingleStateIsProductOfPeaks) {
  for (int k = 1; k <= 2; ++k) {
    GaussianMixture b{Eigen::VectorXd::Constant(k, 1.0 / k), Eigen::MatrixXd(k, 2),
                      Eigen::MatrixXd(k, 2)};
    b.means.row(0) << 0.5, -1.0;
    b.variances.row(0) << 0.3, 2.0;
    if (k == 2) {
      b.weights << 0.3, 0.7;
      b.means.row(1) << 20.0, 5.0;
      b.variances.row(1) << 0.8, 0.1;
    }
    const DensityHmm hmm(Eigen::VectorXd::Ones(1), Eigen::MatrixXd::Ones(1, 1), {b});
    double peak = log_peak(b, 0);
    if (k == 2) peak = std::max(peak, log_peak(b, 1));
    const std::vector<NormalizerBound> bounds = compute_density_normalizer(hmm, 30);
    for (std::size_t t = 1; t <= 30; ++t) {
      EXPECT_TRUE(bounds[t - 1].exact) << "K=" << k << " t=" << t;
      EXPECT_NEAR(bounds[t - 1].log_upper, static_cast<double>(t) * peak, 1e-12 * t)
          << "K=" << k << " t=" << t;
    }
  }
}

// A deterministic cycle 0 → 1 → 2 → 0 from state 0: p(O) = Π_t b_{(t-1) mod 3}(o_t), so the
// maximum is the sum of the peaks along the cycle, even though the states overlap.
TEST(DensityNormalizer, DeterministicChainIsSumOfPeaks) {
  Eigen::VectorXd pi(3);
  pi << 1.0, 0.0, 0.0;
  Eigen::MatrixXd A(3, 3);
  A << 0, 1, 0,  //
      0, 0, 1,   //
      1, 0, 0;
  std::vector<GaussianMixture> emissions;
  const double means[3] = {0.0, 0.5, -0.3};
  const double variances[3] = {1.0, 0.2, 3.0};
  for (int j = 0; j < 3; ++j) {
    GaussianMixture b{Eigen::VectorXd::Ones(1), Eigen::MatrixXd::Constant(1, 1, means[j]),
                      Eigen::MatrixXd::Constant(1, 1, variances[j])};
    emissions.push_back(b);
  }
  const DensityHmm hmm(pi, A, emissions);
  const std::vector<NormalizerBound> bounds = compute_density_normalizer(hmm, 25);
  double expected = 0.0;
  for (std::size_t t = 1; t <= 25; ++t) {
    expected += log_peak(emissions[(t - 1) % 3], 0);
    EXPECT_TRUE(bounds[t - 1].exact) << "t=" << t;
    EXPECT_NEAR(bounds[t - 1].log_upper, expected, 1e-12 * t) << "t=" << t;
  }
}

// Densities far from 1: variances of 1e-12 and 1e12 in one model, and 1e-300 (log densities of
// hundreds per feature): everything finite, no NaN, ordered, and consistent with the check.
TEST(DensityNormalizer, ExtremeVariancesStayFinite) {
  for (double tiny : {1e-12, 1e-300}) {
    for (int k = 1; k <= 2; ++k) {
      std::vector<std::vector<double>> means;
      std::vector<double> variances;
      for (int c = 0; c < 2 * k; ++c) {
        means.push_back({0.3 * c, -0.2 * c, 1.0});
        variances.push_back(c % 2 == 0 ? tiny : 1e12);
      }
      const DensityHmm hmm = model_with_means(means, 2, k, variances, 3 + k);
      const std::vector<NormalizerBound> bounds = compute_density_normalizer(hmm, 12);
      const std::string label = "tiny=" + std::to_string(tiny) + " K=" + std::to_string(k);
      ASSERT_EQ(bounds.size(), 12u);
      for (std::size_t t = 1; t <= 12; ++t) {
        EXPECT_TRUE(std::isfinite(bounds[t - 1].log_lower)) << label << " t=" << t;
        EXPECT_TRUE(std::isfinite(bounds[t - 1].log_upper)) << label << " t=" << t;
        EXPECT_LE(bounds[t - 1].log_lower, bounds[t - 1].log_upper) << label << " t=" << t;
        EXPECT_GT(bounds[t - 1].log_lower, 0.0) << label;  // densities far above 1
      }
      EXPECT_FALSE(check_density_normalizer(hmm, bounds).has_value()) << label;
    }
  }
}

// A forced alternation between a state of variance 1e-300 and one of 1e12 in three features:
// their densities differ by some e^1080, beyond the range of one double. The lower bound is the
// closed form (the sum of the peaks); the upper bound stays finite and certified, if loose (the
// wide state's surrogate entries are raised to 1e-300 of the narrow one's).
TEST(DensityNormalizer, DensitiesBeyondOneDoubleRangeStayCertified) {
  const DensityHmm hmm = test::alternating_extreme_hmm();
  const std::vector<NormalizerBound> bounds = compute_density_normalizer(hmm, 6);
  double expected = 0.0;
  for (std::size_t t = 1; t <= 6; ++t) {
    expected += log_peak(hmm.emissions()[(t - 1) % 2], 0);
    EXPECT_NEAR(bounds[t - 1].log_lower, expected, 1e-12 * std::abs(expected)) << "t=" << t;
    EXPECT_TRUE(std::isfinite(bounds[t - 1].log_upper)) << "t=" << t;
    EXPECT_GE(bounds[t - 1].log_upper, bounds[t - 1].log_lower) << "t=" << t;
  }
  EXPECT_TRUE(bounds[0].exact);
  EXPECT_FALSE(check_density_normalizer(hmm, bounds).has_value());
}

// The larger models of model loading: finite, ordered, accepted by the check.
TEST(DensityNormalizer, LargerModelsAreCertified) {
  for (std::uint64_t seed = 1; seed <= 2; ++seed) {
    const DensityHmm hmm = test::random_density_hmm(8, 2, 3, seed);
    const std::vector<NormalizerBound> bounds = compute_density_normalizer(hmm, 40);
    ASSERT_EQ(bounds.size(), 40u);
    for (const NormalizerBound& bound : bounds) {
      EXPECT_TRUE(std::isfinite(bound.log_lower));
      EXPECT_TRUE(std::isfinite(bound.log_upper));
      EXPECT_LE(bound.log_lower, bound.log_upper);
    }
    // The lower bound is a real sequence: sampled sequences, improved by nothing, stay below
    // the upper bound.
    for (const SampledFeatures& sampled : sample(hmm, 20, 40, seed)) {
      for (Eigen::Index t = 1; t <= 40; t += 13) {
        const double log_p = log_likelihood(hmm, sampled.observations.topRows(t));
        EXPECT_LE(log_p, bounds[static_cast<std::size_t>(t - 1)].log_upper);
      }
    }
    EXPECT_FALSE(check_density_normalizer(hmm, bounds).has_value());
  }
}

TEST(DensityNormalizer, ZeroLengthIsEmpty) {
  EXPECT_TRUE(compute_density_normalizer(test::random_density_hmm(2, 1, 1, 1), 0).empty());
  EXPECT_FALSE(check_density_normalizer(test::random_density_hmm(2, 1, 1, 1), {}).has_value());
}

// ---------------------------------------------------------------------------------------------
// check_density_normalizer

void expect_rejected(const DensityHmm& hmm, const std::vector<NormalizerBound>& bounds,
                     std::size_t entry, const std::string& words) {
  const std::optional<Error> error = check_density_normalizer(hmm, bounds);
  ASSERT_TRUE(error.has_value()) << words;
  EXPECT_EQ(error->id(), "augur.model.402");
  EXPECT_EQ(error->location(), "/normalizer/" + std::to_string(entry));
  EXPECT_NE(std::string(error->what()).find(words), std::string::npos) << error->what();
  EXPECT_NE(std::string(error->what()).find("t = " + std::to_string(entry + 1)), std::string::npos)
      << error->what();
}

TEST(CheckDensityNormalizer, AcceptsComputedBounds) {
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    const DensityHmm overlapping = test::random_density_hmm(3, 2, 2, seed);
    EXPECT_FALSE(
        check_density_normalizer(overlapping, compute_density_normalizer(overlapping, 15)));
    const DensityHmm separated = separated_model(3, 1, 2, 12.0, seed);
    EXPECT_FALSE(check_density_normalizer(separated, compute_density_normalizer(separated, 15)));
  }
}

TEST(CheckDensityNormalizer, RejectsAnUpperBoundBelowARealSequence) {
  const DensityHmm hmm = separated_model(3, 2, 2, 12.0, 4);
  std::vector<NormalizerBound> bounds = compute_density_normalizer(hmm, 10);
  bounds[6].log_upper = bounds[6].log_lower - 0.01;
  bounds[6].log_lower -= 1.0;
  bounds[6].exact = false;
  expect_rejected(hmm, bounds, 6, "is below the log density of a real sequence");
}

TEST(CheckDensityNormalizer, RejectsALowerBoundNoSequenceReaches) {
  const DensityHmm hmm = separated_model(3, 2, 2, 12.0, 5);
  std::vector<NormalizerBound> bounds = compute_density_normalizer(hmm, 10);
  bounds[0].log_lower += 1.0;
  bounds[0].log_upper += 2.0;
  bounds[0].exact = false;
  expect_rejected(hmm, bounds, 0, "is above what any sequence can reach");
  bounds = compute_density_normalizer(hmm, 10);
  bounds[9].log_lower += 50.0;
  bounds[9].log_upper += 50.0;
  expect_rejected(hmm, bounds, 9, "is above what any sequence can reach");
}

TEST(CheckDensityNormalizer, RejectsAnExactEntryWithDifferentBounds) {
  const DensityHmm hmm = separated_model(2, 1, 1, 12.0, 6);
  std::vector<NormalizerBound> bounds = compute_density_normalizer(hmm, 8);
  ASSERT_TRUE(bounds[3].exact);
  bounds[3].log_upper += 1e-6;
  expect_rejected(hmm, bounds, 3, "marked exact");
}

}  // namespace
}  // namespace augur
