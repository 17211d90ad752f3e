// test_support.hpp: shared helpers for the core tests (reading tests/data, random models, brute
// force).
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "augur/core/algorithms.hpp"
#include "augur/core/hmm.hpp"
#include "augur/core/model.hpp"

namespace augur::test {

inline constexpr double kMinusInfinity = -std::numeric_limits<double>::infinity();

/// x and y are the same double, bit for bit (unlike ==, which takes -0.0 for 0.0 and never
/// matches NaN).
inline bool same_bits(double x, double y) {
  std::uint64_t a = 0;
  std::uint64_t b = 0;
  std::memcpy(&a, &x, sizeof a);
  std::memcpy(&b, &y, sizeof b);
  return a == b;
}

/// `count` sequences for the lane kernels' tests: lengths 0, 1, then 1..max_length; half drawn
/// from the model, half uniform symbols (which make some sequences impossible under a sparse
/// model, and use its rare symbols often).
inline std::vector<Sequence> lane_test_sequences(const Hmm& hmm, std::mt19937_64& rng, int count,
                                                 int max_length = 90) {
  std::vector<Sequence> sequences;
  for (int s = 0; s < count; ++s) {
    const int length = s == 0 ? 0 : s == 1 ? 1 : 1 + static_cast<int>(rng() % max_length);
    if (s % 2 == 0 && length > 0) {
      sequences.push_back(sample(hmm, 1, length, rng())[0].symbols);
    } else {
      Sequence uniform(static_cast<std::size_t>(length));
      for (int& symbol : uniform) symbol = static_cast<int>(rng() % hmm.num_symbols());
      sequences.push_back(uniform);
    }
  }
  return sequences;
}

/// Symbols of probability about 1e-200 in every state: scales far below
/// ScaleAccumulator::kFlushBelow (1e-150), while α̂ (the ratios between states) stays in the
/// linear range. For the lane kernels' product-closing.
inline Hmm rare_symbol_hmm() {
  Eigen::VectorXd pi = Eigen::VectorXd::Constant(3, 1.0 / 3.0);
  Eigen::MatrixXd A(3, 3);
  A << 0.8, 0.1, 0.1, 0.2, 0.6, 0.2, 0.3, 0.3, 0.4;
  Eigen::MatrixXd B(3, 4);
  B << 0.5, 0.5, 1e-200, 3e-190, 0.3, 0.7, 2e-200, 1e-190, 0.6, 0.4, 5e-201, 2e-190;
  return Hmm(pi, A, B);
}

/// One transition of 1e-250 (a_01): under the old global floor (1e-280 / (min a · min b)) every
/// α̂ below about 1e-30 left the linear range; under the per-state floors the model stays linear.
inline Hmm hmm_with_a_tiny_transition() {
  Eigen::VectorXd pi(3);
  pi << 0.5, 0.5, 0.0;
  Eigen::MatrixXd A(3, 3);
  A << 1.0 - 1e-250, 1e-250, 0.0, 0.0, 0.9, 0.1, 0.1, 0.0, 0.9;
  Eigen::MatrixXd B(3, 3);
  B << 0.6, 0.3, 0.1, 0.1, 0.3, 0.6, 0.3, 0.4, 0.3;
  return Hmm(pi, A, B);
}

/// State 1 is entered from state 0 at 1e-290 and emits symbol 0 at 1e-6, so after a run of 0s its
/// probability is about 1e-296, below the linear range (1e-280) for real: many sequences leave
/// the linear range, and the lane kernels must flag them.
inline Hmm hmm_leaving_the_linear_range() {
  Eigen::VectorXd pi(3);
  pi << 0.5, 0.5, 0.0;
  Eigen::MatrixXd A(3, 3);
  A << 1.0 - 1e-290, 1e-290, 0.0, 0.0, 0.9, 0.1, 0.1, 0.0, 0.9;
  Eigen::MatrixXd B(3, 3);
  B << 0.999, 0.0005, 0.0005, 1e-6, 0.5, 0.5 - 1e-6, 0.3, 0.4, 0.3;
  return Hmm(pi, A, B);
}

inline std::string data_path(const std::string& relative) {
  return std::string(AUGUR_TEST_DATA_DIR) + "/" + relative;
}

inline nlohmann::json read_json(const std::string& relative) {
  std::ifstream in(data_path(relative));
  EXPECT_TRUE(in.good()) << "cannot open " << data_path(relative);
  return nlohmann::json::parse(in);
}

inline std::vector<Sequence> read_sequences(const std::string& relative) {
  return read_json(relative).get<std::vector<Sequence>>();
}

/// Sequences copied one after another into one buffer, with the offsets of a SequenceBatch.
/// `lead` symbols of padding come first, so that the first sequence does not start at offset 0.
struct FlatBatch {
  explicit FlatBatch(const std::vector<Sequence>& sequences, std::size_t lead = 0)
      : symbols(lead, -1), offsets{lead} {
    for (const Sequence& sequence : sequences) {
      symbols.insert(symbols.end(), sequence.begin(), sequence.end());
      offsets.push_back(symbols.size());
    }
  }
  SequenceBatch view() const { return {symbols.data(), offsets.data(), offsets.size() - 1}; }
  std::vector<int> symbols;
  std::vector<std::size_t> offsets;
};

/// |actual - expected| <= relative * |expected| + absolute; -inf equals -inf.
inline ::testing::AssertionResult near_relative(double actual, double expected,
                                                double relative = 1e-12, double absolute = 1e-15) {
  if (std::isinf(expected) && actual == expected) return ::testing::AssertionSuccess();
  if (std::abs(actual - expected) <= relative * std::abs(expected) + absolute) {
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure() << "actual " << actual << " differs from expected "
                                       << expected << " by " << std::abs(actual - expected);
}

/// A random HMM with about `zero_fraction` of the entries set to 0 (structural zeros), every row
/// keeping at least one positive entry.
inline Hmm random_sparse_hmm(int n, int m, std::mt19937_64& rng, double zero_fraction = 0.0) {
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  auto row = [&](int size) {
    Eigen::VectorXd values(size);
    for (int k = 0; k < size; ++k)
      values(k) = uniform(rng) < zero_fraction ? 0.0 : uniform(rng) + 0.05;
    if (values.sum() == 0.0) values(static_cast<int>(rng() % size)) = 1.0;
    return Eigen::VectorXd(values / values.sum());
  };
  Eigen::VectorXd pi = row(n);
  Eigen::MatrixXd A(n, n), B(n, m);
  for (int i = 0; i < n; ++i) {
    A.row(i) = row(n).transpose();
    B.row(i) = row(m).transpose();
  }
  return Hmm(pi, A, B);
}

/// P(O | λ) by summing over every state path: O(N^T), for small cases only.
inline double brute_force_probability(const Hmm& hmm, const Sequence& sequence) {
  const int n = hmm.num_states();
  const std::size_t length = sequence.size();
  std::vector<int> path(length, 0);
  double total = 0.0;
  while (true) {
    double p = hmm.pi()(path[0]) * hmm.B()(path[0], sequence[0]);
    for (std::size_t t = 1; t < length; ++t) {
      p *= hmm.A()(path[t - 1], path[t]) * hmm.B()(path[t], sequence[t]);
    }
    total += p;
    std::size_t k = 0;
    while (k < length && ++path[k] == n) path[k++] = 0;
    if (k == length) break;
  }
  return total;
}

/// A model that needs log space: state 1 is entered only at the second step, through a_01 =
/// 1e-300, and emits symbol 1 at 1e-20, so after 0, 1 its probability is 1e-320 (subnormal in
/// linear arithmetic) and after a second 1 it is 1e-340, below every double; symbol 2 is emitted
/// by state 1 alone. Every step after the first of 0, 1, 1, 2 runs in log space.
inline Hmm log_space_hmm() {
  Eigen::VectorXd pi(3);
  pi << 1.0, 0.0, 0.0;
  Eigen::MatrixXd A(3, 3);
  A << 0.0, 1e-300, 1.0 - 1e-300, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0;
  Eigen::MatrixXd B(3, 3);
  B << 1.0, 0.0, 0.0, 0.0, 1e-20, 1.0 - 1e-20, 0.0, 1.0, 0.0;
  return Hmm(pi, A, B);
}

}  // namespace augur::test
