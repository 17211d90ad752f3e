// reestimation.hpp (private): the M-step rule for one probability row, shared by the discrete and
// the density Baum-Welch.
#pragma once

namespace augur::detail {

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
