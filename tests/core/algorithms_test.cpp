// algorithms_test.cpp: batch algorithms against brute-force enumeration on small random models.
#include "augur/core/algorithms.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <string>

#include "augur/core/forward_filter.hpp"
#include "test_support.hpp"

namespace augur {
namespace {

using test::near_relative;

// Every sequence of length T over M symbols, for brute force over observation space.
std::vector<Sequence> all_sequences(int m, int length) {
  std::vector<Sequence> result;
  Sequence current(length, 0);
  while (true) {
    result.push_back(current);
    int k = 0;
    while (k < length && ++current[k] == m) current[k++] = 0;
    if (k == length) break;
  }
  return result;
}

// Forward log P equals the log of the sum over all state paths, for dense and sparse models.
TEST(Forward, MatchesBruteForceOverStatePaths) {
  std::mt19937_64 rng(7);
  for (int n = 1; n <= 4; ++n) {
    for (int m = 1; m <= 4; ++m) {
      const Hmm hmm = test::random_sparse_hmm(n, m, rng, n > 1 ? 0.3 : 0.0);
      for (int length = 1; length <= 6; ++length) {
        for (const Sequence& sequence : all_sequences(m, length)) {
          const double expected = std::log(test::brute_force_probability(hmm, sequence));
          EXPECT_TRUE(near_relative(log_likelihood(hmm, sequence), expected, 1e-12));
        }
      }
    }
  }
}

// P(O) summed over every O of length T is 1: the scaled recursion loses no mass.
TEST(Forward, ProbabilitiesOfAllSequencesSumToOne) {
  std::mt19937_64 rng(11);
  const Hmm hmm = test::random_sparse_hmm(3, 3, rng, 0.2);
  const auto sequences = all_sequences(3, 5);
  double total = 0.0;
  for (double lp : log_likelihoods(hmm, sequences)) total += std::exp(lp);
  EXPECT_NEAR(total, 1.0, 1e-12);
}

// Interleaved batch scoring is bit-identical to one-at-a-time scoring, for mixed lengths.
TEST(Forward, BatchEqualsSingleExactly) {
  std::mt19937_64 rng(3);
  const Hmm hmm = test::random_sparse_hmm(5, 4, rng, 0.2);
  std::vector<Sequence> sequences;
  for (int s = 0; s < 37; ++s) {
    sequences.push_back(sample(hmm, 1, 1 + static_cast<int>(rng() % 90), rng())[0].symbols);
  }
  sequences.push_back({});
  const std::vector<double> batch = log_likelihoods(hmm, sequences);
  for (std::size_t s = 0; s < sequences.size(); ++s) {
    EXPECT_EQ(batch[s], log_likelihood(hmm, sequences[s])) << "sequence " << s;
  }
  EXPECT_EQ(batch.back(), 0.0);
}

// Batch scoring on several threads gives the same bits as on one; threads < 1 is refused.
TEST(Forward, ThreadsDoNotChangeResults) {
  std::mt19937_64 rng(23);
  const Hmm hmm = test::random_sparse_hmm(4, 5, rng, 0.2);
  std::vector<Sequence> sequences;
  for (int s = 0; s < 300; ++s) {
    sequences.push_back(sample(hmm, 1, 1 + static_cast<int>(rng() % 60), rng())[0].symbols);
  }
  const std::vector<double> one = log_likelihoods(hmm, sequences, 1);
  EXPECT_EQ(log_likelihoods(hmm, sequences, 3), one);
  EXPECT_EQ(log_likelihoods(hmm, sequences), one);
  for (std::size_t s = 0; s < sequences.size(); s += 37) {
    EXPECT_EQ(one[s], log_likelihood(hmm, sequences[s]));
  }
  EXPECT_THROW(log_likelihoods(hmm, sequences, 0), std::invalid_argument);
}

// A sequence containing an impossible symbol scores -inf, never NaN, in batch and alone.
TEST(Forward, ImpossibleSequenceIsMinusInfinity) {
  const Hmm hmm(Eigen::Vector2d(1.0, 0.0), (Eigen::Matrix2d() << 1.0, 0.0, 0.0, 1.0).finished(),
                (Eigen::Matrix2d() << 1.0, 0.0, 0.0, 1.0).finished());
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(log_likelihood(hmm, {0, 0, 1}), -inf);
  EXPECT_EQ(log_likelihoods(hmm, {{0, 1}, {0}, {1}}), (std::vector<double>{-inf, 0.0, -inf}));
}

// A very long sequence does not underflow: log P equals the sum of per-step closed forms.
TEST(Forward, LongSequenceDoesNotUnderflow) {
  // One state, uniform over 4 symbols: log P = T log(1/4) exactly in closed form.
  const Hmm hmm(Eigen::VectorXd::Ones(1), Eigen::MatrixXd::Ones(1, 1),
                Eigen::MatrixXd::Constant(1, 4, 0.25));
  Sequence sequence(200000);
  for (std::size_t t = 0; t < sequence.size(); ++t) sequence[t] = static_cast<int>(t % 4);
  EXPECT_TRUE(near_relative(log_likelihood(hmm, sequence), 200000 * std::log(0.25), 1e-12));
}

// Out-of-range symbols are rejected with a message naming the sequence, position and range.
TEST(Forward, OutOfRangeSymbolThrows) {
  std::mt19937_64 rng(1);
  const Hmm hmm = test::random_sparse_hmm(2, 3, rng);
  try {
    log_likelihoods(hmm, {{0, 1}, {2, 3}});
    FAIL() << "expected std::out_of_range";
  } catch (const std::out_of_range& e) {
    EXPECT_STREQ(e.what(),
                 "sequence 1, position 1: symbol 3 is out of range, expected 0..2 (M = 3)");
  }
  EXPECT_THROW(viterbi(hmm, {-1}), std::out_of_range);
}

// Random sequences of mixed lengths, with empty ones among them.
std::vector<Sequence> mixed_batch(const Hmm& hmm, int count, std::mt19937_64& rng) {
  std::vector<Sequence> sequences;
  for (int s = 0; s < count; ++s) {
    const int length = s % 7 == 3 ? 0 : 1 + static_cast<int>(rng() % 90);
    sequences.push_back(sample(hmm, 1, length, rng())[0].symbols);
  }
  return sequences;
}

// A flat batch (one buffer and offsets) scores each sequence as log_likelihood() and the online
// filter do, bit for bit, on dense and sparse models and mixed lengths with empty sequences.
TEST(FlatBatch, EqualsScalarForwardExactly) {
  std::mt19937_64 rng(31);
  for (const double zeros : {0.0, 0.3}) {
    const Hmm hmm = test::random_sparse_hmm(6, 5, rng, zeros);
    const std::vector<Sequence> sequences = mixed_batch(hmm, 53, rng);
    const test::FlatBatch flat(sequences, 3);
    const std::vector<double> batch = log_likelihoods(hmm, flat.view());
    ASSERT_EQ(batch.size(), sequences.size());
    for (std::size_t s = 0; s < sequences.size(); ++s) {
      EXPECT_EQ(batch[s], log_likelihood(hmm, sequences[s])) << "sequence " << s;
      ForwardFilter filter(hmm);
      for (int symbol : sequences[s]) filter.observe(symbol);
      EXPECT_EQ(batch[s], filter.log_likelihood()) << "sequence " << s;
    }
    EXPECT_EQ(batch, log_likelihoods(hmm, sequences));
  }
}

// Impossible and empty sequences in a flat batch: -inf and 0, as log_likelihood() gives them.
TEST(FlatBatch, ImpossibleAndEmptySequences) {
  const Hmm hmm(Eigen::Vector2d(1.0, 0.0), (Eigen::Matrix2d() << 1.0, 0.0, 0.0, 1.0).finished(),
                (Eigen::Matrix2d() << 1.0, 0.0, 0.0, 1.0).finished());
  const std::vector<Sequence> sequences = {{0, 1}, {}, {0}, {1}, {}, {0, 0, 0}};
  const test::FlatBatch flat(sequences);
  const std::vector<double> batch = log_likelihoods(hmm, flat.view());
  ASSERT_EQ(batch.size(), sequences.size());
  for (std::size_t s = 0; s < sequences.size(); ++s) {
    EXPECT_EQ(batch[s], log_likelihood(hmm, sequences[s])) << "sequence " << s;
  }
  // Only empty sequences: every offset equal.
  const test::FlatBatch empties(std::vector<Sequence>(5), 2);
  EXPECT_EQ(log_likelihoods(hmm, empties.view()), std::vector<double>(5, 0.0));
}

// An empty batch gives no results; its offsets are not read.
TEST(FlatBatch, EmptyBatch) {
  std::mt19937_64 rng(2);
  const Hmm hmm = test::random_sparse_hmm(3, 4, rng);
  const test::FlatBatch flat({});
  EXPECT_TRUE(log_likelihoods(hmm, flat.view()).empty());
  EXPECT_TRUE(log_likelihoods(hmm, flat.view(), 4).empty());
  const SequenceBatch unread(static_cast<const int*>(nullptr),
                             static_cast<const std::size_t*>(nullptr), 0);
  EXPECT_TRUE(log_likelihoods(hmm, unread).empty());
  EXPECT_EQ(log_likelihoods(hmm, unread), log_likelihoods(hmm, std::vector<Sequence>{}));
}

// More threads than one give the same bits as one thread and as the vector overload, whatever
// the batch size (fewer blocks than threads included).
TEST(FlatBatch, ThreadsDoNotChangeResults) {
  std::mt19937_64 rng(41);
  const Hmm hmm = test::random_sparse_hmm(4, 6, rng, 0.2);
  for (const int count : {1, 7, 9, 300}) {
    const std::vector<Sequence> sequences = mixed_batch(hmm, count, rng);
    const test::FlatBatch flat(sequences, 1);
    const std::vector<double> one = log_likelihoods(hmm, flat.view(), 1);
    for (const int threads : {2, 3, 8}) {
      EXPECT_EQ(log_likelihoods(hmm, flat.view(), threads), one) << count << " on " << threads;
    }
    EXPECT_EQ(log_likelihoods(hmm, sequences, 3), one);
    for (std::size_t s = 0; s < sequences.size(); ++s) {
      EXPECT_EQ(one[s], log_likelihood(hmm, sequences[s])) << "sequence " << s;
    }
  }
  const test::FlatBatch flat({{0, 1}});
  EXPECT_THROW(log_likelihoods(hmm, flat.view(), 0), std::invalid_argument);
}

// An out-of-range symbol raises the vector overload's error, naming the same sequence and
// position; offsets that decrease are refused.
TEST(FlatBatch, OutOfRangeSymbolThrowsAsTheVectorOverload) {
  std::mt19937_64 rng(1);
  const Hmm hmm = test::random_sparse_hmm(2, 3, rng);
  const auto message_of = [&](const auto& sequences) -> std::string {
    try {
      log_likelihoods(hmm, sequences, 2);
    } catch (const std::out_of_range& e) {
      return e.what();
    }
    return "no exception";
  };
  for (const std::vector<Sequence>& sequences :
       {std::vector<Sequence>{{0, 1}, {2, 3}}, std::vector<Sequence>{{}, {0}, {1, 2, -1}},
        std::vector<Sequence>{{0}, {1}, {2}, {0, 1, 2, 1, 0, 5}}}) {
    const std::string expected = message_of(sequences);
    EXPECT_NE(expected, "no exception");
    EXPECT_EQ(message_of(test::FlatBatch(sequences, 2).view()), expected);
  }
  EXPECT_EQ(message_of(test::FlatBatch({{0, 1}, {2, 3}}).view()),
            "sequence 1, position 1: symbol 3 is out of range, expected 0..2 (M = 3)");

  const std::vector<int> symbols = {0, 1, 2, 0};
  const std::vector<std::size_t> offsets = {0, 3, 2};
  EXPECT_THROW(log_likelihoods(hmm, SequenceBatch(symbols.data(), offsets.data(), 2)),
               std::invalid_argument);
}

// Viterbi finds the maximum over all state paths (brute force) and breaks ties to the lowest index.
TEST(Viterbi, MatchesBruteForceAndBreaksTiesLow) {
  std::mt19937_64 rng(5);
  for (int trial = 0; trial < 30; ++trial) {
    const int n = 1 + trial % 4;
    const Hmm hmm = test::random_sparse_hmm(n, 3, rng, 0.2);
    const Sequence sequence = sample(hmm, 1, 5, rng())[0].symbols;
    std::vector<int> best_path;
    double best = -std::numeric_limits<double>::infinity();
    int paths = 1;
    for (std::size_t t = 0; t < sequence.size(); ++t) paths *= n;
    for (int code = 0; code < paths; ++code) {
      std::vector<int> path(sequence.size());
      for (std::size_t t = sequence.size(), rest = code; t-- > 0; rest /= n) path[t] = rest % n;
      double lp = std::log(hmm.pi()(path[0])) + std::log(hmm.B()(path[0], sequence[0]));
      for (std::size_t t = 1; t < sequence.size(); ++t) {
        lp += std::log(hmm.A()(path[t - 1], path[t])) + std::log(hmm.B()(path[t], sequence[t]));
      }
      if (lp > best + 1e-12) {
        best = lp;
        best_path = path;
      }
    }
    const ViterbiResult result = viterbi(hmm, sequence);
    EXPECT_TRUE(near_relative(result.log_probability, best, 1e-12));
    EXPECT_EQ(result.path, best_path) << "trial " << trial;
  }
  // Fully symmetric model: every path ties, so the all-zero path wins.
  const Hmm symmetric(Eigen::VectorXd::Constant(3, 1.0 / 3),
                      Eigen::MatrixXd::Constant(3, 3, 1.0 / 3),
                      Eigen::MatrixXd::Constant(3, 2, 0.5));
  EXPECT_EQ(viterbi(symmetric, {0, 1, 1, 0}).path, (std::vector<int>{0, 0, 0, 0}));
}

// An impossible sequence has no Viterbi path and all-zero posteriors (never NaN).
TEST(Viterbi, ImpossibleSequenceHasNoPath) {
  Eigen::MatrixXd B(2, 3);
  B << 0.5, 0.5, 0.0, 0.5, 0.5, 0.0;  // symbol 2 is never emitted
  const Hmm hmm(Eigen::Vector2d(0.5, 0.5), Eigen::Matrix2d::Constant(0.5), B);
  const ViterbiResult result = viterbi(hmm, {0, 2, 1});
  EXPECT_TRUE(result.path.empty());
  EXPECT_EQ(result.log_probability, -std::numeric_limits<double>::infinity());
  const Eigen::MatrixXd gamma = posterior_states(hmm, {0, 2, 1});
  EXPECT_EQ(gamma, Eigen::MatrixXd::Zero(3, 2));
  EXPECT_EQ(posterior_decode(gamma), (std::vector<int>{-1, -1, -1}));
  EXPECT_EQ(posterior_states(hmm, {}).rows(), 0);
  EXPECT_TRUE(viterbi(hmm, {}).path.empty());
}

// The k-step prediction equals ratios of brute-force joint probabilities; steps < 0 is refused.
TEST(Predict, KStepDistributionMatchesBruteForce) {
  std::mt19937_64 rng(19);
  const Hmm hmm = test::random_sparse_hmm(3, 3, rng, 0.2);
  const Sequence observed = sample(hmm, 1, 3, 5)[0].symbols;
  const Eigen::MatrixXd predicted = predict_symbols(hmm, observed, 3);
  ASSERT_EQ(predicted.rows(), 3);
  const double joint = test::brute_force_probability(hmm, observed);
  for (int k = 1; k <= 3; ++k) {
    // P(O_{t+k} = o | O_1..t) = Σ over the k-1 symbols between of P(O_1..t, ..., o) / P(O_1..t).
    for (int o = 0; o < 3; ++o) {
      double total = 0.0;
      for (const Sequence& middle : all_sequences(3, k - 1)) {
        Sequence extended = observed;
        if (k > 1) extended.insert(extended.end(), middle.begin(), middle.end());
        extended.push_back(o);
        total += test::brute_force_probability(hmm, extended);
        if (k == 1) break;
      }
      EXPECT_NEAR(predicted(k - 1, o), total / joint, 1e-12) << "k " << k << " o " << o;
    }
    EXPECT_NEAR(predicted.row(k - 1).sum(), 1.0, 1e-12);
  }
  // Before any observation the first step is π·B.
  EXPECT_LT(
      (predict_symbols(hmm, {}, 1).row(0) - hmm.pi().transpose() * hmm.B()).cwiseAbs().maxCoeff(),
      1e-15);
  EXPECT_THROW(predict_symbols(hmm, observed, -1), std::invalid_argument);
  EXPECT_EQ(predict_symbols(hmm, observed, 0).rows(), 0);
}

// Posterior state probabilities equal brute-force marginals over state paths, for every
// sequence of length 1..5 over a 3-state model with structural zeros.
TEST(Posterior, MatchesBruteForceMarginals) {
  std::mt19937_64 rng(9);
  const Hmm hmm = test::random_sparse_hmm(3, 3, rng, 0.2);
  for (int length = 1; length <= 5; ++length) {
    for (const Sequence& sequence : all_sequences(3, length)) {
      const Eigen::MatrixXd gamma = posterior_states(hmm, sequence);
      const double total = test::brute_force_probability(hmm, sequence);
      for (std::size_t t = 0; t < sequence.size(); ++t) {
        for (int state = 0; state < 3; ++state) {
          // P(q_t = state, O) by enumerating paths through `state` at t.
          std::vector<int> path(sequence.size(), 0);
          double through = 0.0;
          while (true) {
            if (path[t] == state) {
              double p = hmm.pi()(path[0]) * hmm.B()(path[0], sequence[0]);
              for (std::size_t u = 1; u < sequence.size(); ++u) {
                p *= hmm.A()(path[u - 1], path[u]) * hmm.B()(path[u], sequence[u]);
              }
              through += p;
            }
            std::size_t k = 0;
            while (k < sequence.size() && ++path[k] == 3) path[k++] = 0;
            if (k == sequence.size()) break;
          }
          EXPECT_NEAR(gamma(static_cast<int>(t), state), total > 0.0 ? through / total : 0.0,
                      1e-12);
        }
      }
    }
  }
}

// Sampling is reproducible from the seed, differs across seeds, and follows B's frequencies.
TEST(Sample, SeededAndDistributedAsTheModel) {
  const Hmm hmm(Eigen::Vector2d(1.0, 0.0), (Eigen::Matrix2d() << 0.0, 1.0, 1.0, 0.0).finished(),
                (Eigen::Matrix2d() << 0.25, 0.75, 1.0, 0.0).finished());
  const auto first = sample(hmm, 200, 50, 42);
  const auto again = sample(hmm, 200, 50, 42);
  const auto other = sample(hmm, 200, 50, 43);
  int ones_in_state0 = 0, visits_state0 = 0;
  for (std::size_t s = 0; s < first.size(); ++s) {
    EXPECT_EQ(first[s].symbols, again[s].symbols);
    for (std::size_t t = 0; t < 50; ++t) {
      EXPECT_EQ(first[s].states[t], static_cast<int>(t % 2));  // A alternates deterministically
      if (first[s].states[t] == 0) {
        ++visits_state0;
        ones_in_state0 += first[s].symbols[t];
      } else {
        EXPECT_EQ(first[s].symbols[t], 0);
      }
    }
  }
  EXPECT_NE(first[0].symbols, other[0].symbols);
  EXPECT_NEAR(static_cast<double>(ones_in_state0) / visits_state0, 0.75, 0.02);
}

}  // namespace
}  // namespace augur
