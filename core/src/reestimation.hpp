// reestimation.hpp (private): what the discrete and the density Baum-Welch share: the expected
// counts of the hidden chain (π and A) and the M-step rule for one probability row.
#pragma once

#include <cstddef>
#include <vector>

namespace augur::detail {

/// into[k] += from[k] for every k (equal sizes).
inline void add_to(std::vector<double>& into, const std::vector<double>& from) {
  for (std::size_t k = 0; k < into.size(); ++k) into[k] += from[k];
}

/// The expected counts of the hidden chain in one E-step (Rabiner 1989, eqs. 37-40 summed over
/// sequences, eq. 109), which each trainer extends with its emissions' counts.
struct ChainCounts {
  explicit ChainCounts(std::size_t n = 0)
      : pi(n, 0.0), A_numerator(n * n, 0.0), A_denominator(n, 0.0) {}

  void add_chain(const ChainCounts& other) {
    add_to(pi, other.pi);
    add_to(A_numerator, other.A_numerator);
    add_to(A_denominator, other.A_denominator);
    log_likelihood += other.log_likelihood;
    weight_used += other.weight_used;
    impossible.insert(impossible.end(), other.impossible.begin(), other.impossible.end());
  }

  std::vector<double> pi;             // Σ w γ_1(i)
  std::vector<double> A_numerator;    // Σ w Σ_t<T ξ_t(i, j), at [i * N + j]
  std::vector<double> A_denominator;  // Σ w Σ_t<T γ_t(i)
  double log_likelihood = 0.0;        // Σ w log P
  double weight_used = 0.0;           // Σ w over the sequences that were possible
  std::vector<std::size_t> impossible;
};

/// Re-estimates one probability row: numerator + pseudocount where the initial parameter is not
/// a structural zero, divided by the row total, then renormalised. A row with a zero total (a
/// state never visited, without pseudocounts), or whose every count underflowed, is left as
/// `current` has it.
inline void reestimate_row(const double* numerator, double denominator, const double* initial,
                           const double* current, int size, double pseudocount, double* out) {
  double total = denominator;
  if (pseudocount > 0.0) {
    for (int k = 0; k < size; ++k) total += initial[k] > 0.0 ? pseudocount : 0.0;
  }
  if (!(total > 0.0)) {
    for (int k = 0; k < size; ++k) out[k] = current[k];
    return;
  }
  double sum = 0.0;
  for (int k = 0; k < size; ++k) {
    out[k] = initial[k] == 0.0 ? 0.0 : (numerator[k] + pseudocount) / total;
    sum += out[k];
  }
  if (!(sum > 0.0)) {  // every count underflowed: keep the row rather than divide by zero
    for (int k = 0; k < size; ++k) out[k] = current[k];
    return;
  }
  for (int k = 0; k < size; ++k) out[k] /= sum;
}

}  // namespace augur::detail
