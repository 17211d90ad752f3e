// forward_step.hpp (private): the one scaled forward step shared by online and batch scoring.
//
// Online filtering, batch scoring of one sequence and batch scoring of eight interleaved
// sequences all run exactly the arithmetic below, in the same order, so their results are
// bit-identical (no FMA contraction, no reassociation: the build never uses -ffast-math).
#pragma once

#include <cmath>
#include <vector>

#include "augur/core/forward_filter.hpp"
#include "augur/core/hmm.hpp"

namespace augur::detail {

/// The HMM in the layouts the kernels read: A row-major (A[i*N + j] = a_ij) and B transposed so
/// that the emission column of one symbol is contiguous (BT[o*N + j] = b_j(o)).
struct ForwardTables {
  explicit ForwardTables(const Hmm& hmm);
  int num_states;
  int num_symbols;
  std::vector<double> pi;
  std::vector<double> A;
  std::vector<double> BT;
  const double* emission(int symbol) const { return BT.data() + symbol * num_states; }
};

/// Divides α by its sum c (Rabiner eq. 91) and returns c; leaves an all-zero α as it is.
inline double normalize(double* alpha, int n) {
  double scale = 0.0;
  for (int j = 0; j < n; ++j) scale += alpha[j];
  if (scale > 0.0) {
    const double inverse = 1.0 / scale;
    for (int j = 0; j < n; ++j) alpha[j] *= inverse;
  }
  return scale;
}

/// α_1(j) = π_j b_j(O_1) (Rabiner eq. 19), normalised in place; returns the scale c_1 = Σ_j α_1(j).
/// When c_1 == 0 the output is left all zero.
inline double forward_first(const ForwardTables& tables, int symbol, double* alpha_out) {
  const int n = tables.num_states;
  const double* b = tables.emission(symbol);
  for (int j = 0; j < n; ++j) alpha_out[j] = tables.pi[j] * b[j];
  return normalize(alpha_out, n);
}

/// α_{t+1}(j) = [Σ_i α̂_t(i) a_ij] b_j(O_{t+1}) (Rabiner eq. 20), normalised; returns the scale.
inline double forward_next(const ForwardTables& tables, const double* alpha, int symbol,
                           double* alpha_out) {
  const int n = tables.num_states;
  const double* a = tables.A.data();
  const double* b = tables.emission(symbol);
  for (int j = 0; j < n; ++j) {
    double sum = 0.0;
    for (int i = 0; i < n; ++i) sum += alpha[i] * a[i * n + j];
    alpha_out[j] = sum * b[j];
  }
  return normalize(alpha_out, n);
}

/// Throws std::out_of_range naming the symbol and M when symbol is outside [0, M).
void check_symbol(int symbol, int num_symbols);

}  // namespace augur::detail

namespace augur::detail {

/// Scaled forward-backward over one sequence (Rabiner 1989, eqs. 91-92 with scaling).
/// Fills alpha (T×N, α̂_t normalised), beta (T×N, β̂_t scaled by the same c_t, so that
/// Σ_i α̂_t(i) β̂_t(i) = 1) and scale (c_t). Returns false, leaving the rest unspecified, when
/// the sequence is impossible or empty.
bool forward_backward(const ForwardTables& tables, const std::vector<int>& sequence,
                      std::vector<double>& alpha, std::vector<double>& beta,
                      std::vector<double>& scale);

/// Throws std::out_of_range naming the sequence, position and symbol when any symbol is outside
/// [0, M).
void check_sequences(const std::vector<std::vector<int>>& sequences, int num_symbols);
/// The same for one sequence (no copy); the message names the position and symbol.
void check_sequence(const std::vector<int>& sequence, int num_symbols);

}  // namespace augur::detail
