// forward_step.cpp: the kernel tables and the symbol range check.
#include "forward_step.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

namespace augur::detail {

namespace {
double log_or_minus_infinity(double p) {
  return p > 0.0 ? std::log(p) : -std::numeric_limits<double>::infinity();
}
}  // namespace

ForwardTables::ForwardTables(const Hmm& hmm)
    : num_states(hmm.num_states()),
      num_symbols(hmm.num_symbols()),
      pi(hmm.pi().data(), hmm.pi().data() + hmm.num_states()),
      A(static_cast<std::size_t>(num_states) * num_states),
      padded_states((num_states + kBlock - 1) / kBlock * kBlock),
      A_padded(static_cast<std::size_t>(num_states) * padded_states, 0.0),
      AT_padded(static_cast<std::size_t>(num_states) * padded_states, 0.0),
      BT(static_cast<std::size_t>(num_symbols) * num_states) {
  for (int i = 0; i < num_states; ++i) {
    for (int j = 0; j < num_states; ++j) {
      A[i * num_states + j] = hmm.A()(i, j);
      A_padded[i * padded_states + j] = hmm.A()(i, j);
      AT_padded[j * padded_states + i] = hmm.A()(i, j);
    }
    for (int o = 0; o < num_symbols; ++o) BT[o * num_states + i] = hmm.B()(i, o);
  }
  auto logs = [](const std::vector<double>& values) {
    std::vector<double> result(values.size());
    for (std::size_t k = 0; k < values.size(); ++k) result[k] = log_or_minus_infinity(values[k]);
    return result;
  };
  log_pi = logs(pi);
  log_A = logs(A);
  log_BT = logs(BT);
  // Computed in log space: the product of two tiny probabilities may itself underflow.
  const double minus_infinity = -std::numeric_limits<double>::infinity();
  std::vector<double> log_smallest_b(num_states, std::numeric_limits<double>::infinity());
  for (int j = 0; j < num_states; ++j) {
    for (int o = 0; o < num_symbols; ++o) {
      const double log_b = log_BT[o * num_states + j];
      if (log_b > minus_infinity) log_smallest_b[j] = std::min(log_smallest_b[j], log_b);
    }
  }
  state_floor.resize(num_states);
  log_state_floor.resize(num_states);
  for (int i = 0; i < num_states; ++i) {
    double log_smallest_term = std::numeric_limits<double>::infinity();
    for (int j = 0; j < num_states; ++j) {
      const double log_a = log_A[i * num_states + j];
      if (log_a > minus_infinity) {
        log_smallest_term = std::min(log_smallest_term, log_a + log_smallest_b[j]);
      }
    }
    log_state_floor[i] = std::log(kPositiveTerm) - log_smallest_term;
    state_floor[i] = std::exp(log_state_floor[i]);
  }
  floors_apply = false;
  for (int i = 0; i < num_states; ++i) floors_apply = floors_apply || state_floor[i] > kSafeProduct;
  first_step_linear.resize(num_symbols);
  const double log_least_first = std::log(4.0 * kSafeProduct);
  for (int o = 0; o < num_symbols; ++o) {
    bool linear = true;
    for (int j = 0; j < num_states; ++j) {
      const double log_term = log_pi[j] + log_BT[o * num_states + j];
      if (log_term > minus_infinity && log_term < log_least_first) linear = false;
    }
    first_step_linear[o] = linear;
  }
}

void check_symbol(int symbol, int num_symbols) {
  if (symbol < 0 || symbol >= num_symbols) {
    throw std::out_of_range("symbol " + std::to_string(symbol) + " is out of range, expected 0.." +
                            std::to_string(num_symbols - 1) +
                            " (M = " + std::to_string(num_symbols) + ")");
  }
}

}  // namespace augur::detail

namespace augur::detail {

namespace {

constexpr double kMinusInfinity = -std::numeric_limits<double>::infinity();

// The scaled recursion, when every step is in the safe range; returns false when it is not (the
// caller then runs log_posteriors). Sets log_p to -inf for an impossible sequence.
//
// The backward pass is fused with γ and ξ: with w_j = b_j(O_{t+1}) β̂_{t+1}(j) and
// p_ij = a_ij w_j, β̂_t(i) = Σ_j p_ij / c_{t+1} and ξ_t(i, j) = α̂_t(i) p_ij / c_{t+1}, so one
// pass over (j, i) serves both; i is innermost (A read transposed, ξ accumulated transposed) so
// that it vectorises. Only two rows of β̂ are kept. Where α̂_t(i) = 0, β̂_t(i) is set to 0 (the
// masking rule, see the header; the unmasked value may overflow, and is never multiplied), and
// the ξ terms of row i are 0 · p_ij = 0 because every p_ij is finite.
__attribute__((always_inline)) inline bool linear_posteriors(
    const ForwardTables& tables, const std::vector<int>& sequence, PosteriorWork& work,
    std::vector<double>& gamma, double* xi_sum, double weight, double& log_p) {
  const int n = tables.num_states;
  const std::size_t length = sequence.size();
  if (!tables.first_step_linear[sequence[0]]) return false;
  double* alpha = work.alpha.data();
  double* scale = work.scale.data();
  ScaleAccumulator log_scale;
  for (std::size_t t = 0; t < length; ++t) {
    bool in_range = false;
    scale[t] =
        t == 0 ? forward_first(tables, sequence[0], alpha, in_range)
               : forward_next(tables, alpha + (t - 1) * n, sequence[t], alpha + t * n, in_range);
    if (!in_range) return false;
    if (scale[t] <= 0.0) {
      log_p = kMinusInfinity;
      return true;  // in the safe range, a zero scale is a real zero
    }
    log_scale.add(scale[t]);
  }
  log_p = log_scale.total();
  // Blocks of four states i: β̂ sums, weight · α̂_t(i) / c_{t+1} and ξ, padded with zeros.
  const int stride = tables.padded_states;
  double* beta_next = work.beta.data();   // β̂_{t+1}
  double* beta_now = beta_next + stride;  // β̂_t, unmasked sums first
  double* from = work.terms.data();
  double* xi_t = work.xi_transposed.data();  // xi_t[j*P + i] = Σ_t ξ_t(i, j)
  if (xi_sum != nullptr) std::fill(xi_t, xi_t + static_cast<std::size_t>(n) * stride, 0.0);
  std::fill(beta_next, beta_next + 2 * stride, 0.0);
  std::fill(from, from + stride, 0.0);
  const double* last_alpha = alpha + (length - 1) * n;
  for (int i = 0; i < n; ++i) {
    beta_next[i] = last_alpha[i] > 0.0 ? 1.0 : 0.0;  // β̂_T = 1 (masked)
    gamma[(length - 1) * n + i] = last_alpha[i] * beta_next[i];
  }
  const double* at = tables.AT_padded.data();
  for (std::size_t t = length - 1; t-- > 0;) {
    const double* b = tables.emission(sequence[t + 1]);
    const double* alpha_now = alpha + t * n;
    const double inverse_scale = 1.0 / scale[t + 1];
    const double weighted_inverse = weight * inverse_scale;
    for (int i = 0; i < n; ++i) from[i] = alpha_now[i] * weighted_inverse;
    for (int block = 0; block < n; block += kBlock) {
      Block sum = {0.0, 0.0, 0.0, 0.0};
      const Block from_block = block_at(from + block);
      for (int j = 0; j < n; ++j) {
        const double w = b[j] * beta_next[j];
        if (w == 0.0) continue;  // every p_ij of this column is 0
        const Block p = block_at(at + j * stride + block) * w;
        sum += p;
        if (xi_sum != nullptr) {
          block_at(xi_t + j * stride + block) += from_block * p;
        }
      }
      block_at(beta_now + block) = sum;
    }
    double* gamma_now = gamma.data() + t * n;
    for (int i = 0; i < n; ++i) {
      beta_now[i] = alpha_now[i] > 0.0 ? beta_now[i] * inverse_scale : 0.0;
      gamma_now[i] = alpha_now[i] * beta_now[i];
    }
    std::swap(beta_now, beta_next);
  }
  if (xi_sum != nullptr) {
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) xi_sum[i * n + j] += xi_t[j * stride + i];
    }
  }
  return true;
}

// The same in log space: log α̂_t (normalised), log β̂_t (scaled by the same log c_t) and
// γ_t = exp(log α̂_t + log β̂_t). Exact to rounding whatever the range.
double log_posteriors(const ForwardTables& tables, const std::vector<int>& sequence,
                      PosteriorWork& work, std::vector<double>& gamma, double* xi_sum,
                      double weight) {
  const int n = tables.num_states;
  const std::size_t length = sequence.size();
  double* log_alpha = work.alpha.data();
  double* log_beta = work.beta.data();
  double* log_scale = work.scale.data();
  double* terms = work.terms.data();
  double log_p = 0.0;
  for (std::size_t t = 0; t < length; ++t) {
    log_scale[t] = t == 0 ? log_forward_first(tables, sequence[0], log_alpha)
                          : log_forward_next(tables, log_alpha + (t - 1) * n, sequence[t],
                                             log_alpha + t * n, terms);
    if (log_scale[t] == kMinusInfinity) return kMinusInfinity;
    log_p += log_scale[t];
  }
  for (int i = 0; i < n; ++i) log_beta[(length - 1) * n + i] = 0.0;
  const double* log_a = tables.log_A.data();
  for (std::size_t t = length - 1; t-- > 0;) {
    const double* log_b = tables.log_emission(sequence[t + 1]);
    const double* next = log_beta + (t + 1) * n;
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) terms[j] = log_a[i * n + j] + log_b[j] + next[j];
      log_beta[t * n + i] = log_sum_exp(terms, n) - log_scale[t + 1];
    }
  }
  for (std::size_t k = 0; k < length * n; ++k) {
    const double log_gamma = log_alpha[k] + log_beta[k];
    gamma[k] = log_gamma == kMinusInfinity ? 0.0 : std::exp(log_gamma);
  }
  if (xi_sum == nullptr) return log_p;
  for (std::size_t t = 0; t + 1 < length; ++t) {
    const double* log_b = tables.log_emission(sequence[t + 1]);
    const double* next = log_beta + (t + 1) * n;
    for (int i = 0; i < n; ++i) {
      const double from = log_alpha[t * n + i] - log_scale[t + 1];
      if (from == kMinusInfinity) continue;
      for (int j = 0; j < n; ++j) {
        const double log_xi = from + log_a[i * n + j] + log_b[j] + next[j];
        if (log_xi > kMinusInfinity) xi_sum[i * n + j] += weight * std::exp(log_xi);
      }
    }
  }
  return log_p;
}

}  // namespace

// Cloned for AVX2 where the CPU has it (FMA stays off: see core/CMakeLists.txt).
__attribute__((target_clones("avx2", "default"))) double posteriors(
    const ForwardTables& tables, const std::vector<int>& sequence, PosteriorWork& work,
    std::vector<double>& gamma, double* xi_sum, double weight) {
  const int n = tables.num_states;
  const std::size_t length = sequence.size();
  gamma.resize(length * n);
  if (length == 0) return 0.0;
  work.alpha.resize(length * n);
  work.beta.resize(2 * static_cast<std::size_t>(tables.padded_states));
  work.scale.resize(length);
  const std::size_t stride = static_cast<std::size_t>(tables.padded_states);
  work.terms.resize(stride);
  work.xi_transposed.resize(static_cast<std::size_t>(n) * stride);
  double log_p = 0.0;
  if (linear_posteriors(tables, sequence, work, gamma, xi_sum, weight, log_p)) return log_p;
  work.beta.resize(length * n);
  return log_posteriors(tables, sequence, work, gamma, xi_sum, weight);
}

namespace {
/// Throws "<prefix>position T: symbol S is out of range, expected 0..M-1 (M = M)" when a symbol
/// is outside [0, M). The prefix is made only then (a string per sequence would cost more than
/// the check).
template <class Prefix>
void check_symbols_of(const int* symbols, std::size_t length, int num_symbols,
                      const Prefix& prefix) {
  for (std::size_t t = 0; t < length; ++t) {
    const int symbol = symbols[t];
    if (symbol < 0 || symbol >= num_symbols) {
      throw std::out_of_range(prefix() + "position " + std::to_string(t) + ": symbol " +
                              std::to_string(symbol) + " is out of range, expected 0.." +
                              std::to_string(num_symbols - 1) +
                              " (M = " + std::to_string(num_symbols) + ")");
    }
  }
}

/// "sequence S, ", the prefix of a batch's messages.
auto sequence_prefix(std::size_t s) {
  return [s] { return "sequence " + std::to_string(s) + ", "; };
}
}  // namespace

void check_sequences(const std::vector<std::vector<int>>& sequences, int num_symbols) {
  for (std::size_t s = 0; s < sequences.size(); ++s) {
    check_symbols_of(sequences[s].data(), sequences[s].size(), num_symbols, sequence_prefix(s));
  }
}

void check_sequences(const std::vector<SymbolSpan>& sequences, int num_symbols) {
  for (std::size_t s = 0; s < sequences.size(); ++s) {
    check_symbols_of(sequences[s].symbols, sequences[s].length, num_symbols, sequence_prefix(s));
  }
}

void check_sequence(const std::vector<int>& sequence, int num_symbols) {
  check_symbols_of(sequence.data(), sequence.size(), num_symbols, [] { return std::string(); });
}

}  // namespace augur::detail
