// baum_welch_bits.cpp: prints Baum-Welch's trained parameters in hex (%a) for N = 3, 5, 8, 11 and
// 20 over sequence lengths 0 to 60, so that two builds of core can be compared bit for bit by
// diffing their outputs (a change to the lane kernels that claims the same bits must print the
// same text).
#include <cstdint>
#include <cstdio>
#include <optional>
#include <vector>

#include "augur/core/algorithms.hpp"
#include "augur/core/baum_welch.hpp"
#include "augur/core/error.hpp"
#include "augur/core/hmm.hpp"
#include "sampled_symbols.hpp"

namespace {

constexpr int kSymbols = 6;
constexpr int kSequencesPerRun = 37;  // two full blocks of 16 lanes and a partial one

void print_result(const char* label, int states, int length, const augur::Hmm& initial,
                  const std::vector<augur::Sequence>& sequences,
                  const augur::BaumWelchOptions& options) {
  std::optional<augur::BaumWelchResult> trained;
  try {
    trained = augur::baum_welch(initial, sequences, options);
  } catch (const augur::Error& error) {  // e.g. only empty sequences
    std::printf("%s N=%d length=%d error: %s\n", label, states, length, error.what());
    return;
  }
  const augur::BaumWelchResult& result = *trained;
  std::printf("%s N=%d length=%d iterations=%d skipped=%zu\n", label, states, length,
              result.iterations, result.skipped_sequences.size());
  for (double log_likelihood : result.loglik_history) std::printf(" L %a\n", log_likelihood);
  const augur::Hmm& model = result.model;
  for (int i = 0; i < states; ++i) std::printf(" pi %a\n", model.pi()(i));
  for (int i = 0; i < states; ++i) {
    for (int j = 0; j < states; ++j) std::printf(" A %a\n", model.A()(i, j));
  }
  for (int i = 0; i < states; ++i) {
    for (int k = 0; k < kSymbols; ++k) std::printf(" B %a\n", model.B()(i, k));
  }
}

using augur::bench::sample_symbols;

/// `model` with a_ij = 0 outside j - i in {0, 1, 2} (mod N) and b_j(k) = 0 where j + k is
/// divisible by 3 (each row renormalised; every row keeps at least one entry).
augur::Hmm banded_model(const augur::Hmm& model) {
  const int states = model.num_states();
  Eigen::MatrixXd A = model.A();
  Eigen::MatrixXd B = model.B();
  for (int i = 0; i < states; ++i) {
    for (int j = 0; j < states; ++j) {
      const int ahead = (j - i + states) % states;
      if (ahead > 2) A(i, j) = 0.0;
    }
    A.row(i) /= A.row(i).sum();
    for (int k = 0; k < kSymbols; ++k) {
      if ((i + k) % 3 == 0) B(i, k) = 0.0;
    }
    B.row(i) /= B.row(i).sum();
  }
  return augur::Hmm(model.pi(), A, B);
}

}  // namespace

int main() {
  augur::BaumWelchOptions options;
  options.max_iterations = 3;
  options.tolerance = 0.0;
  for (int states : {3, 5, 8, 11, 20}) {  // 20: the general kernel (N > 16)
    const augur::Hmm truth = augur::random_hmm(states, kSymbols, 100 + states);
    const augur::Hmm initial = augur::random_hmm(states, kSymbols, 200 + states);
    // Every sequence of one length.
    for (int length = 0; length <= 60; ++length) {
      const std::vector<augur::Sequence> sequences =
          sample_symbols(truth, kSequencesPerRun, length, 300 + length);
      print_result("equal", states, length, initial, sequences, options);
    }
    // Lengths 0 to 60 mixed in one set (lanes of different lengths), with weights.
    std::vector<augur::Sequence> mixed;
    augur::BaumWelchOptions weighted = options;
    for (int length = 0; length <= 60; ++length) {
      mixed.push_back(sample_symbols(truth, 1, length, 400 + length).front());
      weighted.weights.push_back(0.5 + (length % 4));
    }
    print_result("mixed", states, 60, initial, mixed, options);
    print_result("weighted", states, 60, initial, mixed, weighted);
    // A banded initial model (structural zeros in A and B: α̂ and β̂ with zeros in them).
    const augur::Hmm banded = banded_model(initial);
    print_result("banded", states, 60, banded, mixed, options);
  }
  return 0;
}
