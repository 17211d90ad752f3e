// baum_welch_test.cpp: Baum-Welch properties: monotone likelihood, zeros, skips, restarts.
#include "augur/core/baum_welch.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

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
      EXPECT_GE(result.loglik_history[k],
                result.loglik_history[k - 1] - 1e-9 * std::abs(result.loglik_history[k - 1]));
    }
  }
}

// L_n, the history's last entry, is the log P of the data under the final model: checked by
// summing over every state path (short sequences, so brute force is cheap).
TEST(BaumWelch, FinalLogLikelihoodMatchesBruteForce) {
  std::mt19937_64 rng(32);
  const Hmm truth = test::random_sparse_hmm(3, 4, rng, 0.2);
  std::vector<Sequence> data;
  for (int s = 0; s < 30; ++s) data.push_back(sample(truth, 1, 1 + s % 6, rng())[0].symbols);
  BaumWelchOptions options;
  options.max_iterations = 7;
  const BaumWelchResult result = baum_welch(random_hmm(3, 4, 5), data, options);
  double brute_force = 0.0;
  for (const Sequence& sequence : data) {
    brute_force += std::log(test::brute_force_probability(result.model, sequence));
  }
  EXPECT_TRUE(test::near_relative(result.loglik_history.back(), brute_force, 1e-12));
}

// Invalid options are refused with augur.train.302 naming the option, before any work.
TEST(BaumWelch, RejectsInvalidOptions) {
  const Hmm hmm = random_hmm(2, 2, 1);
  const std::vector<Sequence> data = {{0, 1}, {1}};
  auto expect_refused = [&](BaumWelchOptions options, const std::string& location) {
    try {
      baum_welch(hmm, data, options);
      ADD_FAILURE() << "expected augur.train.302 for " << location;
    } catch (const Error& e) {
      EXPECT_EQ(e.id(), "augur.train.302");
      EXPECT_EQ(e.location(), location);
    }
  };
  BaumWelchOptions options;
  options.max_iterations = -1;
  expect_refused(options, "max_iterations");
  options = {};
  options.tolerance = -1e-3;
  expect_refused(options, "tolerance");
  options.tolerance = std::nan("");
  expect_refused(options, "tolerance");
  options = {};
  options.pseudocount = -0.5;
  expect_refused(options, "pseudocount");
  options = {};
  options.B_pseudocount = std::numeric_limits<double>::infinity();
  expect_refused(options, "B_pseudocount");
  options = {};
  options.threads = 0;
  expect_refused(options, "threads");
  options = {};
  options.weights = {1.0};
  expect_refused(options, "weights");
  options.weights = {1.0, -2.0};
  expect_refused(options, "weights/1");
  TrainingOptions training;
  training.states = 0;
  EXPECT_THROW(train(2, data, training), Error);
  training.states = 2;
  training.restarts = 0;
  EXPECT_THROW(train(2, data, training), Error);
}

// max_iterations = 0 runs no iteration and reports L_0 only.
TEST(BaumWelch, ZeroIterationsReturnsTheInitialModel) {
  const Hmm hmm = random_hmm(2, 3, 4);
  BaumWelchOptions options;
  options.max_iterations = 0;
  options.tolerance = 0.0;
  const BaumWelchResult result = baum_welch(hmm, {{0, 2, 1}}, options);
  EXPECT_EQ(result.iterations, 0);
  EXPECT_EQ(result.model.A(), hmm.A());
  ASSERT_EQ(result.loglik_history.size(), 1u);
  EXPECT_TRUE(test::near_relative(result.loglik_history[0],
                                  std::log(test::brute_force_probability(hmm, {0, 2, 1})), 1e-12));
}

// Data that is certain under the model has L = 0: the convergence test must not divide by it.
TEST(BaumWelch, ConvergesWhenLogLikelihoodIsZero) {
  const Hmm certain(Eigen::VectorXd::Ones(1), Eigen::MatrixXd::Ones(1, 1),
                    (Eigen::MatrixXd(1, 2) << 1.0, 0.0).finished());
  BaumWelchOptions options;
  options.max_iterations = 1000;
  options.tolerance = 1e-9;
  const BaumWelchResult result = baum_welch(certain, {{0, 0, 0}}, options);
  EXPECT_TRUE(result.converged);
  EXPECT_EQ(result.iterations, 1);
  EXPECT_EQ(result.loglik_history, (std::vector<double>{0.0, 0.0}));
}

// A row never visited: unchanged without pseudocounts, uniform over its allowed entries with.
TEST(BaumWelch, UnvisitedRowFollowsThePseudocounts) {
  Eigen::MatrixXd A(3, 3), B(3, 3);
  A << 0.6, 0.4, 0.0, 0.3, 0.7, 0.0, 0.2, 0.3, 0.5;  // state 2 is unreachable
  B << 0.9, 0.1, 0.0, 0.2, 0.8, 0.0, 0.5, 0.25, 0.25;
  const Hmm initial(Eigen::Vector3d(0.5, 0.5, 0.0), A, B);
  BaumWelchOptions options;
  options.max_iterations = 2;
  options.pseudocount = 1.0;
  const BaumWelchResult result = baum_welch(initial, {{0, 1, 0, 1}, {1, 1}}, options);
  EXPECT_EQ(result.model.A().row(2), Eigen::RowVector3d::Constant(1.0 / 3));
  EXPECT_EQ(result.model.B().row(2), Eigen::RowVector3d::Constant(1.0 / 3));
  EXPECT_EQ(result.model.pi()(2), 0.0);    // structural zero
  EXPECT_EQ(result.model.B()(0, 2), 0.0);  // structural zero
}

// Per-matrix pseudocounts apply to their matrix only; the shared one fills the others.
TEST(BaumWelch, PerMatrixPseudocounts) {
  Eigen::MatrixXd A(2, 2), B(2, 3);
  A << 0.5, 0.5, 0.5, 0.5;
  B << 0.4, 0.3, 0.3, 0.3, 0.3, 0.4;
  const Hmm initial(Eigen::Vector2d(0.5, 0.5), A, B);
  const std::vector<Sequence> data = {{0, 1, 1, 0}, {1, 0}};  // symbol 2 never seen
  BaumWelchOptions options;
  options.max_iterations = 1;
  options.B_pseudocount = 2.0;
  const Hmm with_b = baum_welch(initial, data, options).model;
  EXPECT_GT(with_b.B()(0, 2), 0.0);
  options = {};
  options.max_iterations = 1;
  options.pseudocount = 2.0;
  options.B_pseudocount = 0.0;
  const Hmm without_b = baum_welch(initial, data, options).model;
  EXPECT_EQ(without_b.B()(0, 2), 0.0);
  EXPECT_EQ(without_b.B()(1, 2), 0.0);
  // A pseudocount far above the expected counts makes A uniform, and leaves B alone.
  options = {};
  options.max_iterations = 1;
  options.A_pseudocount = 1e9;  // overwhelms the counts: A becomes uniform
  const Hmm huge_a = baum_welch(initial, data, options).model;
  EXPECT_NEAR(huge_a.A()(0, 0), 0.5, 1e-8);
  EXPECT_EQ(huge_a.B()(0, 2), 0.0);  // B has no pseudocount here
}

// A frozen matrix keeps its initial values; the others train.
TEST(BaumWelch, FrozenMatricesStayPut) {
  std::mt19937_64 rng(40);
  const Hmm truth = test::random_sparse_hmm(3, 4, rng);
  const auto data = sampled(truth, 20, 15, 6);
  const Hmm initial = random_hmm(3, 4, 9);
  BaumWelchOptions options;
  options.max_iterations = 5;
  options.freeze_pi = true;
  options.freeze_B = true;
  const BaumWelchResult result = baum_welch(initial, data, options);
  EXPECT_EQ(result.model.pi(), initial.pi());
  EXPECT_EQ(result.model.B(), initial.B());
  EXPECT_GT((result.model.A() - initial.A()).cwiseAbs().maxCoeff(), 1e-3);
  for (std::size_t k = 1; k < result.loglik_history.size(); ++k) {
    EXPECT_GE(result.loglik_history[k], result.loglik_history[k - 1] - 1e-9);
  }
}

// A weight of 2 is the same as giving the sequence twice; weight 0 skips it.
TEST(BaumWelch, WeightsActAsRepetitions) {
  std::mt19937_64 rng(41);
  const Hmm truth = test::random_sparse_hmm(2, 3, rng);
  const auto data = sampled(truth, 6, 12, 7);
  const Hmm initial = random_hmm(2, 3, 10);
  BaumWelchOptions weighted;
  weighted.max_iterations = 4;
  weighted.weights = {2.0, 1.0, 1.0, 0.0, 1.0, 1.0};
  std::vector<Sequence> repeated = {data[0], data[0], data[1], data[2], data[4], data[5]};
  BaumWelchOptions plain;
  plain.max_iterations = 4;
  const BaumWelchResult a = baum_welch(initial, data, weighted);
  const BaumWelchResult b = baum_welch(initial, repeated, plain);
  EXPECT_LT((a.model.A() - b.model.A()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((a.model.B() - b.model.B()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((a.model.pi() - b.model.pi()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_TRUE(test::near_relative(a.loglik_history.back(), b.loglik_history.back(), 1e-12));
  EXPECT_EQ(a.skipped_sequences, (std::vector<std::size_t>{3}));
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

// on_iteration sees every iteration with the L it reports in the history; on_restart every restart
// with its final L.
TEST(BaumWelch, CallbacksSeeEveryStep) {
  std::mt19937_64 rng(60);
  const Hmm truth = test::random_sparse_hmm(2, 3, rng);
  const auto data = sampled(truth, 10, 12, 8);
  std::vector<std::pair<int, double>> seen;
  BaumWelchOptions options;
  options.max_iterations = 4;
  options.on_iteration = [&](int k, double loglik) { seen.emplace_back(k, loglik); };
  const BaumWelchResult result = baum_welch(random_hmm(2, 3, 3), data, options);
  ASSERT_EQ(seen.size(), 4u);
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(seen[k].first, k);
    EXPECT_EQ(seen[k].second, result.loglik_history[k]);
  }
  TrainingOptions training;
  training.states = 2;
  training.restarts = 3;
  training.baum_welch.max_iterations = 3;
  std::vector<std::pair<int, double>> restarts;
  training.on_restart = [&](int r, double loglik) { restarts.emplace_back(r, loglik); };
  const TrainingResult trained = train(3, data, training);
  ASSERT_EQ(restarts.size(), 3u);
  for (int r = 0; r < 3; ++r) {
    EXPECT_EQ(restarts[r].first, r);
    EXPECT_EQ(restarts[r].second, trained.restart_logliks[r]);
  }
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

namespace augur {
namespace {

// Free parameters: positive entries minus one per row of π, A and B.
TEST(ModelSelection, FreeParametersSkipStructuralZeros) {
  Eigen::MatrixXd A(2, 2), B(2, 3);
  A << 0.5, 0.5, 0.0, 1.0;
  B << 0.5, 0.5, 0.0, 0.2, 0.3, 0.5;
  EXPECT_EQ(free_parameters(Hmm(Eigen::Vector2d(1.0, 0.0), A, B)), 0 + 1 + 0 + 1 + 2);
  EXPECT_EQ(free_parameters(random_hmm(4, 6, 1)), 3 + 4 * 3 + 4 * 5);
}

// Two well-separated states generate the data: BIC picks N = 2 out of 1..3, and each
// candidate's score is the formula applied to its own trained model.
TEST(ModelSelection, BicFindsTheGeneratingSize) {
  Eigen::MatrixXd A(2, 2), B(2, 4);
  A << 0.9, 0.1, 0.1, 0.9;
  B << 0.45, 0.45, 0.05, 0.05, 0.05, 0.05, 0.45, 0.45;
  const Hmm truth(Eigen::Vector2d(0.5, 0.5), A, B);
  std::vector<Sequence> data;
  for (const auto& s : sample(truth, 60, 40, 11)) data.push_back(s.symbols);
  SelectionOptions options;
  options.min_states = 1;
  options.max_states = 3;
  options.training.restarts = 2;
  options.training.baum_welch.max_iterations = 60;
  options.training.baum_welch.tolerance = 1e-7;
  const SelectionResult result = select_model(4, data, options);
  ASSERT_EQ(result.candidates.size(), 3u);
  EXPECT_EQ(result.best_states, 2);
  EXPECT_EQ(result.best.best.model.num_states(), 2);
  int argmin = 0;
  for (int c = 0; c < 3; ++c) {
    const SelectionCandidate& candidate = result.candidates[c];
    EXPECT_EQ(candidate.states, c + 1);
    EXPECT_TRUE(test::near_relative(
        candidate.bic, -2.0 * candidate.loglik + candidate.parameters * std::log(2400.0), 1e-12));
    if (candidate.bic < result.candidates[argmin].bic) argmin = c;
  }
  EXPECT_EQ(argmin + 1, result.best_states);
  double total = 0.0;
  for (double value : log_likelihoods(result.best.best.model, data)) total += value;
  EXPECT_TRUE(test::near_relative(result.candidates[1].loglik, total, 1e-12));
}

// Held-out selection trains without every 4th sequence and scores exactly those.
TEST(ModelSelection, HeldOutScoresTheHeldOutSequences) {
  std::mt19937_64 rng(50);
  const Hmm truth = test::random_sparse_hmm(2, 3, rng);
  std::vector<Sequence> data;
  for (const auto& s : sample(truth, 12, 20, 3)) data.push_back(s.symbols);
  SelectionOptions options;
  options.min_states = 1;
  options.max_states = 2;
  options.criterion = SelectionCriterion::heldout;
  options.heldout_every = 4;
  options.training.baum_welch.max_iterations = 10;
  const SelectionResult result = select_model(3, data, options);
  EXPECT_EQ(result.heldout, (std::vector<std::size_t>{3, 7, 11}));
  double heldout = 0.0;
  for (double value : log_likelihoods(result.best.best.model, {data[3], data[7], data[11]})) {
    heldout += value;
  }
  const SelectionCandidate& chosen = result.candidates[result.best_states - 1];
  EXPECT_TRUE(test::near_relative(chosen.heldout_loglik, heldout, 1e-12));
  for (const auto& candidate : result.candidates)
    EXPECT_LE(candidate.heldout_loglik, chosen.heldout_loglik);
  options.min_states = 3;
  EXPECT_THROW(select_model(3, data, options), Error);  // max < min
  options.min_states = 1;
  options.heldout_every = 1;
  EXPECT_THROW(select_model(3, data, options), Error);
}

}  // namespace
}  // namespace augur
