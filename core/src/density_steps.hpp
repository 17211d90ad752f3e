// density_steps.hpp (private): a DensityHmm in the layout its algorithms read, the log-density
// loop, and the log-space forward-backward shared by the posteriors, the trainer and the
// normaliser.
#pragma once

#include <cstddef>
#include <vector>

#include "augur/core/density_hmm.hpp"
#include "forward_step.hpp"

namespace augur::detail {

/// Below this a product of probabilities may leave the normal range of doubles; the linear
/// forward steps stay above it (the discrete kernels' kSafeProduct).
inline constexpr double kSafeDensityProduct = 1e-280;

struct DensityTables {
  explicit DensityTables(const DensityHmm& hmm);
  int states;
  int components;
  int dimensions;
  std::vector<double> pi;
  std::vector<double> log_pi;
  std::vector<double> A;         // row-major, A[i*N + j] = a_ij
  int padded_states;             // N rounded up to a multiple of kBlock
  std::vector<double> A_padded;  // A with rows padded by zeros: A_padded[i*P + j] = a_ij
  std::vector<double> log_A;     // log a_ij, -inf for a structural zero
  double pi_min;                 // smallest positive π_j
  double a_min;                  // smallest positive a_ij
  // Per component c = j*K + k: log w_jk − ½ Σ_d log(2π σ²_jkd), and row c of the means and of
  // the precisions 1/σ² (row-major N·K × D).
  std::vector<double> log_norm;
  std::vector<double> means;
  std::vector<double> precisions;
  // The same, feature-major and padded for log_densities(), which runs four components at a
  // time: entry d*C + c for C = padded_components (N·K rounded up to a multiple of kBlock); the
  // padding has log_norm -inf, mean 0 and precision 0.
  int padded_components;
  std::vector<double> log_norm_padded;
  std::vector<double> means_by_feature;
  std::vector<double> precisions_by_feature;

  /// log w_jk + log N(o; μ_jk, σ²_jk) for k = 0..K-1 into out[0..K): the Mahalanobis distance
  /// may overflow to +inf, making a term -inf, never NaN (every precision is finite).
  void log_component_densities(int state, const double* observation, double* out) const {
    const std::size_t first =
        static_cast<std::size_t>(state) * static_cast<std::size_t>(components);
    const std::size_t width = static_cast<std::size_t>(dimensions);
    for (int k = 0; k < components; ++k) {
      const std::size_t c = first + static_cast<std::size_t>(k);
      const double* mean = means.data() + c * width;
      const double* precision = precisions.data() + c * width;
      double squared = 0.0;
      for (int d = 0; d < dimensions; ++d) {
        const double difference = observation[d] - mean[d];
        squared += difference * difference * precision[d];
      }
      out[k] = log_norm[c] - 0.5 * squared;
    }
  }

  /// log b_j(o) for every state into out[0..N); `scratch` holds padded_components doubles. The
  /// same values, bit for bit, as log-sum-exp over log_component_densities().
  /// Inline, so that it is compiled into each instruction-set clone of its callers.
  void log_densities(const double* observation, double* out, double* scratch) const {
    // Every component's log-density, four at a time, in the arithmetic of
    // log_component_densities() (the same operations in the same order per component).
    const std::size_t size = static_cast<std::size_t>(padded_components);
    for (std::size_t block = 0; block < size; block += kBlock) {
      Block squared = {0.0, 0.0, 0.0, 0.0};
      for (int d = 0; d < dimensions; ++d) {
        const std::size_t at = static_cast<std::size_t>(d) * size + block;
        const Block difference = observation[d] - block_at(means_by_feature.data() + at);
        squared += difference * difference * block_at(precisions_by_feature.data() + at);
      }
      block_at(scratch + block) = block_at(log_norm_padded.data() + block) - 0.5 * squared;
    }
    if (components == 1) {
      for (int j = 0; j < states; ++j) out[j] = scratch[j];
      return;
    }
    for (int j = 0; j < states; ++j) out[j] = log_sum_exp(scratch + j * components, components);
  }
};

/// The log-space forward-backward tables of one sequence (row-major, T × N each):
///   log_b[t*N + j]     = log b_j(O_t),
///   log_alpha[t*N + j] = log p(O_1..t, q_t = j),
///   log_beta[t*N + j]  = log p(O_t+1..T | q_t = j),
/// and log_p = log p(O). Every value is exact to rounding whatever its range (no scaling).
struct DensityForwardBackward {
  int length = 0;
  int states = 0;
  std::vector<double> log_b;
  std::vector<double> log_alpha;
  std::vector<double> log_beta;
  std::vector<double> terms;  // scratch
  double log_p = 0.0;

  /// log γ_t(j) = log P(q_t = j | O); -inf when the sequence is impossible.
  double log_gamma(int t, int j) const {
    const std::size_t cell = static_cast<std::size_t>(t) * static_cast<std::size_t>(states) +
                             static_cast<std::size_t>(j);
    return log_alpha[cell] + log_beta[cell] - log_p;
  }
};

/// Fills `work` for `observations` (which the caller has checked: D columns, finite).
void density_forward_backward(const DensityTables& tables, const FeatureSequence& observations,
                              DensityForwardBackward& work);

}  // namespace augur::detail
