// posteriors.cpp: forward-backward over one sequence (posteriors(), posteriors.hpp), linear or in
// log space.
#include "posteriors.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "augur/core/forward_filter.hpp"
#include "cpu_clones.hpp"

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
AUGUR_AVX2_CLONES double posteriors(const ForwardTables& tables, const std::vector<int>& sequence,
                                    PosteriorWork& work, std::vector<double>& gamma, double* xi_sum,
                                    double weight) {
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

}  // namespace augur::detail
