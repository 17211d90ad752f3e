// forward_lanes_test.cpp: the discrete lane kernel (core/src/forward_lanes.cpp) in every build
// this CPU can run (baseline, AVX2, AVX-512) against the scalar filter, bit for bit: lanes of
// every length from 0 up, impossible sequences, scales small enough to close the log-scale
// product early, and models whose forward vector leaves the linear range (those lanes must be
// flagged, and only those may differ).
#include "forward_lanes.hpp"  // private (core/src)

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "augur/core/algorithms.hpp"
#include "augur/core/baum_welch.hpp"
#include "augur/core/hmm.hpp"
#include "test_support.hpp"

namespace augur {
namespace {

using test::same_bits;

struct LaneCounts {
  int compared = 0;
  int flagged = 0;
  int impossible = 0;
};

// Runs every build over `sequences` in blocks of up to kForwardLanes (the last one partly used)
// and checks each unflagged lane against log_likelihood(), and every build against the first.
LaneCounts check_forward_builds(const Hmm& hmm, const std::vector<Sequence>& sequences) {
  LaneCounts counts;
  constexpr int kLanes = detail::kForwardLanes;
  for (std::size_t start = 0; start < sequences.size(); start += kLanes) {
    const int used = static_cast<int>(std::min<std::size_t>(kLanes, sequences.size() - start));
    detail::SymbolSpan lanes[kLanes];
    for (int l = 0; l < used; ++l) {
      lanes[l] = {sequences[start + l].data(), sequences[start + l].size()};
    }
    std::vector<double> first_results;
    std::vector<bool> first_flags;
    for (const auto& [build, kernel] : detail::runnable_builds(detail::forward_lanes_build)) {
      double results[kLanes];
      bool flagged[kLanes];
      kernel(*hmm.tables(), lanes, used, results, flagged);
      for (int l = 0; l < used; ++l) {
        const Sequence& sequence = sequences[start + l];
        if (first_results.size() < static_cast<std::size_t>(used)) {
          first_results.push_back(results[l]);
          first_flags.push_back(flagged[l]);
          if (flagged[l]) {
            ++counts.flagged;
            continue;
          }
          ++counts.compared;
          const double expected = log_likelihood(hmm, sequence);
          if (expected == -INFINITY) ++counts.impossible;
          EXPECT_TRUE(same_bits(results[l], expected))
              << build << ", sequence " << start + l << " of length " << sequence.size() << ": "
              << results[l] << " vs " << expected;
        } else {
          EXPECT_EQ(flagged[l], first_flags[l]) << build << ", sequence " << start + l;
          if (!flagged[l]) {
            EXPECT_TRUE(same_bits(results[l], first_results[l]))
                << build << ", sequence " << start + l;
          }
        }
      }
    }
  }
  return counts;
}

TEST(ForwardLanes, EveryBuildMatchesTheFilterOnSparseModels) {
  std::mt19937_64 rng(11);
  for (int model = 0; model < 4; ++model) {
    const Hmm hmm = test::random_sparse_hmm(3 + 2 * model, 4 + model, rng, 0.25);
    const LaneCounts counts = check_forward_builds(hmm, test::lane_test_sequences(hmm, rng, 53));
    EXPECT_EQ(counts.flagged, 0) << "model " << model;
    EXPECT_GT(counts.compared, 50);
  }
}

TEST(ForwardLanes, EveryBuildMatchesTheFilterOnDenseModels) {
  const Hmm hmm = random_hmm(8, 16, 5);
  std::mt19937_64 rng(12);
  const LaneCounts counts = check_forward_builds(hmm, test::lane_test_sequences(hmm, rng, 70));
  EXPECT_EQ(counts.flagged, 0);
  EXPECT_EQ(counts.compared, 70);
}

// Every N from 1 to 18: the builds have a kernel of their own for each N up to 16 (and the
// general one above), dense and sparse, over as many symbols as states and a few more.
TEST(ForwardLanes, EveryBuildMatchesTheFilterForEveryStateCount) {
  std::mt19937_64 rng(16);
  for (int n = 1; n <= 18; ++n) {
    for (const double zero_fraction : {0.0, 0.3}) {
      const Hmm hmm = test::random_sparse_hmm(n, n + 3, rng, zero_fraction);
      const LaneCounts counts = check_forward_builds(hmm, test::lane_test_sequences(hmm, rng, 37));
      EXPECT_EQ(counts.flagged, 0) << "N = " << n;
      EXPECT_GT(counts.compared, 30) << "N = " << n;
    }
  }
}

// Symbols of probability about 1e-200 in every state make scales far below
// ScaleAccumulator::kFlushBelow (1e-150), so each lane closes its product early, at steps of its
// own, while α̂ (the ratios between states) stays in the linear range.
TEST(ForwardLanes, RareSymbolsCloseTheProductAtTheSameStepsAsTheFilter) {
  const Hmm hmm = test::rare_symbol_hmm();
  std::mt19937_64 rng(13);
  const LaneCounts counts = check_forward_builds(hmm, test::lane_test_sequences(hmm, rng, 64));
  EXPECT_EQ(counts.flagged, 0);
  EXPECT_EQ(counts.compared, 64);
  // The check can fail: a product that is not closed underflows, and log P is then wrong.
  const Sequence rare(60, 2);
  EXPECT_LT(log_likelihood(hmm, rare), -20000.0);
}

// A state whose probability falls to about 1e-296: many lanes leave the range and must be flagged
// (the caller rescores them); the others still match the filter.
// One transition of 1e-250 no longer takes any lane out of the linear range (per-state floors).
TEST(ForwardLanes, ATinyTransitionFlagsNoLane) {
  const Hmm hmm = test::hmm_with_a_tiny_transition();
  std::mt19937_64 rng(15);
  const LaneCounts counts = check_forward_builds(hmm, test::lane_test_sequences(hmm, rng, 120));
  EXPECT_EQ(counts.flagged, 0);
  EXPECT_EQ(counts.compared, 120);
}

TEST(ForwardLanes, LanesThatLeaveTheLinearRangeAreFlagged) {
  const Hmm hmm = test::hmm_leaving_the_linear_range();
  std::mt19937_64 rng(14);
  const std::vector<Sequence> sequences = test::lane_test_sequences(hmm, rng, 120);
  const LaneCounts counts = check_forward_builds(hmm, sequences);
  EXPECT_GE(counts.flagged, 5);
  EXPECT_GT(counts.compared, 0);
  // Whatever the lanes flag, batch scoring as a whole still has the filter's bits.
  const std::vector<double> batch = log_likelihoods(hmm, sequences);
  for (std::size_t s = 0; s < sequences.size(); ++s) {
    EXPECT_TRUE(same_bits(batch[s], log_likelihood(hmm, sequences[s]))) << "sequence " << s;
  }
}

}  // namespace
}  // namespace augur
