// posterior_lanes_test.cpp: Baum-Welch's lane E-step (core/src/posterior_lanes.cpp) in every
// build this CPU can run (baseline, AVX2, AVX-512) against the scalar posteriors(), lane by lane
// (log P bit for bit, every count to 1e-12 relative, the builds bit for bit among themselves);
// and discrete Baum-Welch on the lane path against the scalar path on many random models
// (sparse and dense, N from 2 to 32, M up to 64, mixed lengths, weights, impossible sequences,
// lanes that leave the linear range), and its independence of the thread count.
#include "posterior_lanes.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "augur/core/algorithms.hpp"
#include "augur/core/baum_welch.hpp"
#include "augur/core/hmm.hpp"
#include "baum_welch_e_step.hpp"  // private (core/src)
#include "posteriors.hpp"         // private (core/src)
#include "test_support.hpp"

namespace augur {
namespace {

constexpr int kLanes = detail::kForwardLanes;
using test::kMinusInfinity;

using test::same_bits;

/// |actual - expected| <= 1e-12 |expected| (no absolute slack: the counts are sums of positive
/// terms, accurate relative to themselves however small).
::testing::AssertionResult agrees(double actual, double expected) {
  return test::near_relative(actual, expected, 1e-12, 0.0);
}

/// One sequence's unweighted counts, laid out as Baum-Welch's: B_numerator at [i*M + k].
struct SequenceCounts {
  double log_p = 0.0;
  std::vector<double> pi, A_numerator, A_denominator, B_numerator, B_denominator;
};

/// The counts of the scalar path: posteriors() and the sums of accumulate_sequence.
SequenceCounts scalar_counts(const Hmm& hmm, const Sequence& sequence) {
  const int n = hmm.num_states();
  const int m = hmm.num_symbols();
  SequenceCounts counts;
  counts.pi.assign(n, 0.0);
  counts.A_numerator.assign(static_cast<std::size_t>(n) * n, 0.0);
  counts.A_denominator.assign(n, 0.0);
  counts.B_numerator.assign(static_cast<std::size_t>(n) * m, 0.0);
  counts.B_denominator.assign(n, 0.0);
  detail::PosteriorWork work;
  std::vector<double> gamma;
  counts.log_p =
      detail::posteriors(*hmm.tables(), sequence, work, gamma, counts.A_numerator.data(), 1.0);
  if (counts.log_p == kMinusInfinity) return counts;
  for (std::size_t t = 0; t < sequence.size(); ++t) {
    for (int i = 0; i < n; ++i) {
      const double value = gamma[t * n + i];
      if (t == 0) counts.pi[i] += value;
      counts.B_numerator[i * m + sequence[t]] += value;
      counts.B_denominator[i] += value;
      if (t + 1 < sequence.size()) counts.A_denominator[i] += value;
    }
  }
  return counts;
}

/// Lane l's counts out of the kernel's layout (B_numerator is summed over the usable lanes: the
/// kernel ran with weight 1 on lane l only).
SequenceCounts lane_counts(const detail::LaneCounts& lanes, int l, int n, int m) {
  SequenceCounts counts;
  counts.log_p = lanes.log_p[l];
  for (int i = 0; i < n; ++i) {
    counts.pi.push_back(lanes.pi[i * kLanes + l]);
    counts.A_denominator.push_back(lanes.A_denominator[i * kLanes + l]);
    counts.B_denominator.push_back(lanes.B_denominator[i * kLanes + l]);
    for (int j = 0; j < n; ++j) {
      counts.A_numerator.push_back(lanes.A_numerator[(i * n + j) * kLanes + l]);
    }
    for (int k = 0; k < m; ++k) counts.B_numerator.push_back(lanes.B_numerator[k * n + i]);
  }
  return counts;
}

/// Every count of `actual` against `expected`, through `compare` (agrees or same_bits).
template <class Compare>
void expect_counts(const SequenceCounts& actual, const SequenceCounts& expected,
                   const Compare& compare, const std::string& where) {
  struct Array {
    const char* name;
    const std::vector<double>& got;
    const std::vector<double>& want;
  };
  const Array arrays[] = {{"pi", actual.pi, expected.pi},
                          {"A_numerator", actual.A_numerator, expected.A_numerator},
                          {"A_denominator", actual.A_denominator, expected.A_denominator},
                          {"B_numerator", actual.B_numerator, expected.B_numerator},
                          {"B_denominator", actual.B_denominator, expected.B_denominator}};
  for (const Array& array : arrays) {
    ASSERT_EQ(array.got.size(), array.want.size()) << where << " " << array.name;
    for (std::size_t k = 0; k < array.got.size(); ++k) {
      EXPECT_TRUE(compare(array.got[k], array.want[k]))
          << where << " " << array.name << "[" << k << "]: " << array.got[k] << " vs "
          << array.want[k];
    }
  }
}

struct Tally {
  int compared = 0;
  int flagged = 0;
  int impossible = 0;
};

// Runs every build over `sequences` in blocks of up to kLanes (in the order given, so lanes of
// one block have unrelated lengths; the last block partly used) and checks each unflagged lane
// against the scalar path, and every build against the first bit for bit.
Tally check_posterior_builds(const Hmm& hmm, const std::vector<Sequence>& sequences) {
  Tally tally;
  const int n = hmm.num_states();
  const int m = hmm.num_symbols();
  for (std::size_t start = 0; start < sequences.size(); start += kLanes) {
    const int used = static_cast<int>(std::min<std::size_t>(kLanes, sequences.size() - start));
    detail::SymbolSpan lanes[kLanes];
    for (int l = 0; l < used; ++l) {
      lanes[l] = {sequences[start + l].data(), sequences[start + l].size()};
    }
    std::vector<SequenceCounts> first;
    std::vector<bool> first_flags;
    for (const auto& [build, kernel] : detail::runnable_builds(detail::posterior_lanes_build)) {
      detail::LaneWork work;
      detail::LaneCounts counts;
      for (int l = 0; l < used; ++l) {
        double weights[kLanes] = {};
        weights[l] = 1.0;  // lane l's symbol counts alone
        kernel(*hmm.tables(), lanes, used, weights, work, counts);
        const Sequence& sequence = sequences[start + l];
        const std::string where = std::string(build) + ", sequence " + std::to_string(start + l) +
                                  " of length " + std::to_string(sequence.size());
        const SequenceCounts got = lane_counts(counts, l, n, m);
        if (first.size() < static_cast<std::size_t>(used)) {
          first.push_back(got);
          first_flags.push_back(counts.out_of_range[l]);
          if (counts.out_of_range[l]) {
            ++tally.flagged;
            continue;
          }
          ++tally.compared;
          const SequenceCounts expected = scalar_counts(hmm, sequence);
          EXPECT_TRUE(same_bits(got.log_p, expected.log_p))
              << where << ": " << got.log_p << " vs " << expected.log_p;
          if (expected.log_p == kMinusInfinity) {
            ++tally.impossible;
            continue;
          }
          expect_counts(got, expected, agrees, where);
        } else {
          EXPECT_EQ(counts.out_of_range[l], first_flags[l]) << where;
          if (counts.out_of_range[l]) continue;
          EXPECT_TRUE(same_bits(got.log_p, first[l].log_p)) << where;
          if (got.log_p != kMinusInfinity) expect_counts(got, first[l], same_bits, where);
        }
      }
    }
  }
  return tally;
}

TEST(PosteriorLanes, EveryBuildMatchesTheScalarPathOnSparseModels) {
  std::mt19937_64 rng(21);
  int impossible = 0;
  for (int model = 0; model < 5; ++model) {
    const int n = 2 + 3 * model;  // 2, 5, 8, 11, 14
    const Hmm hmm = test::random_sparse_hmm(n, 3 + 4 * model, rng, 0.3);
    const Tally tally = check_posterior_builds(hmm, test::lane_test_sequences(hmm, rng, 37));
    EXPECT_EQ(tally.flagged, 0) << "model " << model;
    EXPECT_EQ(tally.compared, 37) << "model " << model;
    impossible += tally.impossible;
  }
  EXPECT_GE(impossible, 3);  // uniform sequences that reach the structural zeros
}

TEST(PosteriorLanes, EveryBuildMatchesTheScalarPathOnDenseModels) {
  std::mt19937_64 rng(22);
  const int sizes[][2] = {{1, 3}, {3, 2}, {8, 16}, {13, 64}, {32, 64}};
  for (const auto& [n, m] : sizes) {
    const Hmm hmm = test::random_sparse_hmm(n, m, rng, 0.0);
    const Tally tally = check_posterior_builds(hmm, test::lane_test_sequences(hmm, rng, 40, 60));
    EXPECT_EQ(tally.flagged, 0) << n << " states";
    EXPECT_EQ(tally.compared, 40) << n << " states";
    EXPECT_EQ(tally.impossible, 0) << n << " states";
  }
}

// Symbols of probability about 1e-200 make scales far below ScaleAccumulator::kFlushBelow, so
// each lane closes its log-scale product early, while α̂ stays in the linear range.
TEST(PosteriorLanes, RareSymbolsKeepTheScalarLogLikelihoodAndCounts) {
  const Hmm hmm = test::rare_symbol_hmm();
  std::mt19937_64 rng(23);
  const Tally tally = check_posterior_builds(hmm, test::lane_test_sequences(hmm, rng, 48));
  EXPECT_EQ(tally.flagged, 0);
  EXPECT_EQ(tally.compared, 48);
}

// A state whose probability falls to about 1e-296: many lanes leave the range and must be
// flagged; the others still match the scalar path. One tiny transition alone flags none.
TEST(PosteriorLanes, LanesThatLeaveTheLinearRangeAreFlagged) {
  const Hmm hmm = test::hmm_leaving_the_linear_range();
  std::mt19937_64 rng(24);
  const Tally tally = check_posterior_builds(hmm, test::lane_test_sequences(hmm, rng, 80));
  EXPECT_GE(tally.flagged, 5);
  EXPECT_GT(tally.compared, 5);
}

TEST(PosteriorLanes, ATinyTransitionFlagsNoLane) {
  const Hmm hmm = test::hmm_with_a_tiny_transition();
  std::mt19937_64 rng(26);
  const Tally tally = check_posterior_builds(hmm, test::lane_test_sequences(hmm, rng, 80));
  EXPECT_EQ(tally.flagged, 0);
  EXPECT_EQ(tally.compared, 80);
}

// π_j b_j(O_1) falls below the linear range for O_1 = 0 (1e-200 · 1e-100), not for O_1 = 1: the
// lanes that start with 0 are flagged, the others are not.
Hmm model_with_an_unsafe_first_step() {
  Eigen::VectorXd pi(2);
  pi << 1e-200, 1.0;
  Eigen::MatrixXd A(2, 2);
  A << 0.7, 0.3, 0.4, 0.6;
  Eigen::MatrixXd B(2, 2);
  B << 1e-100, 1.0, 0.5, 0.5;
  return Hmm(pi, A, B);
}

TEST(PosteriorLanes, AnUnsafeFirstStepFlagsTheLanesStartingWithIt) {
  const Hmm hmm = model_with_an_unsafe_first_step();
  ASSERT_FALSE(hmm.tables()->first_step_linear[0]);
  ASSERT_TRUE(hmm.tables()->first_step_linear[1]);
  std::mt19937_64 rng(25);
  const std::vector<Sequence> sequences = test::lane_test_sequences(hmm, rng, 20);
  int starting_with_zero = 0;
  for (const Sequence& sequence : sequences) {
    if (!sequence.empty() && sequence[0] == 0) ++starting_with_zero;
  }
  ASSERT_GT(starting_with_zero, 0);
  ASSERT_LT(starting_with_zero, 19);
  const Tally tally = check_posterior_builds(hmm, sequences);
  EXPECT_EQ(tally.flagged, starting_with_zero);
}

// Baum-Welch on both paths: the log-likelihoods, parameters and skipped sequences agree.
void expect_paths_agree(const Hmm& initial, const std::vector<Sequence>& data,
                        BaumWelchOptions options, const std::string& where) {
  options.tolerance = 0.0;
  const BaumWelchResult lanes =
      detail::baum_welch_using(detail::EStepKernel::lanes, initial, data, options);
  const BaumWelchResult scalar =
      detail::baum_welch_using(detail::EStepKernel::scalar, initial, data, options);
  EXPECT_EQ(lanes.iterations, scalar.iterations) << where;
  EXPECT_EQ(lanes.skipped_sequences, scalar.skipped_sequences) << where;
  ASSERT_EQ(lanes.loglik_history.size(), scalar.loglik_history.size()) << where;
  for (std::size_t k = 0; k < lanes.loglik_history.size(); ++k) {
    EXPECT_TRUE(agrees(lanes.loglik_history[k], scalar.loglik_history[k])) << where << " L_" << k;
  }
  const int n = initial.num_states();
  for (int i = 0; i < n; ++i) {
    EXPECT_TRUE(agrees(lanes.model.pi()(i), scalar.model.pi()(i))) << where << " pi " << i;
    for (int j = 0; j < n; ++j) {
      EXPECT_TRUE(agrees(lanes.model.A()(i, j), scalar.model.A()(i, j)))
          << where << " A " << i << "," << j;
    }
    for (int k = 0; k < initial.num_symbols(); ++k) {
      EXPECT_TRUE(agrees(lanes.model.B()(i, k), scalar.model.B()(i, k)))
          << where << " B " << i << "," << k;
    }
  }
}

TEST(PosteriorLanesBaumWelch, AgreesWithTheScalarPathOnRandomModels) {
  std::mt19937_64 rng(31);
  const int sizes[][2] = {{2, 2},  {2, 5},  {3, 4},   {4, 16},  {5, 9},
                          {8, 16}, {11, 3}, {16, 32}, {23, 64}, {32, 64}};
  for (const auto& [n, m] : sizes) {
    for (const double zeros : {0.0, 0.35}) {
      const Hmm truth = test::random_sparse_hmm(n, m, rng, zeros);
      const Hmm initial = test::random_sparse_hmm(n, m, rng, zeros);
      const std::vector<Sequence> data = test::lane_test_sequences(truth, rng, 45, 50);
      BaumWelchOptions options;
      options.max_iterations = 6;
      options.pseudocount = zeros > 0.0 ? 0.0 : 0.01;
      expect_paths_agree(
          initial, data, options,
          std::to_string(n) + "x" + std::to_string(m) + " zeros " + std::to_string(zeros));
    }
  }
}

TEST(PosteriorLanesBaumWelch, WeightsAndImpossibleSequencesAgreeWithTheScalarPath) {
  std::mt19937_64 rng(32);
  const Hmm initial = test::random_sparse_hmm(6, 8, rng, 0.6);
  const std::vector<Sequence> data = test::lane_test_sequences(initial, rng, 70, 40);
  BaumWelchOptions options;
  options.max_iterations = 5;
  options.weights.resize(data.size());
  int impossible = 0;
  for (std::size_t s = 0; s < data.size(); ++s) {
    options.weights[s] = s % 7 == 3 ? 0.0 : 0.25 + static_cast<double>(rng() % 1000) / 250.0;
    if (options.weights[s] > 0.0 && log_likelihood(initial, data[s]) == kMinusInfinity) {
      ++impossible;
    }
  }
  EXPECT_GE(impossible, 5);
  expect_paths_agree(initial, data, options, "weighted");
}

TEST(PosteriorLanesBaumWelch, FlaggedLanesAgreeWithTheScalarPath) {
  std::mt19937_64 rng(33);
  const Hmm leaving = test::hmm_leaving_the_linear_range();
  expect_paths_agree(leaving, test::lane_test_sequences(leaving, rng, 60, 80), BaumWelchOptions{},
                     "leaving the range");
  const Hmm unsafe = model_with_an_unsafe_first_step();
  expect_paths_agree(unsafe, test::lane_test_sequences(unsafe, rng, 40, 30), BaumWelchOptions{},
                     "unsafe first step");
}

// The lane path's result does not depend on the number of threads, bit for bit.
TEST(PosteriorLanesBaumWelch, ThreadCountDoesNotChangeResult) {
  std::mt19937_64 rng(34);
  const Hmm initial = test::random_sparse_hmm(7, 10, rng, 0.2);
  const std::vector<Sequence> data = test::lane_test_sequences(initial, rng, 230, 70);  // 8 chunks
  BaumWelchOptions options;
  options.max_iterations = 4;
  options.pseudocount = 0.01;
  const BaumWelchResult one = baum_welch(initial, data, options);
  for (int threads : {2, 3, 8}) {
    options.threads = threads;
    const BaumWelchResult many = baum_welch(initial, data, options);
    EXPECT_EQ(one.model.pi(), many.model.pi()) << threads << " threads";
    EXPECT_EQ(one.model.A(), many.model.A()) << threads << " threads";
    EXPECT_EQ(one.model.B(), many.model.B()) << threads << " threads";
    EXPECT_EQ(one.loglik_history, many.loglik_history) << threads << " threads";
    EXPECT_EQ(one.skipped_sequences, many.skipped_sequences) << threads << " threads";
  }
}

}  // namespace
}  // namespace augur
