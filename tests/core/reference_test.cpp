// reference_test.cpp: every case in tests/data/hmm (GHMM, pomegranate and numpy agree on them).
#include <gtest/gtest.h>

#include "augur/core/algorithms.hpp"
#include "augur/core/baum_welch.hpp"
#include "augur/core/forward_filter.hpp"
#include "augur/core/json_numbers.hpp"
#include "test_support.hpp"

namespace augur {
namespace {

using test::near_relative;

class ReferenceCase : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    const std::string dir = "hmm/" + GetParam() + "/";
    hmm_.emplace(hmm_from_json(test::read_json(dir + "model.json"), dir + "model.json"));
    sequences_ = test::read_sequences(dir + "seqs.json");
    expected_ = test::read_json(dir + "expected.json");
  }
  std::optional<Hmm> hmm_;
  std::vector<Sequence> sequences_;
  nlohmann::json expected_;
};

// Batch forward log-likelihoods match the reference within 1e-9 relative.
TEST_P(ReferenceCase, LogLikelihoodMatches) {
  const std::vector<double> batch = log_likelihoods(*hmm_, sequences_);
  ASSERT_EQ(batch.size(), expected_["loglik"].size());
  for (std::size_t s = 0; s < sequences_.size(); ++s) {
    const double expected = number_or_neg_inf(expected_["loglik"][s]);
    EXPECT_TRUE(near_relative(batch[s], expected)) << "sequence " << s;
    EXPECT_TRUE(near_relative(log_likelihood(*hmm_, sequences_[s]), expected)) << "sequence " << s;
  }
}

// Viterbi paths are identical and their log-probabilities match within 1e-9 relative.
TEST_P(ReferenceCase, ViterbiMatches) {
  for (std::size_t s = 0; s < sequences_.size(); ++s) {
    const auto& expected = expected_["viterbi"][s];
    const ViterbiResult result = viterbi(*hmm_, sequences_[s]);
    EXPECT_EQ(result.path, expected["path"].get<std::vector<int>>()) << "sequence " << s;
    EXPECT_TRUE(near_relative(result.log_probability, number_or_neg_inf(expected["logp"])))
        << "sequence " << s;
  }
}

// After exactly n Baum-Welch iterations, π, A, B and the history L_0..L_n match the reference.
TEST_P(ReferenceCase, BaumWelchMatches) {
  for (auto it = expected_["bw"].begin(); it != expected_["bw"].end(); ++it) {
    const int iterations = std::stoi(it.key());
    BaumWelchOptions options;
    options.max_iterations = iterations;
    const BaumWelchResult result = baum_welch(*hmm_, sequences_, options);
    EXPECT_EQ(result.iterations, iterations);
    const Hmm expected = hmm_from_json(it.value(), "expected", "", {"loglik_history"});
    for (int i = 0; i < expected.num_states(); ++i) {
      EXPECT_TRUE(near_relative(result.model.pi()(i), expected.pi()(i)))
          << "n=" << iterations << " pi " << i;
      for (int j = 0; j < expected.num_states(); ++j) {
        EXPECT_TRUE(near_relative(result.model.A()(i, j), expected.A()(i, j)))
            << "n=" << iterations << " A " << i << "," << j;
      }
      for (int k = 0; k < expected.num_symbols(); ++k) {
        EXPECT_TRUE(near_relative(result.model.B()(i, k), expected.B()(i, k)))
            << "n=" << iterations << " B " << i << "," << k;
      }
    }
    const auto history = it.value()["loglik_history"];
    ASSERT_EQ(result.loglik_history.size(), history.size()) << "n=" << iterations;
    for (std::size_t k = 0; k < history.size(); ++k) {
      EXPECT_TRUE(near_relative(result.loglik_history[k], number_or_neg_inf(history[k])))
          << "n=" << iterations << " L_" << k;
    }
  }
}

// The same Baum-Welch run on 3 threads gives bit-identical parameters. The data is repeated to
// well over 3 chunks of 32 sequences, so every worker has chunks to take.
TEST_P(ReferenceCase, BaumWelchThreadsDoNotChangeResult) {
  std::vector<Sequence> data;
  while (data.size() < 400) data.insert(data.end(), sequences_.begin(), sequences_.end());
  BaumWelchOptions options;
  options.max_iterations = 5;
  const BaumWelchResult single = baum_welch(*hmm_, data, options);
  options.threads = 3;
  const BaumWelchResult threaded = baum_welch(*hmm_, data, options);
  EXPECT_EQ(single.model.pi(), threaded.model.pi());
  EXPECT_EQ(single.model.A(), threaded.model.A());
  EXPECT_EQ(single.model.B(), threaded.model.B());
  EXPECT_EQ(single.loglik_history, threaded.loglik_history);
}

INSTANTIATE_TEST_SUITE_P(Hmm, ReferenceCase,
                         ::testing::Values("tiny_n2_m3", "rand_n4_m6_varlen", "sparse_n5_m4"));

}  // namespace
}  // namespace augur
