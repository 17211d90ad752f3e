// numerics_test.cpp: forward, posteriors and Baum-Welch against an independent log-space reference
// on models whose probabilities leave the linear range (structural zeros, dead states, left-right
// chains, the smallest normal and subnormal probabilities), at lengths 1 to 10^5.
#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <limits>

#include "augur/core/algorithms.hpp"
#include "augur/core/baum_welch.hpp"
#include "augur/core/forward_filter.hpp"
#include "augur/core/model.hpp"
#include "test_support.hpp"

namespace augur {
namespace {

using test::kMinusInfinity;

// log Σ exp(x), written out here independently of the core.
double reference_log_sum(const std::vector<double>& x) {
  double largest = kMinusInfinity;
  for (double v : x) largest = std::max(largest, v);
  if (largest == kMinusInfinity) return largest;
  double sum = 0.0;
  for (double v : x) sum += std::exp(v - largest);
  return largest + std::log(sum);
}

double log_of(double p) {
  return p > 0.0 ? std::log(p) : kMinusInfinity;
}

// Forward and backward variables in log space, each step normalised so that magnitudes stay
// small whatever the length: log α̃_t = log P(q_t = i | O_1..t), log c_t = log P(O_t | O_1..t-1),
// log β̃_t(i) = log P(O_t+1..T | q_t = i) - Σ_{u>t} log c_u. Then γ_t(i) = exp(log α̃ + log β̃).
struct Reference {
  std::vector<std::vector<double>> log_alpha, log_beta;
  std::vector<double> log_scale;
  double log_p = 0.0;
  double log_gamma(std::size_t t, int i) const { return log_alpha[t][i] + log_beta[t][i]; }
};

Reference reference(const Hmm& hmm, const Sequence& sequence) {
  const int n = hmm.num_states();
  const std::size_t length = sequence.size();
  Reference r;
  r.log_alpha.assign(length, std::vector<double>(n));
  r.log_beta.assign(length, std::vector<double>(n, 0.0));
  r.log_scale.assign(length, 0.0);
  for (std::size_t t = 0; t < length; ++t) {
    for (int j = 0; j < n; ++j) {
      double value = log_of(hmm.pi()(j));
      if (t > 0) {
        std::vector<double> terms(n);
        for (int i = 0; i < n; ++i) terms[i] = r.log_alpha[t - 1][i] + log_of(hmm.A()(i, j));
        value = reference_log_sum(terms);
      }
      r.log_alpha[t][j] = value + log_of(hmm.B()(j, sequence[t]));
    }
    r.log_scale[t] = reference_log_sum(r.log_alpha[t]);
    if (r.log_scale[t] == kMinusInfinity) {
      r.log_p = kMinusInfinity;
      return r;
    }
    for (int j = 0; j < n; ++j) r.log_alpha[t][j] -= r.log_scale[t];
    r.log_p += r.log_scale[t];
  }
  for (std::size_t t = length - 1; t-- > 0;) {
    for (int i = 0; i < n; ++i) {
      std::vector<double> terms(n);
      for (int j = 0; j < n; ++j) {
        terms[j] =
            log_of(hmm.A()(i, j)) + log_of(hmm.B()(j, sequence[t + 1])) + r.log_beta[t + 1][j];
      }
      r.log_beta[t][i] = reference_log_sum(terms) - r.log_scale[t + 1];
    }
  }
  return r;
}

// One Baum-Welch iteration by the reference (no pseudocounts; a row without counts unchanged).
Hmm reference_iteration(const Hmm& hmm, const std::vector<Sequence>& sequences) {
  const int n = hmm.num_states();
  const int m = hmm.num_symbols();
  Eigen::VectorXd pi = Eigen::VectorXd::Zero(n);
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n), B = Eigen::MatrixXd::Zero(n, m);
  Eigen::VectorXd A_total = Eigen::VectorXd::Zero(n), B_total = Eigen::VectorXd::Zero(n);
  int used = 0;
  for (const Sequence& sequence : sequences) {
    const Reference r = reference(hmm, sequence);
    if (r.log_p == kMinusInfinity) continue;
    ++used;
    for (std::size_t t = 0; t < sequence.size(); ++t) {
      for (int i = 0; i < n; ++i) {
        const double gamma = std::exp(r.log_gamma(t, i));
        if (t == 0) pi(i) += gamma;
        B(i, sequence[t]) += gamma;
        B_total(i) += gamma;
        if (t + 1 == sequence.size()) continue;
        A_total(i) += gamma;
        for (int j = 0; j < n; ++j) {
          A(i, j) += std::exp(r.log_alpha[t][i] + log_of(hmm.A()(i, j)) +
                              log_of(hmm.B()(j, sequence[t + 1])) + r.log_beta[t + 1][j] -
                              r.log_scale[t + 1]);
        }
      }
    }
  }
  pi /= used;
  for (int i = 0; i < n; ++i) {
    A.row(i) = A_total(i) > 0.0 ? Eigen::RowVectorXd(A.row(i) / A_total(i)) : hmm.A().row(i);
    B.row(i) = B_total(i) > 0.0 ? Eigen::RowVectorXd(B.row(i) / B_total(i)) : hmm.B().row(i);
  }
  return Hmm(pi, A, B);
}

struct Case {
  std::string name;
  Hmm hmm;
};

// Left-right chain: state i stays with `stay` or moves to i+1; the last state absorbs.
Hmm left_right(int n, int m, double stay, std::mt19937_64& rng) {
  Eigen::VectorXd pi = Eigen::VectorXd::Zero(n);
  pi(0) = 1.0;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i + 1 < n; ++i) {
    A(i, i) = stay;
    A(i, i + 1) = 1.0 - stay;
  }
  A(n - 1, n - 1) = 1.0;
  Eigen::MatrixXd B = test::random_sparse_hmm(n, m, rng, 0.3).B();
  return Hmm(pi, A, B);
}

std::vector<Case> cases() {
  std::mt19937_64 rng(2024);
  std::vector<Case> result;
  result.push_back({"sparse 4x5", test::random_sparse_hmm(4, 5, rng, 0.4)});
  result.push_back({"left-right 5x4", left_right(5, 4, 0.9, rng)});
  {
    // State 2 is dead: unreachable (π and every A column entry 0) and absorbing.
    Eigen::MatrixXd A(3, 3), B(3, 2);
    A << 0.7, 0.3, 0.0, 0.4, 0.6, 0.0, 0.0, 0.0, 1.0;
    B << 0.9, 0.1, 0.2, 0.8, 0.5, 0.5;
    result.push_back({"dead state", Hmm(Eigen::Vector3d(0.5, 0.5, 0.0), A, B)});
  }
  {
    // The smallest normal probability in B and A: products leave the normal range in two steps.
    Eigen::MatrixXd A(2, 2), B(2, 3);
    A << 1.0 - DBL_MIN, DBL_MIN, DBL_MIN, 1.0 - DBL_MIN;
    B << 0.5, 0.5, 0.0, 1.0 - 2 * DBL_MIN, DBL_MIN, DBL_MIN;
    result.push_back({"smallest normal", Hmm(Eigen::Vector2d(0.5, 0.5), A, B)});
  }
  {
    // Subnormal probabilities (5e-324 is the smallest positive double).
    Eigen::MatrixXd A(2, 2), B(2, 2);
    A << 0.9, 0.1, 4.9e-324, 1.0;
    B << 1e-310, 1.0, 0.5, 0.5;
    result.push_back({"subnormal", Hmm(Eigen::Vector2d(0.5, 0.5), A, B)});
  }
  return result;
}

// log P: absolute slack of a few ulps per step on top of the relative one.
::testing::AssertionResult log_p_matches(double actual, double expected, std::size_t length) {
  if (expected == kMinusInfinity || actual == kMinusInfinity) {
    if (actual == expected) return ::testing::AssertionSuccess();
    return ::testing::AssertionFailure() << "actual " << actual << ", expected " << expected;
  }
  return test::near_relative(actual, expected, 1e-12, 1e-13 * static_cast<double>(length));
}

void expect_matches_reference(const Hmm& hmm, const Sequence& sequence, const std::string& label) {
  SCOPED_TRACE(label + ", length " + std::to_string(sequence.size()));
  const Reference r = reference(hmm, sequence);
  EXPECT_TRUE(log_p_matches(log_likelihood(hmm, sequence), r.log_p, sequence.size()));
  EXPECT_TRUE(
      log_p_matches(log_likelihoods(hmm, {sequence, sequence})[1], r.log_p, sequence.size()));
  ForwardFilter filter(hmm);
  for (int symbol : sequence) filter.observe(symbol);
  EXPECT_EQ(filter.log_likelihood(), log_likelihood(hmm, sequence));
  const Eigen::MatrixXd gamma = posterior_states(hmm, sequence);
  ASSERT_TRUE(gamma.allFinite());
  for (std::size_t t = 0; t < sequence.size(); ++t) {
    for (int i = 0; i < hmm.num_states(); ++i) {
      const double expected = r.log_p == kMinusInfinity ? 0.0 : std::exp(r.log_gamma(t, i));
      ASSERT_NEAR(gamma(static_cast<int>(t), i), expected, 1e-10) << "t " << t << " state " << i;
    }
  }
}

// Every model and every sampled sequence: log P (batch, lanes, online) and γ as the reference.
TEST(Numerics, MatchesLogSpaceReference) {
  std::mt19937_64 rng(77);
  for (const Case& c : cases()) {
    for (int length : {1, 2, 3, 50, 400, 2000}) {
      for (int trial = 0; trial < 3; ++trial) {
        const Sequence sequence = sample(c.hmm, 1, length, rng())[0].symbols;
        expect_matches_reference(c.hmm, sequence, c.name);
        // The same sequence with one symbol changed at random, which may make it impossible.
        Sequence changed = sequence;
        changed[rng() % changed.size()] = static_cast<int>(rng() % c.hmm.num_symbols());
        expect_matches_reference(c.hmm, changed, c.name + " (changed)");
      }
    }
  }
}

// A flat batch of every case's sequences, some of which need the log-space steps (the lanes
// hand them back to the filter): each result equals log_likelihood() bit for bit.
TEST(Numerics, FlatBatchEqualsScalarThroughLogSpaceSteps) {
  std::mt19937_64 rng(79);
  for (const Case& c : cases()) {
    SCOPED_TRACE(c.name);
    std::vector<Sequence> sequences;
    for (int length : {0, 1, 2, 3, 50, 400, 2000}) {
      for (int trial = 0; trial < 3; ++trial) {
        sequences.push_back(sample(c.hmm, 1, length, rng())[0].symbols);
      }
    }
    const test::FlatBatch flat(sequences, 5);
    for (const int threads : {1, 2}) {
      const std::vector<double> batch = log_likelihoods(c.hmm, flat.view(), threads);
      ASSERT_EQ(batch.size(), sequences.size());
      for (std::size_t s = 0; s < sequences.size(); ++s) {
        EXPECT_EQ(batch[s], log_likelihood(c.hmm, sequences[s])) << "sequence " << s;
      }
    }
  }
}

// 10^5 observations of a left-right chain: the early states decay below any double, and the
// answer is still the reference one.
TEST(Numerics, LongLeftRightSequenceMatchesReference) {
  std::mt19937_64 rng(5);
  const Hmm hmm = left_right(4, 3, 0.999, rng);
  const Sequence sequence = sample(hmm, 1, 100000, 3)[0].symbols;
  const Reference r = reference(hmm, sequence);
  EXPECT_TRUE(log_p_matches(log_likelihood(hmm, sequence), r.log_p, sequence.size()));
  const Eigen::MatrixXd gamma = posterior_states(hmm, sequence);
  ASSERT_TRUE(gamma.allFinite());
  for (std::size_t t = 0; t < sequence.size(); t += 997) {
    for (int i = 0; i < 4; ++i) {
      EXPECT_NEAR(gamma(static_cast<int>(t), i), std::exp(r.log_gamma(t, i)), 1e-10);
    }
  }
}

// Online scoring switches to log-space steps and back; at every prefix it equals batch scoring
// bit for bit, and add() leaves the same state as observe().
TEST(Numerics, OnlineEqualsBatchThroughLogSpaceSteps) {
  // State 1 decays by a factor 1e-30 per step while the symbol is 0, then revives on symbol 1.
  Eigen::MatrixXd A(2, 2), B(2, 2);
  A << 0.5, 0.5, 0.5, 0.5;
  B << 1.0 - 1e-30, 1e-30, 1e-30, 1.0 - 1e-30;
  const Hmm hmm(Eigen::Vector2d(0.5, 0.5), Eigen::Matrix2d::Identity(), B);
  Sequence sequence(40, 0);
  sequence.insert(sequence.end(), 40, 1);
  ForwardFilter online(hmm), quiet(hmm);
  for (std::size_t t = 0; t < sequence.size(); ++t) {
    const double value = online.observe(sequence[t]);
    quiet.add(sequence[t]);
    const Sequence prefix(sequence.begin(), sequence.begin() + static_cast<long>(t) + 1);
    ASSERT_EQ(value, log_likelihood(hmm, prefix)) << "t " << t;
    ASSERT_EQ(quiet.log_likelihood(), value) << "t " << t;
    ASSERT_EQ(log_likelihoods(hmm, {prefix})[0], value) << "t " << t;
  }
  const Reference r = reference(hmm, sequence);
  EXPECT_TRUE(log_p_matches(online.log_likelihood(), r.log_p, sequence.size()));
  // The dense model A of the same B never leaves the linear range: still equal to the reference.
  const Hmm mixing(Eigen::Vector2d(0.5, 0.5), A, B);
  EXPECT_TRUE(log_p_matches(log_likelihood(mixing, sequence), reference(mixing, sequence).log_p,
                            sequence.size()));
}

// A state whose probability underflows every double and later is the only one that explains a
// symbol: the linear recursion alone would call the sequence impossible; it has P ≈ e^-2125.
TEST(Numerics, UnderflowedStateStillCounts) {
  Eigen::MatrixXd B(2, 3);
  B << 0.5, 0.5, 0.0, 1.0 - 2 * DBL_MIN, DBL_MIN, DBL_MIN;
  const Hmm hmm(Eigen::Vector2d(0.5, 0.5), Eigen::Matrix2d::Identity(), B);
  const Sequence sequence = {1, 1, 2};  // 2 comes only from state 1, which emits 1 with DBL_MIN
  const double expected = std::log(0.5) + 3 * std::log(DBL_MIN);
  EXPECT_TRUE(test::near_relative(log_likelihood(hmm, sequence), expected, 1e-14));
  EXPECT_TRUE(test::near_relative(log_likelihoods(hmm, {sequence})[0], expected, 1e-14));
  ForwardFilter filter(hmm);
  for (int symbol : sequence) filter.observe(symbol);
  EXPECT_FALSE(filter.impossible());
  EXPECT_TRUE(test::near_relative(filter.log_likelihood(), expected, 1e-14));
  const Eigen::MatrixXd gamma = posterior_states(hmm, sequence);
  for (int t = 0; t < 3; ++t) {
    EXPECT_NEAR(gamma(t, 0), 0.0, 1e-12);
    EXPECT_NEAR(gamma(t, 1), 1.0, 1e-12);
  }
}

// The case from issue 9: π = (1, 0), A = I, state 0 uniform over 10 symbols, state 1 always
// emits 0. β̂ of the unreachable state 1 grew by 10 per step and overflowed; 0·∞ made γ NaN.
TEST(Numerics, UnreachableStateGivesNoNaN) {
  Eigen::MatrixXd B = Eigen::MatrixXd::Zero(2, 10);
  B.row(0).setConstant(0.1);
  B(1, 0) = 1.0;
  const Hmm hmm(Eigen::Vector2d(1.0, 0.0), Eigen::Matrix2d::Identity(), B);
  const Sequence zeros(400, 0);
  const Eigen::MatrixXd gamma = posterior_states(hmm, zeros);
  ASSERT_TRUE(gamma.allFinite());
  EXPECT_EQ(gamma.col(0), Eigen::VectorXd::Ones(400));
  EXPECT_EQ(gamma.col(1), Eigen::VectorXd::Zero(400));
  BaumWelchOptions options;
  options.max_iterations = 2;
  const BaumWelchResult result = baum_welch(hmm, {zeros}, options);
  EXPECT_EQ(result.model.pi(), Eigen::Vector2d(1.0, 0.0));
  EXPECT_DOUBLE_EQ(result.model.B()(0, 0), 1.0);  // state 0 saw only zeros
  EXPECT_EQ(result.model.B().row(1), B.row(1));   // state 1 never visited: unchanged
  EXPECT_TRUE(test::near_relative(result.loglik_history[0], 400 * std::log(0.1), 1e-12));
  EXPECT_EQ(result.loglik_history[2], 0.0);
}

// One Baum-Welch iteration equals the reference's on every case, sequences of mixed lengths.
TEST(Numerics, BaumWelchIterationMatchesReference) {
  std::mt19937_64 rng(13);
  for (const Case& c : cases()) {
    SCOPED_TRACE(c.name);
    std::vector<Sequence> data;
    for (int length : {1, 5, 60, 300}) data.push_back(sample(c.hmm, 1, length, rng())[0].symbols);
    BaumWelchOptions options;
    options.max_iterations = 1;
    const Hmm trained = baum_welch(c.hmm, data, options).model;
    const Hmm expected = reference_iteration(c.hmm, data);
    ASSERT_TRUE(trained.A().allFinite() && trained.B().allFinite() && trained.pi().allFinite());
    EXPECT_LT((trained.pi() - expected.pi()).cwiseAbs().maxCoeff(), 1e-10);
    EXPECT_LT((trained.A() - expected.A()).cwiseAbs().maxCoeff(), 1e-10);
    EXPECT_LT((trained.B() - expected.B()).cwiseAbs().maxCoeff(), 1e-10);
  }
}

// Rows within the tolerance are renormalised on load, so they sum to 1 to rounding.
TEST(Numerics, RowsAreRenormalisedOnLoad) {
  const nlohmann::json json = {{"pi", {0.5, 0.5000004}},
                               {"A", {{0.3, 0.7000009}, {0.5, 0.5}}},
                               {"B", {{0.2, 0.8}, {0.9999995, 0.0}}}};
  const Hmm hmm = hmm_from_json(json, "test");
  EXPECT_NEAR(hmm.pi().sum(), 1.0, 4e-16);
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(hmm.A().row(i).sum(), 1.0, 4e-16);
    EXPECT_NEAR(hmm.B().row(i).sum(), 1.0, 4e-16);
  }
  EXPECT_DOUBLE_EQ(hmm.A()(0, 0), 0.3 / 1.0000009);
  EXPECT_EQ(hmm.B()(1, 1), 0.0);  // zeros stay zeros
  // A row that sums to 1 but for the rounding of the sum (0.7 + 0.1 + 0.1 + 0.1 = 1 - 1.1e-16)
  // is kept exactly as written.
  const Hmm exact(Eigen::VectorXd::Ones(1), Eigen::MatrixXd::Ones(1, 1),
                  (Eigen::MatrixXd(1, 4) << 0.7, 0.1, 0.1, 0.1).finished());
  EXPECT_EQ(exact.B()(0, 0), 0.7);
}

// Subnormal probabilities are accepted from a file and handled in log space.
TEST(Numerics, SubnormalProbabilitiesLoadAndScore) {
  const nlohmann::json json = nlohmann::json::parse(
      R"({"pi": [1, 0], "A": [[0.5, 0.5], [0, 1]], "B": [[1, 4.9e-324], [0.5, 0.5]]})");
  const Hmm hmm = hmm_from_json(json, "test");
  EXPECT_GT(hmm.B()(0, 1), 0.0);
  const Sequence sequence = {1, 1, 0};
  const Reference r = reference(hmm, sequence);
  EXPECT_TRUE(test::near_relative(log_likelihood(hmm, sequence), r.log_p, 1e-14));
  // Only the path 0 -> 1 -> 1 can emit the second 1 without the subnormal: log P is finite.
  EXPECT_GT(log_likelihood(hmm, sequence), -800.0);
}

}  // namespace
}  // namespace augur
