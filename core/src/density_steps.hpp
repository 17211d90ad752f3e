// density_steps.hpp (private): a DensityHmm in the layout its algorithms read, the log-density
// loop, and the log-space forward-backward shared by the posteriors, the trainer and the
// normaliser.
#pragma once

#include <cstddef>
#include <limits>
#include <vector>

#include "augur/core/density_hmm.hpp"
#include "forward_step.hpp"
#include "vector_exp.hpp"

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
  // The same once more, component-major over padded states for mixture_emissions() (K > 1):
  // entry k*P + j of the log norms, (d*K + k)*P + j of the means and precisions, for
  // P = padded_states; the padding states have log_norm -inf, mean 0 and precision 0.
  std::vector<double> mixture_log_norm;
  std::vector<double> mixture_means;
  std::vector<double> mixture_precisions;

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

  /// The linear step's emissions for K > 1, with no logarithm per state. With
  /// c_jk = log w_jk + log N(o; μ_jk, σ²_jk) (the arithmetic of log_component_densities()) and
  /// best = max_jk c_jk, writes b̃_j = Σ_k exp_nonpositive(c_jk − best) (summed over k ascending
  /// from 0.0; in [0, K], 0 on the padding) into emission[0..P) and sets smallest_emission to the
  /// smallest max_k exp_nonpositive(c_jk − best) over the states with a finite c_jk (from 1.0);
  /// returns best (-inf when every c_jk is: o is impossible; then the outputs are unset).
  /// b_j = e^best · b̃_j. A component that underflowed to 0 beside one of at least 1e-280 in the
  /// same state changes b̃_j by less than 1e-28 relative, and b̃_j >= max_k, so the linear step's
  /// floor test on smallest_emission stays conservative. `padded` is padded_states (a constant
  /// where the caller inlines it), `scratch` holds K·P doubles. Inline, like log_densities().
  __attribute__((always_inline)) inline double mixture_emissions(const double* observation,
                                                                 int padded, double* emission,
                                                                 double& smallest_emission,
                                                                 double* scratch) const {
    constexpr double infinity = std::numeric_limits<double>::infinity();
    const Block minus_infinity = {-infinity, -infinity, -infinity, -infinity};
    const std::size_t width = static_cast<std::size_t>(padded);
    const std::size_t cells = static_cast<std::size_t>(components) * width;
    const Block index = {0.0, 1.0, 2.0, 3.0};
    Block largest = minus_infinity;
    for (std::size_t k = 0; k < static_cast<std::size_t>(components); ++k) {
      for (std::size_t block = 0; block < width; block += kBlock) {
        Block squared = {0.0, 0.0, 0.0, 0.0};
        for (int d = 0; d < dimensions; ++d) {
          const std::size_t at = (static_cast<std::size_t>(d) * components + k) * width + block;
          const Block difference = observation[d] - block_at(mixture_means.data() + at);
          squared += difference * difference * block_at(mixture_precisions.data() + at);
        }
        Block value = block_at(mixture_log_norm.data() + k * width + block) - 0.5 * squared;
        // The padding: -inf (its computed value is NaN where (o − 0)² overflows).
        value = index + static_cast<double>(block) < static_cast<double>(states) ? value
                                                                                 : minus_infinity;
        block_at(scratch + k * width + block) = value;
        largest = largest < value ? value : largest;
      }
    }
    double best = largest[0];
    for (int e = 1; e < kBlock; ++e) best = best < largest[e] ? largest[e] : best;
    if (best == -infinity) return best;
    // Per state, whether a component is finite: the largest c_jk before scaling.
    for (std::size_t block = 0; block < width; block += kBlock) {
      Block top = minus_infinity;
      for (std::size_t k = 0; k < static_cast<std::size_t>(components); ++k) {
        const Block value = block_at(scratch + k * width + block);
        top = top < value ? value : top;
      }
      block_at(emission + block) = top;
    }
    for (std::size_t c = 0; c < cells; c += kBlock) block_at(scratch + c) -= best;
    std::size_t c = 0;
    for (; c + 4 * kBlock <= cells; c += 4 * kBlock) {
      exp_nonpositive_blocks<4>(scratch + c, scratch + c);
    }
    for (; c < cells; c += kBlock) exp_nonpositive(scratch + c, scratch + c);
    Block smallest = {1.0, 1.0, 1.0, 1.0};
    for (std::size_t block = 0; block < width; block += kBlock) {
      Block sum = {0.0, 0.0, 0.0, 0.0};
      Block peak = {0.0, 0.0, 0.0, 0.0};
      for (std::size_t k = 0; k < static_cast<std::size_t>(components); ++k) {
        const Block term = block_at(scratch + k * width + block);
        sum += term;
        peak = peak < term ? term : peak;
      }
      const Block smaller = peak < smallest ? peak : smallest;
      smallest = block_at(emission + block) > minus_infinity ? smaller : smallest;
      block_at(emission + block) = sum;
    }
    smallest_emission = smallest[0];
    for (int e = 1; e < kBlock; ++e) {
      smallest_emission = smallest[e] < smallest_emission ? smallest[e] : smallest_emission;
    }
    return best;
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
