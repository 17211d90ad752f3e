// posteriors.hpp (private): forward-backward over one sequence, linear where the range allows and
// in log space otherwise; what posterior_states() and Baum-Welch's scalar E-step run.
#pragma once

#include <vector>

#include "forward_step.hpp"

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
/// Where every forward step is in the linear range (kSafeProduct) it runs the scaled recursion,
/// with β̂_t(i) set to 0 where α̂_t(i) = 0: β̂ only matters where α̂ does not vanish (every ξ
/// term through such a state is 0), and Σ_i α̂_t(i) β̂_t(i) = 1 then bounds every β̂_t(i) by
/// 1 / α̂_t(i) ≤ 1 / (2·kSafeProduct), and 1 / c_t by the same, so nothing overflows and 0·∞
/// never occurs. Otherwise the whole sequence runs in log space. Both are NaN-free on every valid
/// input.
double posteriors(const ForwardTables& tables, const std::vector<int>& sequence,
                  PosteriorWork& work, std::vector<double>& gamma, double* xi_sum, double weight);

}  // namespace augur::detail
