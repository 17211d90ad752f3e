// forward_step.hpp (private): the one scaled forward step shared by online and batch scoring.
//
// Online filtering, batch scoring of one sequence and batch scoring of sixteen interleaved
// sequences all run exactly the arithmetic below, in the same order, so their results are
// bit-identical (no FMA contraction, no reassociation: the build never uses -ffast-math).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

#include "augur/core/forward_filter.hpp"
#include "augur/core/hmm.hpp"

namespace augur::detail {

/// Four doubles as one vector (one ymm with AVX2, two xmm otherwise); element-wise IEEE ops only,
/// so each element sees exactly the scalar arithmetic. Loaded and stored unaligned (aligned(8)).
typedef double Block __attribute__((vector_size(4 * sizeof(double)), aligned(8), may_alias));
inline constexpr int kBlock = 4;

/// The block of four doubles at p (p need not be 32-byte aligned).
inline const Block& block_at(const double* p) {
  return *reinterpret_cast<const Block*>(p);
}
inline Block& block_at(double* p) {
  return *reinterpret_cast<Block*>(p);
}

/// Below this, a product of probabilities may leave the normal range of doubles (DBL_MIN is
/// 2.2e-308), where rounding is no longer relative; the linear kernels stay above it.
inline constexpr double kSafeProduct = 1e-280;

/// The HMM in the layouts the kernels read: A row-major (A[i*N + j] = a_ij) and B transposed so
/// that the emission column of one symbol is contiguous (BT[o*N + j] = b_j(o)); the same in log
/// space for the exact-range steps; and the range limits of the linear steps.
struct ForwardTables {
  explicit ForwardTables(const Hmm& hmm);
  int num_states;
  int num_symbols;
  std::vector<double> pi;
  std::vector<double> A;
  /// N rounded up to a multiple of kBlock: the row stride of A_padded and AT_padded.
  int padded_states;
  /// A with rows padded by zeros to padded_states: A_padded[i*P + j] = a_ij.
  std::vector<double> A_padded;
  /// A transposed, rows padded by zeros: AT_padded[j*P + i] = a_ij.
  std::vector<double> AT_padded;
  std::vector<double> BT;
  std::vector<double> log_pi;
  std::vector<double> log_A;
  std::vector<double> log_BT;
  /// A linear step from α̂ is exact to rounding when every positive α̂(i) is at least this:
  /// then every positive product α̂(i)·a_ij·b_j(o), each sum of them and the scale stay at or
  /// above kSafeProduct. It is kSafeProduct / (min positive a_ij · min positive b_j(o)).
  double alpha_floor;
  double log_alpha_floor;
  /// Whether the first step π_j b_j(O_1) stays above kSafeProduct for every positive term.
  bool first_step_safe;
  const double* emission(int symbol) const { return BT.data() + symbol * num_states; }
  const double* log_emission(int symbol) const { return log_BT.data() + symbol * num_states; }
};

/// The smallest positive entry of alpha[0..n), or +inf when none is positive.
inline double min_positive(const double* alpha, int n) {
  double smallest = std::numeric_limits<double>::infinity();
  for (int j = 0; j < n; ++j) {
    if (alpha[j] > 0.0 && alpha[j] < smallest) smallest = alpha[j];
  }
  return smallest;
}

/// log Σ_j exp(x_j), exact in range (the largest term factored out); -inf when all are -inf.
inline double log_sum_exp(const double* x, int n) {
  double largest = -std::numeric_limits<double>::infinity();
  for (int j = 0; j < n; ++j) largest = std::max(largest, x[j]);
  if (largest == -std::numeric_limits<double>::infinity()) return largest;
  double sum = 0.0;
  for (int j = 0; j < n; ++j) sum += std::exp(x[j] - largest);
  return largest + std::log(sum);
}

/// Log-space normalisation: subtracts log Σ_j exp(x_j) from every x_j and returns it (-inf, with
/// x left as it is, when every x_j is -inf).
inline double log_normalize(double* log_alpha, int n) {
  const double log_scale = log_sum_exp(log_alpha, n);
  if (log_scale == -std::numeric_limits<double>::infinity()) return log_scale;
  for (int j = 0; j < n; ++j) log_alpha[j] -= log_scale;
  return log_scale;
}

/// log α_1(j) = log π_j + log b_j(O_1), normalised; returns log c_1. Exact whatever the range.
inline double log_forward_first(const ForwardTables& tables, int symbol, double* log_alpha_out) {
  const int n = tables.num_states;
  const double* log_b = tables.log_emission(symbol);
  for (int j = 0; j < n; ++j) log_alpha_out[j] = tables.log_pi[j] + log_b[j];
  return log_normalize(log_alpha_out, n);
}

/// log α_{t+1}(j) = log Σ_i exp(log α̂_t(i) + log a_ij) + log b_j(O_{t+1}), normalised; returns
/// log c_{t+1}. `terms` is scratch of N doubles.
inline double log_forward_next(const ForwardTables& tables, const double* log_alpha, int symbol,
                               double* log_alpha_out, double* terms) {
  const int n = tables.num_states;
  const double* log_b = tables.log_emission(symbol);
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) terms[i] = log_alpha[i] + tables.log_A[i * n + j];
    log_alpha_out[j] = log_sum_exp(terms, n) + log_b[j];
  }
  return log_normalize(log_alpha_out, n);
}

/// Divides α by its sum c (Rabiner eq. 91) and returns c; leaves an all-zero α as it is.
/// The sum runs over j in ascending order: the order of the lane kernel and of exported
/// plugins (plugins/export), which reproduce these results bit for bit. Sets `smallest` to the
/// smallest positive normalised α(j) (+inf when none), for the range check of the next step.
inline double normalize(double* alpha, int n, double& smallest) {
  double scale = 0.0;
  for (int j = 0; j < n; ++j) scale += alpha[j];
  smallest = std::numeric_limits<double>::infinity();
  if (scale > 0.0) {
    const double inverse = 1.0 / scale;
    for (int j = 0; j < n; ++j) {
      alpha[j] *= inverse;
      const double positive = alpha[j] > 0.0 ? alpha[j] : std::numeric_limits<double>::infinity();
      smallest = positive < smallest ? positive : smallest;
    }
  }
  return scale;
}

/// α_1(j) = π_j b_j(O_1) (Rabiner eq. 19), normalised in place; returns the scale c_1 = Σ_j α_1(j)
/// and sets `smallest` as normalize() does.
/// When c_1 == 0 the output is left all zero.
inline double forward_first(const ForwardTables& tables, int symbol, double* alpha_out,
                            double& smallest) {
  const int n = tables.num_states;
  const double* b = tables.emission(symbol);
  for (int j = 0; j < n; ++j) alpha_out[j] = tables.pi[j] * b[j];
  return normalize(alpha_out, n, smallest);
}

/// α_{t+1}(j) = [Σ_i α̂_t(i) a_ij] b_j(O_{t+1}) (Rabiner eq. 20), normalised; returns the scale.
/// Every sum runs over i in ascending order from 0.0 (the order of the lane kernel and of
/// exported plugins), for four j at a time held in one register block.
inline double forward_next(const ForwardTables& tables, const double* alpha, int symbol,
                           double* alpha_out, double& smallest) {
  const int n = tables.num_states;
  const int stride = tables.padded_states;
  const double* a = tables.A_padded.data();
  const double* b = tables.emission(symbol);
  for (int block = 0; block < n; block += kBlock) {
    Block sum = {0.0, 0.0, 0.0, 0.0};
    for (int i = 0; i < n; ++i) sum += alpha[i] * block_at(a + i * stride + block);
    for (int k = 0; k < kBlock && block + k < n; ++k) alpha_out[block + k] = sum[k] * b[block + k];
  }
  return normalize(alpha_out, n, smallest);
}

/// Throws std::out_of_range naming the symbol and M when symbol is outside [0, M).
void check_symbol(int symbol, int num_symbols);

}  // namespace augur::detail

namespace augur::detail {

/// Scratch space of posteriors(), reused across sequences.
struct PosteriorWork {
  std::vector<double> alpha, beta, scale, terms, xi_transposed;
};

/// Forward-backward over one sequence (Rabiner 1989, eqs. 18-27 and 37, scaled as in section V.A).
///
/// Fills gamma (T×N, row-major) with γ_t(i) = P(q_t = i | O, λ) and, when xi_sum is not null,
/// adds weight · Σ_{t<T} ξ_t(i, j) into xi_sum[i*N + j]. Returns log P(O | λ); -inf for an
/// impossible sequence (gamma is then unspecified and xi_sum untouched); 0 for an empty one.
///
/// Where every forward step is in the linear kernels' safe range (ForwardTables::alpha_floor) it
/// runs the scaled recursion, with β̂_t(i) set to 0 where α̂_t(i) = 0: β̂ only matters where α̂
/// does not vanish (every ξ term through such a state is 0), and Σ_i α̂_t(i) β̂_t(i) = 1 then
/// bounds every β̂_t(i) by 1 / α̂_t(i) ≤ 1 / alpha_floor, so nothing overflows and 0·∞ never
/// occurs. Otherwise the whole sequence runs in log space. Both are NaN-free on every valid input.
double posteriors(const ForwardTables& tables, const std::vector<int>& sequence,
                  PosteriorWork& work, std::vector<double>& gamma, double* xi_sum, double weight);

/// One sequence's symbols wherever they are stored (a std::vector, a flat batch, NumPy memory):
/// symbols[0..length). What batch scoring works on, whatever form the batch came in.
struct SymbolSpan {
  const int* symbols;
  std::size_t length;
};

/// Throws std::out_of_range naming the sequence, position and symbol when any symbol is outside
/// [0, M).
void check_sequences(const std::vector<std::vector<int>>& sequences, int num_symbols);
/// The same for sequences given as spans (the same message: sequence s is spans[s]).
void check_sequences(const std::vector<SymbolSpan>& sequences, int num_symbols);
/// The same for one sequence (no copy); the message names the position and symbol.
void check_sequence(const std::vector<int>& sequence, int num_symbols);

}  // namespace augur::detail
