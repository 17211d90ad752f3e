// density_lanes_test.cpp: bit-identity of the density forward step: DensityForwardFilter against
// its frozen earlier version (density_filter_reference.hpp; for K > 1 its mixture step), and
// batch scoring (the lane kernel,
// core/src/density_lanes.cpp) against the filter, on random models and sequences of every
// length, with outliers that force log-space steps and observations that make a sequence
// impossible.
#include "density_lanes.hpp"  // private (core/src): kDensityLanes, kDensityTailLanes

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "augur/core/density_algorithms.hpp"
#include "augur/core/density_hmm.hpp"
#include "density_filter_reference.hpp"
#include "density_test_support.hpp"
#include "test_support.hpp"
#include "vector_exp.hpp"  // private (core/src): the step's exponential

namespace augur {
namespace {

using test::same_bits;

std::string bits(double x) {
  char text[64];
  std::snprintf(text, sizeof text, "%.17g", x);
  return text;
}

// A random model whose π, A and mixture weights have about `zero_share` of their entries set to
// 0 (every row keeping a positive one): states a path cannot enter, components that never fire.
DensityHmm sparse_density_hmm(int n, int k, int d, std::uint64_t seed, double zero_share) {
  const DensityHmm dense = test::random_density_hmm(n, k, d, seed);
  std::mt19937_64 rng(seed ^ 0x5eedu);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  auto thin = [&](auto row) {
    for (Eigen::Index i = 0; i < row.size(); ++i) {
      if (uniform(rng) < zero_share) row(i) = 0.0;
    }
    if (row.sum() == 0.0) row(static_cast<Eigen::Index>(rng() % row.size())) = 1.0;
    row /= row.sum();
  };
  Eigen::VectorXd pi = dense.pi();
  Eigen::MatrixXd A = dense.A();
  std::vector<GaussianMixture> emissions = dense.emissions();
  thin(pi.array());
  for (Eigen::Index i = 0; i < n; ++i) thin(A.row(i).array());
  for (GaussianMixture& mixture : emissions) thin(mixture.weights.array());
  return DensityHmm(pi, A, emissions);
}

// Sequences sampled from the model, of lengths drawn from [0, max_length], with about
// `outlier_share` of the observations moved 8 to 60 units away in every feature (densities
// e^-30 to e^-10000 apart: some steps linear, some in log space, some back) and, in 2% of the
// sequences, one observation moved 1e200 away (every density 0: an impossible sequence).
std::vector<FeatureSequence> random_sequences(const DensityHmm& hmm, int count, int max_length,
                                              std::uint64_t seed, double outlier_share) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::vector<FeatureSequence> sequences;
  for (int s = 0; s < count; ++s) {
    const int length = static_cast<int>(rng() % static_cast<std::uint64_t>(max_length + 1));
    FeatureSequence x = length == 0 ? FeatureSequence(0, hmm.num_dimensions())
                                    : sample(hmm, 1, length, rng())[0].observations;
    for (Eigen::Index t = 0; t < x.rows(); ++t) {
      if (uniform(rng) < outlier_share) {
        x.row(t).array() += (uniform(rng) < 0.5 ? -1.0 : 1.0) * (8.0 + 52.0 * uniform(rng));
      }
    }
    if (length > 0 && uniform(rng) < 0.02) x(static_cast<Eigen::Index>(rng() % length), 0) = 1e200;
    sequences.push_back(std::move(x));
  }
  return sequences;
}

// The filter after every observation: log p, α̂ and impossible() have the frozen step's bits.
::testing::AssertionResult filter_matches_reference(const DensityHmm& hmm,
                                                    const FeatureSequence& x) {
  DensityForwardFilter filter(hmm);
  test::ReferenceDensityFilter reference(hmm);
  for (Eigen::Index t = 0; t < x.rows(); ++t) {
    filter.add(x.row(t).data());
    reference.add(x.row(t).data());
    if (!same_bits(filter.log_likelihood(), reference.log_likelihood()) ||
        filter.impossible() != reference.impossible()) {
      return ::testing::AssertionFailure()
             << "step " << t << ": log p " << bits(filter.log_likelihood()) << " vs "
             << bits(reference.log_likelihood());
    }
    for (int j = 0; j < hmm.num_states(); ++j) {
      if (!same_bits(filter.state_probabilities()(j), reference.state_probabilities()(j))) {
        return ::testing::AssertionFailure()
               << "step " << t << ", state " << j << ": " << bits(filter.state_probabilities()(j))
               << " vs " << bits(reference.state_probabilities()(j));
      }
    }
  }
  return ::testing::AssertionSuccess();
}

// log p of a sequence by the online filter, one observation at a time.
double online(const DensityHmm& hmm, const FeatureSequence& x) {
  DensityForwardFilter filter(hmm);
  for (Eigen::Index t = 0; t < x.rows(); ++t) filter.add(x.row(t).data());
  return filter.log_likelihood();
}

// Batch scores on 1 and 3 threads against the filter run on each sequence alone, bit for bit;
// counts the results that were -inf and the sequences that needed a log-space step.
void expect_batch_matches_filter(const DensityHmm& hmm, const std::vector<FeatureSequence>& xs,
                                 const std::string& label, int* impossible = nullptr,
                                 int* log_space = nullptr) {
  const std::vector<double> one = log_likelihoods(hmm, xs, 1);
  const std::vector<double> three = log_likelihoods(hmm, xs, 3);
  ASSERT_EQ(one.size(), xs.size());
  for (std::size_t s = 0; s < xs.size(); ++s) {
    const double expected = online(hmm, xs[s]);
    EXPECT_TRUE(same_bits(one[s], expected))
        << label << ", sequence " << s << " (length " << xs[s].rows() << "): batch " << bits(one[s])
        << ", filter " << bits(expected);
    EXPECT_TRUE(same_bits(three[s], expected)) << label << ", sequence " << s << " on 3 threads";
    EXPECT_TRUE(same_bits(log_likelihood(hmm, xs[s]), expected)) << label << ", sequence " << s;
    if (impossible != nullptr && expected == -INFINITY) ++*impossible;
    if (log_space != nullptr) {
      test::ReferenceDensityFilter reference(hmm);
      for (Eigen::Index t = 0; t < xs[s].rows(); ++t) reference.add(xs[s].row(t).data());
      if (reference.log_steps() > 0) ++*log_space;
    }
  }
}

// The interleaved exponential of the step and the lanes against the block one, bit for bit, on
// the whole domain: 0, -0, tiny, normal and subnormal results, below the flush, -inf.
TEST(DensityNumerics, InterleavedExpHasTheBitsOfTheBlockExp) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> uniform(-760.0, 0.0);
  std::vector<double> in(32 * 1000);
  for (std::size_t i = 0; i < in.size(); ++i) {
    in[i] = i % 7 == 0 ? -std::ldexp(1.0, -static_cast<int>(rng() % 1074)) : uniform(rng);
  }
  const double special[] = {0.0, -0.0, -INFINITY, -745.13, -708.4, -1e-300, -746.0, -800.0};
  std::copy(std::begin(special), std::end(special), in.begin());
  std::vector<double> one(in.size()), two(in.size()), eight(in.size());
  for (std::size_t i = 0; i < in.size(); i += 4) detail::exp_nonpositive(&in[i], &one[i]);
  for (std::size_t i = 0; i < in.size(); i += 8) {
    detail::exp_nonpositive_blocks<2>(&in[i], &two[i]);
  }
  for (std::size_t i = 0; i < in.size(); i += 32) {
    detail::exp_nonpositive_blocks<8>(&in[i], &eight[i]);
  }
  for (std::size_t i = 0; i < in.size(); ++i) {
    ASSERT_TRUE(same_bits(two[i], one[i])) << "exp(" << bits(in[i]) << ")";
    ASSERT_TRUE(same_bits(eight[i], one[i])) << "exp(" << bits(in[i]) << ")";
  }
}

TEST(DensityFilter, StepsHaveTheBitsOfTheFrozenStep) {
  // N = 1..20 covers every register layout of the step (4, 8, 12 and 16 padded states) and the
  // general one; K = 1..4 (K > 1: the mixture step), D = 1..5.
  int sequences = 0;
  for (int n = 1; n <= 20; ++n) {
    for (int k = 1; k <= 4; ++k) {
      const std::uint64_t seed = static_cast<std::uint64_t>(100 * n + k);
      const int d = 1 + static_cast<int>(seed % 5);
      const DensityHmm hmm = (n + k) % 3 == 0 ? sparse_density_hmm(n, k, d, seed, 0.3)
                                              : test::random_density_hmm(n, k, d, seed);
      for (const FeatureSequence& x : random_sequences(hmm, 12, 120, seed + 7, 0.03)) {
        EXPECT_TRUE(filter_matches_reference(hmm, x)) << "N=" << n << " K=" << k << " D=" << d;
        ++sequences;
      }
    }
  }
  EXPECT_EQ(sequences, 960);
}

TEST(DensityFilter, ExtremeModelsHaveTheBitsOfTheFrozenStep) {
  const DensityHmm extreme = test::alternating_extreme_hmm();
  for (const FeatureSequence& x : random_sequences(extreme, 30, 60, 3, 0.1)) {
    EXPECT_TRUE(filter_matches_reference(extreme, x));
  }
  EXPECT_TRUE(filter_matches_reference(extreme, FeatureSequence::Zero(50, 3)));
}

TEST(DensityLanes, BatchHasTheFilterBitsOnRandomModelsAndLengths) {
  // 4,800 sequences of lengths 0..200 over 96 models: N = 1..16, K = 1..4, D = 1..5.
  int impossible = 0;
  int log_space = 0;
  int count = 0;
  for (int n = 1; n <= 16; n += (n < 4 ? 1 : 3)) {
    for (int k = 1; k <= 4; ++k) {
      for (int variant = 0; variant < 3; ++variant) {
        const std::uint64_t seed = static_cast<std::uint64_t>(1000 * n + 10 * k + variant);
        const int d = 1 + static_cast<int>((seed / 10 + variant) % 5);
        const DensityHmm hmm = variant == 1 ? sparse_density_hmm(n, k, d, seed, 0.3)
                                            : test::random_density_hmm(n, k, d, seed);
        const std::vector<FeatureSequence> xs =
            random_sequences(hmm, 50, 200, seed + 11, variant == 2 ? 0.02 : 0.002);
        expect_batch_matches_filter(
            hmm, xs,
            "N=" + std::to_string(n) + " K=" + std::to_string(k) + " D=" + std::to_string(d),
            &impossible, &log_space);
        count += static_cast<int>(xs.size());
      }
    }
  }
  EXPECT_EQ(count, 4800);
  // The mix exercised every way out of a lane.
  EXPECT_GT(impossible, 20);
  EXPECT_GT(log_space, 200);
  std::printf("%d impossible, %d with a log-space step\n", impossible, log_space);
}

// Mixtures whose components are e^700 and more apart, by weight (1 beside 1e-305), by spread
// (variance 1e-300 beside 1) or by place (means 150 apart: one component underflows while another
// carries the state), with structural zeros in A: the filter has the frozen mixture step's bits
// after every observation, and batches of mixed lengths have the filter's.
TEST(DensityLanes, ExtremeMixturesHaveTheFilterBits) {
  int log_space = 0;
  for (int n : {2, 7, 8, 18}) {
    for (int k : {2, 3, 4}) {
      for (int kind = 1; kind <= 3; ++kind) {
        const auto seed = static_cast<std::uint64_t>(500 * n + 50 * k + kind);
        const DensityHmm base = sparse_density_hmm(n, k, 1 + kind, seed, 0.3);
        std::vector<GaussianMixture> emissions = base.emissions();
        for (GaussianMixture& mixture : emissions) {
          for (int c = 1; c < k; c += 2) {
            if (kind == 1) mixture.weights(c) = 1e-305;
            if (kind == 2) mixture.variances.row(c).setConstant(1e-300);
          }
          if (kind == 3) {
            for (int c = 0; c < k; ++c) mixture.means.row(c).array() += 150.0 * (c % 3);
          }
          mixture.weights /= mixture.weights.sum();
        }
        const DensityHmm hmm(base.pi(), base.A(), emissions);
        const std::vector<FeatureSequence> xs = random_sequences(hmm, 40, 150, seed + 1, 0.02);
        const std::string label =
            "N=" + std::to_string(n) + " K=" + std::to_string(k) + " kind " + std::to_string(kind);
        expect_batch_matches_filter(hmm, xs, label, nullptr, &log_space);
        for (std::size_t s = 0; s < 10; ++s) {
          EXPECT_TRUE(filter_matches_reference(hmm, xs[s])) << label << ", sequence " << s;
        }
      }
    }
  }
  EXPECT_GT(log_space, 100);
}

// States e^1080 apart: every sequence longer than one step leaves the lanes for the filter.
TEST(DensityLanes, LogSpaceLanesFinishWithTheFilterBits) {
  const DensityHmm extreme = test::alternating_extreme_hmm();
  std::vector<FeatureSequence> xs = random_sequences(extreme, 100, 40, 5, 0.05);
  for (int length : {0, 1, 2, 3, 17}) xs.push_back(FeatureSequence::Zero(length, 3));
  expect_batch_matches_filter(extreme, xs, "alternating extreme");
  // A model with ordinary and extreme states side by side: some lanes stay linear, some leave.
  Eigen::VectorXd pi = Eigen::VectorXd::Constant(3, 1.0 / 3.0);
  Eigen::MatrixXd A = Eigen::MatrixXd::Constant(3, 3, 1.0 / 3.0);
  std::vector<GaussianMixture> emissions;
  for (double variance : {1.0, 1e-4, 4.0}) {
    emissions.push_back(GaussianMixture{Eigen::VectorXd::Ones(1), Eigen::MatrixXd::Zero(1, 2),
                                        Eigen::MatrixXd::Constant(1, 2, variance)});
  }
  const DensityHmm mixed(pi, A, emissions);
  int log_space = 0;
  expect_batch_matches_filter(mixed, random_sequences(mixed, 400, 120, 9, 0.01), "mixed", nullptr,
                              &log_space);
  EXPECT_GT(log_space, 50);
}

// a_min = 1e-279 puts the linear step's floor test α̂_min · a_min · b̃_min >= 1e-280 at
// α̂_min · b̃_min >= 0.1 (and π_min = 1e-279 puts the first step's at b̃_min >= 0.1): with
// log-densities 20·o apart (o in [-1, 3]) the steps fall on both sides of it, the linear ones
// near it. A lane that stepped linearly where the filter steps in log space would give other
// bits: the log p here stay small, so one ulp of a step shows.
TEST(DensityLanes, StepsAtTheLinearFloorMatchTheFilter) {
  std::vector<GaussianMixture> emissions;
  for (double mean : {-1.0, 1.0}) {
    emissions.push_back(GaussianMixture{Eigen::VectorXd::Ones(1),
                                        Eigen::MatrixXd::Constant(1, 1, mean),
                                        Eigen::MatrixXd::Constant(1, 1, 0.1)});
  }
  for (bool tiny_pi : {false, true}) {
    Eigen::VectorXd pi(2);
    Eigen::MatrixXd A(2, 2);
    if (tiny_pi) {
      pi << 1.0, 1e-279;
      A << 0.6, 0.4,  //
          0.5, 0.5;
    } else {
      pi << 0.5, 0.5;
      A << 1.0, 1e-279,  //
          0.5, 0.5;
    }
    const DensityHmm hmm(pi, A, emissions);
    std::mt19937_64 rng(17);
    std::uniform_real_distribution<double> uniform(-1.0, 3.0);
    std::vector<FeatureSequence> xs;
    for (int s = 0; s < 400; ++s) {
      FeatureSequence x(1 + s % 30, 1);
      for (Eigen::Index t = 0; t < x.rows(); ++t) x(t, 0) = uniform(rng);
      xs.push_back(x);
    }
    int log_space = 0;
    expect_batch_matches_filter(hmm, xs, tiny_pi ? "floor, tiny pi" : "floor, tiny a", nullptr,
                                &log_space);
    EXPECT_GT(log_space, 100);
    EXPECT_LT(log_space, 400);  // some sequences stayed linear throughout
    for (std::size_t s = 0; s < 40; ++s) EXPECT_TRUE(filter_matches_reference(hmm, xs[s]));
  }
}

// A lane whose α̂ reaches only states that cannot emit the observation: a zero scale in a linear
// step, -inf, and the lane takes the next sequence.
TEST(DensityLanes, ZeroScaleIsImpossibleAsInTheFilter) {
  Eigen::VectorXd pi(2);
  pi << 1.0, 0.0;
  Eigen::MatrixXd A(2, 2);
  A << 1.0, 0.0,  //
      0.5, 0.5;
  std::vector<GaussianMixture> emissions;
  for (double variance : {1e-300, 1e12}) {
    emissions.push_back(GaussianMixture{Eigen::VectorXd::Ones(1), Eigen::MatrixXd::Zero(1, 1),
                                        Eigen::MatrixXd::Constant(1, 1, variance)});
  }
  const DensityHmm hmm(pi, A, emissions);
  std::vector<FeatureSequence> xs;
  for (int s = 0; s < 40; ++s) {
    FeatureSequence x = FeatureSequence::Zero(5 + s % 7, 1);
    if (s % 3 == 0) x(2 + s % 3, 0) = 1e160;  // state 0's density is 0 there, state 1's is not
    xs.push_back(x);
  }
  const std::vector<double> batch = log_likelihoods(hmm, xs);
  for (std::size_t s = 0; s < xs.size(); ++s) {
    EXPECT_TRUE(same_bits(batch[s], online(hmm, xs[s]))) << "sequence " << s;
    EXPECT_EQ(batch[s] == -INFINITY, s % 3 == 0) << "sequence " << s;
  }
}

// Fewer sequences than lanes, and a batch whose tail is finished by the filter.
TEST(DensityLanes, SmallBatchesAndLongTails) {
  const DensityHmm hmm = test::random_density_hmm(8, 2, 3, 41);
  for (int count :
       {1, 2, 3, detail::kDensityLanes - 1, detail::kDensityLanes, detail::kDensityLanes + 1}) {
    expect_batch_matches_filter(hmm, random_sequences(hmm, count, 60, 43 + count, 0.0),
                                "count " + std::to_string(count));
  }
  std::vector<FeatureSequence> xs = random_sequences(hmm, 30, 20, 47, 0.0);
  xs.push_back(sample(hmm, 1, 3000, 48)[0].observations);  // one long sequence among short ones
  expect_batch_matches_filter(hmm, xs, "long tail");
  EXPECT_TRUE(log_likelihoods(hmm, {}).empty());
}

}  // namespace
}  // namespace augur
