// baum_welch_test.cpp: Baum-Welch properties: monotone likelihood, zeros, skips, restarts.
#include <gtest/gtest.h>

#include "augur/core/baum_welch.hpp"
#include "test_support.hpp"

namespace augur {
namespace {

std::vector<Sequence> sampled(const Hmm& hmm, int count, int length, std::uint64_t seed) {
  std::vector<Sequence> sequences;
  std::mt19937_64 rng(seed);
  for (const auto& s : sample(hmm, count, length, seed)) {
    const std::size_t cut = 1 + rng() % s.symbols.size();  // variable lengths
    sequences.emplace_back(s.symbols.begin(), s.symbols.begin() + static_cast<long>(cut));
  }
  return sequences;
}

// Without pseudocounts the log-likelihood never decreases, and the history is the log P of the
// data under each successive model.
TEST(BaumWelch, LogLikelihoodIsMonotone) {
  std::mt19937_64 rng(31);
  for (int trial = 0; trial < 5; ++trial) {
    const Hmm truth = test::random_sparse_hmm(3, 4, rng, 0.1);
    const auto data = sampled(truth, 40, 30, rng());
    BaumWelchOptions options;
    options.max_iterations = 25;
    const BaumWelchResult result = baum_welch(random_hmm(3, 4, rng()), data, options);
    ASSERT_EQ(result.loglik_history.size(), 26u);
    for (std::size_t k = 1; k < result.loglik_history.size(); ++k) {
      EXPECT_GE(result.loglik_history[k], result.loglik_history[k - 1] - 1e-9 * std::abs(result.loglik_history[k - 1]));
    }
    double final_total = 0.0;
    for (double lp : log_likelihoods(result.model, data)) final_total += lp;
    EXPECT_TRUE(test::near_relative(result.loglik_history.back(), final_total, 1e-12));
  }
}

// Structural zeros stay exactly zero, with and without pseudocounts; pseudocounts keep an unseen
// symbol above zero where it is allowed.
TEST(BaumWelch, StructuralZerosStayZeroAndPseudocountsLiftUnseenSymbols) {
  Eigen::MatrixXd A(2, 2), B(2, 3);
  A << 0.5, 0.5, 0.0, 1.0;
  B << 0.5, 0.5, 0.0, 0.2, 0.3, 0.5;
  const Hmm initial(Eigen::Vector2d(1.0, 0.0), A, B);
  const std::vector<Sequence> data = {{0, 1, 1}, {0, 0, 1, 1}, {1, 1}};  // symbol 2 never seen
  for (double pseudocount : {0.0, 0.5}) {
    BaumWelchOptions options;
    options.max_iterations = 10;
    options.pseudocount = pseudocount;
    const BaumWelchResult result = baum_welch(initial, data, options);
    EXPECT_EQ(result.model.A()(1, 0), 0.0);
    EXPECT_EQ(result.model.B()(0, 2), 0.0);
    EXPECT_EQ(result.model.pi()(1), 0.0);
    if (pseudocount > 0.0) {
      EXPECT_GT(result.model.B()(1, 2), 0.0);
    } else {
      EXPECT_EQ(result.model.B()(1, 2), 0.0);
    }
  }
}

// A row whose expected count is 0 (a state never visited) is left exactly as it was.
TEST(BaumWelch, RowWithZeroDenominatorIsUnchanged) {
  Eigen::MatrixXd A(3, 3), B(3, 2);
  A << 0.6, 0.4, 0.0, 0.3, 0.7, 0.0, 0.2, 0.3, 0.5;  // state 2 is unreachable
  B << 0.9, 0.1, 0.2, 0.8, 0.5, 0.5;
  const Hmm initial(Eigen::Vector3d(0.5, 0.5, 0.0), A, B);
  BaumWelchOptions options;
  options.max_iterations = 3;
  const BaumWelchResult result = baum_welch(initial, {{0, 1, 0, 1}, {1, 1}}, options);
  EXPECT_EQ(result.model.A().row(2), A.row(2));
  EXPECT_EQ(result.model.B().row(2), B.row(2));
}

// Impossible and empty sequences are skipped and reported; the rest still train.
TEST(BaumWelch, ImpossibleSequencesAreSkippedAndReported) {
  Eigen::MatrixXd A(2, 2), B(2, 3);
  A << 0.9, 0.1, 0.1, 0.9;
  B << 0.5, 0.5, 0.0, 0.5, 0.5, 0.0;  // symbol 2 is impossible
  const Hmm initial(Eigen::Vector2d(0.5, 0.5), A, B);
  BaumWelchOptions options;
  options.max_iterations = 2;
  const BaumWelchResult result = baum_welch(initial, {{0, 1}, {2}, {}, {1, 0, 2}, {1}}, options);
  EXPECT_EQ(result.skipped_sequences, (std::vector<std::size_t>{1, 2, 3}));
  EXPECT_EQ(result.iterations, 2);
  EXPECT_THROW(baum_welch(initial, {{2}, {}}, options), Error);
}

// With a tolerance, training stops once the relative improvement falls below it.
TEST(BaumWelch, StopsAtRelativeTolerance) {
  std::mt19937_64 rng(8);
  const Hmm truth = test::random_sparse_hmm(2, 3, rng);
  const auto data = sampled(truth, 30, 20, 5);
  BaumWelchOptions options;
  options.max_iterations = 1000;
  options.tolerance = 1e-6;
  const BaumWelchResult result = baum_welch(random_hmm(2, 3, 77), data, options);
  EXPECT_TRUE(result.converged);
  EXPECT_LT(result.iterations, 1000);
  const auto& h = result.loglik_history;
  ASSERT_GE(h.size(), 2u);
  EXPECT_LT((h[h.size() - 1] - h[h.size() - 2]) / std::abs(h[h.size() - 2]), 1e-6);
  EXPECT_EQ(static_cast<int>(h.size()), result.iterations + 1);
}

// Restarts are seeded (same seed, same result) and the best restart is kept.
TEST(Train, RestartsAreSeededAndKeepTheBest) {
  std::mt19937_64 rng(12);
  const Hmm truth = test::random_sparse_hmm(3, 4, rng);
  const auto data = sampled(truth, 30, 25, 3);
  TrainingOptions options;
  options.states = 3;
  options.restarts = 4;
  options.seed = 99;
  options.baum_welch.max_iterations = 15;
  const TrainingResult first = train(4, data, options);
  const TrainingResult again = train(4, data, options);
  EXPECT_EQ(first.best.model.A(), again.best.model.A());
  ASSERT_EQ(first.restart_logliks.size(), 4u);
  for (double value : first.restart_logliks) EXPECT_LE(value, first.best.loglik_history.back());
  EXPECT_EQ(first.restart_logliks[first.best_restart], first.best.loglik_history.back());
}

}  // namespace
}  // namespace augur
