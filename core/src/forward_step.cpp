// forward_step.cpp: the kernel tables and the symbol range check.
#include "forward_step.hpp"

#include <stdexcept>
#include <string>

namespace augur::detail {

ForwardTables::ForwardTables(const Hmm& hmm)
    : num_states(hmm.num_states()),
      num_symbols(hmm.num_symbols()),
      pi(hmm.pi().data(), hmm.pi().data() + hmm.num_states()),
      A(static_cast<std::size_t>(num_states) * num_states),
      BT(static_cast<std::size_t>(num_symbols) * num_states) {
  for (int i = 0; i < num_states; ++i) {
    for (int j = 0; j < num_states; ++j) A[i * num_states + j] = hmm.A()(i, j);
    for (int o = 0; o < num_symbols; ++o) BT[o * num_states + i] = hmm.B()(i, o);
  }
}

void check_symbol(int symbol, int num_symbols) {
  if (symbol < 0 || symbol >= num_symbols) {
    throw std::out_of_range("symbol " + std::to_string(symbol) + " is out of range, expected 0.." +
                            std::to_string(num_symbols - 1) + " (M = " +
                            std::to_string(num_symbols) + ")");
  }
}

}  // namespace augur::detail

namespace augur::detail {

// Cloned for AVX2 where the CPU has it (FMA stays off: see core/CMakeLists.txt).
__attribute__((target_clones("avx2", "default"))) bool forward_backward(
    const ForwardTables& tables, const std::vector<int>& sequence,
                      std::vector<double>& alpha, std::vector<double>& beta,
                      std::vector<double>& scale) {
  const int n = tables.num_states;
  const std::size_t length = sequence.size();
  if (length == 0) return false;
  alpha.resize(length * n);
  beta.resize(length * n);
  scale.resize(length);
  scale[0] = forward_first(tables, sequence[0], alpha.data());
  if (scale[0] <= 0.0) return false;
  for (std::size_t t = 1; t < length; ++t) {
    scale[t] = forward_next(tables, alpha.data() + (t - 1) * n, sequence[t], alpha.data() + t * n);
    if (scale[t] <= 0.0) return false;
  }
  // β̂_T = 1; β̂_t(i) = Σ_j a_ij b_j(O_{t+1}) β̂_{t+1}(j) / c_{t+1} (Rabiner eq. 25, scaled).
  double* last = beta.data() + (length - 1) * n;
  for (int i = 0; i < n; ++i) last[i] = 1.0;
  const double* a = tables.A.data();
  for (std::size_t t = length - 1; t-- > 0;) {
    const double* b = tables.emission(sequence[t + 1]);
    const double* beta_next = beta.data() + (t + 1) * n;
    double* beta_now = beta.data() + t * n;
    const double inverse_scale = 1.0 / scale[t + 1];
    for (int i = 0; i < n; ++i) {
      double sum = 0.0;
      for (int j = 0; j < n; ++j) sum += a[i * n + j] * b[j] * beta_next[j];
      beta_now[i] = sum * inverse_scale;
    }
  }
  return true;
}

namespace {
// "position T: symbol S is out of range, expected 0..M-1 (M = M)" when a symbol is outside [0, M).
void check_symbols_of(const std::vector<int>& sequence, int num_symbols, const std::string& prefix) {
  for (std::size_t t = 0; t < sequence.size(); ++t) {
    const int symbol = sequence[t];
    if (symbol < 0 || symbol >= num_symbols) {
      throw std::out_of_range(prefix + "position " + std::to_string(t) + ": symbol " +
                              std::to_string(symbol) + " is out of range, expected 0.." +
                              std::to_string(num_symbols - 1) + " (M = " +
                              std::to_string(num_symbols) + ")");
    }
  }
}
}  // namespace

void check_sequences(const std::vector<std::vector<int>>& sequences, int num_symbols) {
  for (std::size_t s = 0; s < sequences.size(); ++s) {
    check_symbols_of(sequences[s], num_symbols, "sequence " + std::to_string(s) + ", ");
  }
}

void check_sequence(const std::vector<int>& sequence, int num_symbols) {
  check_symbols_of(sequence, num_symbols, "");
}

}  // namespace augur::detail
