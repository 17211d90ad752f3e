// forward_filter_test.cpp: the online filter equals batch scoring and behaves at the edges.
#include "augur/core/forward_filter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "augur/core/algorithms.hpp"
#include "augur/core/baum_welch.hpp"
#include "test_support.hpp"

namespace augur {
namespace {

// Scoring one symbol at a time gives bit-identical log P to batch scoring at every prefix.
TEST(ForwardFilter, OnlineEqualsBatchExactlyAtEveryPrefix) {
  std::mt19937_64 rng(21);
  for (int trial = 0; trial < 10; ++trial) {
    const Hmm hmm = test::random_sparse_hmm(2 + trial % 6, 2 + trial % 5, rng, 0.2);
    const Sequence sequence = sample(hmm, 1, 120, rng())[0].symbols;
    ForwardFilter filter(hmm);
    for (std::size_t t = 0; t < sequence.size(); ++t) {
      const double online = filter.observe(sequence[t]);
      const Sequence prefix(sequence.begin(), sequence.begin() + static_cast<long>(t) + 1);
      ASSERT_EQ(online, log_likelihood(hmm, prefix)) << "trial " << trial << " t " << t;
    }
    EXPECT_EQ(filter.log_likelihood(), log_likelihoods(hmm, {sequence})[0]);
  }
}

// The predicted next-symbol distribution equals P(O_1..t, k) / P(O_1..t) by brute force.
TEST(ForwardFilter, PredictionMatchesRatioOfJointProbabilities) {
  std::mt19937_64 rng(4);
  const Hmm hmm = test::random_sparse_hmm(3, 4, rng, 0.2);
  const Sequence sequence = sample(hmm, 1, 4, 8)[0].symbols;
  ForwardFilter filter(hmm);
  // Before any observation the prediction is π·B.
  const Eigen::VectorXd first = filter.predict_next_symbol();
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(first(k), (hmm.pi().transpose() * hmm.B())(k), 1e-15);
  for (int symbol : sequence) filter.observe(symbol);
  const Eigen::VectorXd next = filter.predict_next_symbol();
  const double joint = test::brute_force_probability(hmm, sequence);
  double total = 0.0;
  for (int k = 0; k < 4; ++k) {
    Sequence extended = sequence;
    extended.push_back(k);
    EXPECT_NEAR(next(k), test::brute_force_probability(hmm, extended) / joint, 1e-12);
    total += next(k);
  }
  EXPECT_NEAR(total, 1.0, 1e-12);
}

/// The prediction as the textbook writes it (Rabiner 1989, eq. 19 and the emission sum), summed in
/// the order the filter documents: for each k, Σ_j (Σ_i α̂(i) a_ij) b_j(k), j and i ascending;
/// π·B before any observation. In `Real` arithmetic.
template <class Real>
std::vector<Real> textbook_prediction(const Hmm& hmm, const Eigen::VectorXd& alpha,
                                      std::size_t length) {
  const int n = hmm.num_states();
  std::vector<Real> next_state(static_cast<std::size_t>(n), Real(0));
  for (int j = 0; j < n; ++j) {
    if (length == 0) {
      next_state[static_cast<std::size_t>(j)] = alpha(j);
      continue;
    }
    Real sum = 0;
    for (int i = 0; i < n; ++i) sum += Real(alpha(i)) * Real(hmm.A()(i, j));
    next_state[static_cast<std::size_t>(j)] = sum;
  }
  std::vector<Real> next(static_cast<std::size_t>(hmm.num_symbols()), Real(0));
  for (int k = 0; k < hmm.num_symbols(); ++k) {
    Real sum = 0;
    for (int j = 0; j < n; ++j)
      sum += next_state[static_cast<std::size_t>(j)] * Real(hmm.B()(j, k));
    next[static_cast<std::size_t>(k)] = sum;
  }
  return next;
}

// Every form of the prediction (a new vector, a caller's buffer, one entry) is bit for bit the
// textbook sum in double at every step, and within 1e-12 of it in long double: on random sparse
// models, and on a chain whose decaying state sends the filter into its log-space steps.
TEST(ForwardFilter, PredictionFormsAreExactlyTheTextbookSum) {
  std::mt19937_64 rng(35);
  std::vector<std::pair<Hmm, Sequence>> cases;
  for (int trial = 0; trial < 8; ++trial) {
    const Hmm hmm = test::random_sparse_hmm(2 + trial % 6, 2 + trial % 7, rng, 0.3);
    cases.emplace_back(hmm, sample(hmm, 1, 80, rng())[0].symbols);
  }
  const Hmm decaying(
      Eigen::Vector3d(1.0, 0.0, 0.0),
      (Eigen::Matrix3d() << 0.5, 0.5, 0.0, 0.0, 0.5, 0.5, 0.0, 0.0, 1.0).finished(),
      (Eigen::Matrix3d() << 0.98, 0.01, 0.01, 0.01, 0.98, 0.01, 0.01, 0.01, 0.98).finished());
  cases.emplace_back(decaying, Sequence(400, 2));
  for (const auto& [hmm, sequence] : cases) {
    ForwardFilter filter(hmm);
    std::vector<double> buffer(static_cast<std::size_t>(hmm.num_symbols()), -1.0);
    for (std::size_t t = 0; t <= sequence.size(); ++t) {
      const auto exact =
          textbook_prediction<double>(hmm, filter.state_probabilities(), filter.length());
      const auto precise =
          textbook_prediction<long double>(hmm, filter.state_probabilities(), filter.length());
      const Eigen::VectorXd vector = filter.predict_next_symbol();
      filter.predict_next_symbol(buffer.data());
      for (int k = 0; k < hmm.num_symbols(); ++k) {
        const auto ku = static_cast<std::size_t>(k);
        const double expected = filter.impossible() ? 0.0 : exact[ku];
        ASSERT_EQ(vector(k), expected) << "t " << t << " k " << k;
        ASSERT_EQ(buffer[ku], expected) << "t " << t << " k " << k;
        ASSERT_EQ(filter.predict_symbol(k), expected) << "t " << t << " k " << k;
        if (!filter.impossible()) {
          ASSERT_NEAR(buffer[ku], static_cast<double>(precise[ku]), 1e-12) << "t " << t;
        }
      }
      if (t < sequence.size()) filter.add(sequence[t]);
    }
  }
  EXPECT_THROW(ForwardFilter(decaying).predict_symbol(3), std::out_of_range);
  EXPECT_THROW(ForwardFilter(decaying).predict_symbol(-1), std::out_of_range);
}

// An impossible observation gives -inf (never NaN), stays -inf, and reset() makes it usable again.
TEST(ForwardFilter, ImpossibleObservationThenReset) {
  const Hmm hmm(Eigen::Vector2d(1.0, 0.0), (Eigen::Matrix2d() << 1.0, 0.0, 0.0, 1.0).finished(),
                (Eigen::Matrix2d() << 0.5, 0.5, 0.0, 1.0).finished());
  ForwardFilter filter(hmm);
  filter.observe(0);
  EXPECT_NEAR(filter.log_likelihood(), std::log(0.5), 1e-15);
  // State 0 can emit 1, so this is possible; then a 2-state impossible case: none.
  const Hmm strict(Eigen::Vector2d(1.0, 0.0), (Eigen::Matrix2d() << 1.0, 0.0, 0.0, 1.0).finished(),
                   (Eigen::Matrix2d() << 1.0, 0.0, 0.0, 1.0).finished());
  ForwardFilter impossible(strict);
  EXPECT_EQ(impossible.observe(1), -std::numeric_limits<double>::infinity());
  EXPECT_TRUE(impossible.impossible());
  EXPECT_EQ(impossible.observe(0), -std::numeric_limits<double>::infinity());
  EXPECT_EQ(impossible.predict_next_symbol(), Eigen::Vector2d::Zero());
  impossible.reset();
  EXPECT_EQ(impossible.length(), 0u);
  EXPECT_EQ(impossible.observe(0), 0.0);  // P = 1
  EXPECT_FALSE(impossible.impossible());
}

// An out-of-range symbol throws with the range, and leaves the filter unchanged.
TEST(ForwardFilter, OutOfRangeSymbolThrowsAndChangesNothing) {
  std::mt19937_64 rng(2);
  const Hmm hmm = test::random_sparse_hmm(2, 3, rng);
  ForwardFilter filter(hmm);
  filter.observe(1);
  const double before = filter.log_likelihood();
  try {
    filter.observe(3);
    FAIL();
  } catch (const std::out_of_range& e) {
    EXPECT_STREQ(e.what(), "symbol 3 is out of range, expected 0..2 (M = 3)");
  }
  EXPECT_EQ(filter.length(), 1u);
  EXPECT_EQ(filter.log_likelihood(), before);
}

// The filter does not depend on the Hmm object staying alive (it shares immutable tables).
TEST(ForwardFilter, OutlivesTheHmmObject) {
  std::mt19937_64 rng(6);
  auto hmm = std::make_unique<Hmm>(test::random_sparse_hmm(3, 3, rng));
  const Hmm copy = *hmm;
  ForwardFilter filter(*hmm);
  hmm.reset();
  filter.observe(2);
  EXPECT_EQ(filter.log_likelihood(), log_likelihood(copy, {2}));
}

// log P(O | λ) by the unscaled forward recursion in long double (range to 1e-4951: nothing of
// these models or lengths leaves it), written out independently of the core.
double long_double_log_likelihood(const Hmm& hmm, const Sequence& sequence) {
  const int n = hmm.num_states();
  std::vector<long double> alpha(n), next(n);
  for (int j = 0; j < n; ++j) {
    alpha[j] = static_cast<long double>(hmm.pi()(j)) * hmm.B()(j, sequence[0]);
  }
  for (std::size_t t = 1; t < sequence.size(); ++t) {
    for (int j = 0; j < n; ++j) {
      long double sum = 0.0L;
      for (int i = 0; i < n; ++i) sum += alpha[i] * static_cast<long double>(hmm.A()(i, j));
      next[j] = sum * static_cast<long double>(hmm.B()(j, sequence[t]));
    }
    alpha.swap(next);
  }
  long double total = 0.0L;
  for (long double value : alpha) total += value;
  return static_cast<double>(std::log(total));
}

// The benchmark's cliff model (bench/core: random 8 × 16 with a_01 = 1e-300): the global floor
// put every step in log space; the per-state floors keep every step linear, and log P agrees
// with long double arithmetic.
TEST(LinearRange, OneTinyTransitionStaysLinear) {
  const Hmm base = random_hmm(8, 16, 1);
  Eigen::MatrixXd A = base.A();
  A(0, 0) += A(0, 1) - 1e-300;
  A(0, 1) = 1e-300;
  const Hmm hmm(base.pi(), A, base.B());
  int steps = 0;
  for (const SampledSequence& sampled : sample(hmm, 200, 50, 7)) {
    ForwardFilter filter(hmm);
    for (int symbol : sampled.symbols) filter.add(symbol);
    EXPECT_EQ(filter.log_space_steps(), 0u);
    const double expected = long_double_log_likelihood(hmm, sampled.symbols);
    EXPECT_NEAR(filter.log_likelihood(), expected, 1e-12 * std::abs(expected));
    steps += static_cast<int>(filter.length());
  }
  EXPECT_EQ(steps, 200 * 50);
}

// State 1 is entered only at the second step, through a_01 = 1e-300, and emits symbol 1 at 1e-20:
// after 0, 1 its probability is 1e-320, a subnormal in linear arithmetic (rounded by 1.1e-5
// relative), and after a second 1 it is 1e-340, below every double. The last symbol, which only
// state 1 emits, makes log P depend on it: those steps must run in log space, and long double
// arithmetic (where both are normal numbers) checks that nothing was rounded away.
TEST(LinearRange, AModelThatNeedsLogSpaceStillGetsIt) {
  const Hmm hmm = test::log_space_hmm();
  for (const Sequence& sequence : {Sequence{0, 1, 2}, Sequence{0, 1, 1, 2}, Sequence{0, 1, 1}}) {
    ForwardFilter filter(hmm);
    for (int symbol : sequence) filter.add(symbol);
    EXPECT_EQ(filter.log_space_steps(), sequence.size() - 1);
    const double expected = long_double_log_likelihood(hmm, sequence);
    EXPECT_NEAR(filter.log_likelihood(), expected, 1e-12 * std::abs(expected));
    // Batch scoring (the lane flagged, rescored by the filter's steps) gives the same bits.
    EXPECT_EQ(log_likelihoods(hmm, {sequence})[0], filter.log_likelihood());
    filter.reset();
    EXPECT_EQ(filter.log_space_steps(), 0u);
  }
}

}  // namespace
}  // namespace augur
