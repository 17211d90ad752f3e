// density_filter_reference.hpp: DensityForwardFilter::add as it was before it was made faster
// (commit 32916e8), frozen with the helpers it called (log_densities, exp_nonpositive, normalize,
// log_sum_exp), so that tests can check the current filter and the batch lane kernel against it
// bit for bit. Its floating-point operations are the ones the filter must keep; do not edit it to
// follow the filter. Two deliberate exceptions, marked below: the exponential's series, and for
// K > 1 the mixture's linear step (MixtureStep::kComponentSum, the default; kLogSumExp keeps the
// step before it, for comparisons to rounding). It reads the model's precomputed tables
// (core/src/density_steps.hpp).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>

#include "augur/core/density_hmm.hpp"
#include "density_steps.hpp"

namespace augur::test {
namespace reference {

typedef double Block __attribute__((vector_size(4 * sizeof(double)), aligned(8), may_alias));
typedef std::int64_t Lanes __attribute__((vector_size(4 * sizeof(std::int64_t))));
constexpr int kBlock = 4;
constexpr double kSafeDensityProduct = 1e-280;

inline const Block& block_at(const double* p) {
  return *reinterpret_cast<const Block*>(p);
}
inline Block& block_at(double* p) {
  return *reinterpret_cast<Block*>(p);
}

inline void exp_nonpositive(const double* in, double* out) {
  const Block lowest = {-746.0, -746.0, -746.0, -746.0};
  Block x = block_at(in);
  x = x < lowest ? lowest : x;
  const Block shifter = {0x1.8p52, 0x1.8p52, 0x1.8p52, 0x1.8p52};
  const Block log2e = {1.4426950408889634, 1.4426950408889634, 1.4426950408889634,
                       1.4426950408889634};
  const Block shifted = x * log2e + shifter;
  const Block k = shifted - shifter;
  const Block ln2_hi = {0x1.62e42fee00000p-1, 0x1.62e42fee00000p-1, 0x1.62e42fee00000p-1,
                        0x1.62e42fee00000p-1};
  const Block ln2_lo = {0x1.a39ef35793c76p-33, 0x1.a39ef35793c76p-33, 0x1.a39ef35793c76p-33,
                        0x1.a39ef35793c76p-33};
  const Block r = (x - k * ln2_hi) - k * ln2_lo;
  // The series by Estrin's scheme, as core/src/vector_exp.hpp has evaluated it since 2026-12-21
  // (Horner's rule before): the one deliberate change to this file (docs/plugin-abi.md, "What
  // bit-identity holds").
  const Block r2 = r * r;
  const Block r4 = r2 * r2;
  const Block r8 = r4 * r4;
  const Block q0 = (1.0 / 2.0) + r * (1.0 / 6.0);
  const Block q1 = (1.0 / 24.0) + r * (1.0 / 120.0);
  const Block q2 = (1.0 / 720.0) + r * (1.0 / 5040.0);
  const Block q3 = (1.0 / 40320.0) + r * (1.0 / 362880.0);
  const Block q4 = (1.0 / 3628800.0) + r * (1.0 / 39916800.0);
  const Block q5 = (1.0 / 479001600.0) + r * (1.0 / 6227020800.0);
  const Block s0 = q0 + q1 * r2;
  const Block s1 = q2 + q3 * r2;
  const Block s2 = q4 + q5 * r2;
  const Block q = (s0 + s1 * r4) + s2 * r8;
  const Block p = 1.0 + (r + r2 * q);
  Lanes shifted_bits;
  Lanes shifter_bits;
  std::memcpy(&shifted_bits, &shifted, sizeof shifted_bits);
  std::memcpy(&shifter_bits, &shifter, sizeof shifter_bits);
  const Lanes k_int = shifted_bits - shifter_bits;
  const Lanes normal = k_int >= -1022;
  const Lanes exponent = ((k_int + 1023) & normal) << 52;
  Block scale;
  std::memcpy(&scale, &exponent, sizeof scale);
  block_at(out) = p * scale;
}

inline double log_sum_exp(const double* x, int n) {
  double largest = -std::numeric_limits<double>::infinity();
  for (int j = 0; j < n; ++j) largest = std::max(largest, x[j]);
  if (largest == -std::numeric_limits<double>::infinity()) return largest;
  double sum = 0.0;
  for (int j = 0; j < n; ++j) sum += std::exp(x[j] - largest);
  return largest + std::log(sum);
}

inline double log_normalize(double* log_alpha, int n) {
  const double log_scale = log_sum_exp(log_alpha, n);
  if (log_scale == -std::numeric_limits<double>::infinity()) return log_scale;
  for (int j = 0; j < n; ++j) log_alpha[j] -= log_scale;
  return log_scale;
}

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

inline void log_densities(const detail::DensityTables& tables, const double* observation,
                          double* out, double* scratch) {
  const std::size_t size = static_cast<std::size_t>(tables.padded_components);
  for (std::size_t block = 0; block < size; block += kBlock) {
    Block squared = {0.0, 0.0, 0.0, 0.0};
    for (int d = 0; d < tables.dimensions; ++d) {
      const std::size_t at = static_cast<std::size_t>(d) * size + block;
      const Block difference = observation[d] - block_at(tables.means_by_feature.data() + at);
      squared += difference * difference * block_at(tables.precisions_by_feature.data() + at);
    }
    block_at(scratch + block) = block_at(tables.log_norm_padded.data() + block) - 0.5 * squared;
  }
  if (tables.components == 1) {
    for (int j = 0; j < tables.states; ++j) out[j] = scratch[j];
    return;
  }
  for (int j = 0; j < tables.states; ++j) {
    out[j] = log_sum_exp(scratch + j * tables.components, tables.components);
  }
}

}  // namespace reference

/// How a step of a mixture (K > 1) forms its emissions; K = 1 has one step, the frozen one.
enum class MixtureStep {
  /// Since 2026-12 (docs/plugin-abi.md, "What bit-identity holds"): the linear step takes
  /// b̃_j = Σ_k exp(c_jk − best) with best = max_jk c_jk, c_jk = log w_jk + log N_jk(o), no
  /// logarithm per state, and is linear when α̂_min · a_min · min_j max_k exp(c_jk − best) stays
  /// at or above 1e-280 (j over the states with a finite c_jk); otherwise the log-space step of
  /// kLogSumExp, from the log-sum-exp over the components.
  kComponentSum,
  /// Before it: log b_j = log-sum-exp over the components (libm exp and log), then the step of
  /// K = 1 from log b.
  kLogSumExp,
};

class ReferenceDensityFilter {
 public:
  explicit ReferenceDensityFilter(const DensityHmm& hmm,
                                  MixtureStep mixture = MixtureStep::kComponentSum)
      : mixture_(mixture),
        tables_(hmm.tables()),
        alpha_(hmm.pi()),
        log_alpha_(hmm.num_states()),
        log_b_(Eigen::VectorXd::Constant(hmm.tables()->padded_states, kNegativeInfinity)),
        emission_(hmm.tables()->padded_states),
        scratch_(std::max(hmm.tables()->padded_states, hmm.tables()->padded_components)),
        components_(hmm.tables()->padded_components) {}

  double log_likelihood() const { return impossible_ ? kNegativeInfinity : log_scale_; }
  bool impossible() const { return impossible_; }
  bool in_log() const { return in_log_; }
  /// Steps taken in log space so far (a count only: no arithmetic depends on it).
  std::size_t log_steps() const { return log_steps_; }
  const Eigen::VectorXd& state_probabilities() const { return alpha_; }

  void add(const double* observation) {
    const detail::DensityTables& tables = *tables_;
    const int n = tables.states;
    const bool first = length_ == 0;
    ++length_;
    if (impossible_) return;
    if (tables.components > 1 && mixture_ == MixtureStep::kComponentSum) {
      add_mixture(observation, first);
      return;
    }
    double* log_b = log_b_.data();
    reference::log_densities(tables, observation, log_b, scratch_.data());
    double best = kNegativeInfinity;
    for (int j = 0; j < n; ++j) best = std::max(best, log_b[j]);
    if (best == kNegativeInfinity) {
      impossible_ = true;
      alpha_.setZero();
      return;
    }
    double* emission = emission_.data();
    const int padded = tables.padded_states;
    for (int j = 0; j < padded; ++j) log_b[j] -= best;
    for (int block = 0; block < padded; block += reference::kBlock) {
      reference::exp_nonpositive(log_b + block, emission + block);
    }
    double smallest_emission = 1.0;
    for (int j = 0; j < n; ++j) {
      if (log_b[j] > kNegativeInfinity)
        smallest_emission = std::min(smallest_emission, emission[j]);
    }
    const bool linear =
        !in_log_ &&
        (first ? tables.pi_min * smallest_emission >= reference::kSafeDensityProduct
               : alpha_min_ * tables.a_min * smallest_emission >= reference::kSafeDensityProduct);
    if (linear) {
      linear_step(first, best);
      return;
    }
    log_space_step(first, best);
  }

 private:
  static constexpr double kNegativeInfinity = -std::numeric_limits<double>::infinity();

  // The deliberate change for K > 1 (MixtureStep::kComponentSum), scalar: every c_jk, their
  // largest, e_jk = exp(c_jk − best) four at a time, b̃_j = Σ_k e_jk from 0.0 in k order, the
  // floor test on min_j max_k e_jk over the states with a finite c_jk; the log-space step from
  // the log-sum-exp over the components when the step is not linear.
  void add_mixture(const double* observation, bool first) {
    const detail::DensityTables& tables = *tables_;
    const int n = tables.states;
    const int k_count = tables.components;
    double* parts = scratch_.data();
    reference::log_densities(tables, observation, log_b_.data(), parts);  // parts: every c_jk
    const int cells = n * k_count;
    double best = kNegativeInfinity;
    for (int c = 0; c < cells; ++c) best = std::max(best, parts[c]);
    if (best == kNegativeInfinity) {
      impossible_ = true;
      alpha_.setZero();
      return;
    }
    for (int c = 0; c < cells; ++c) components_[c] = parts[c] - best;
    for (int c = cells; c < components_.size(); ++c) components_[c] = kNegativeInfinity;
    for (int c = 0; c < cells; c += reference::kBlock) {
      reference::exp_nonpositive(components_.data() + c, components_.data() + c);
    }
    double smallest_emission = 1.0;
    for (int j = 0; j < n; ++j) {
      double sum = 0.0;
      double largest = 0.0;
      bool finite = false;
      for (int k = 0; k < k_count; ++k) {
        sum += components_[j * k_count + k];
        largest = std::max(largest, components_[j * k_count + k]);
        finite = finite || parts[j * k_count + k] > kNegativeInfinity;
      }
      emission_[j] = sum;
      if (finite) smallest_emission = std::min(smallest_emission, largest);
    }
    for (int j = n; j < tables.padded_states; ++j) emission_[j] = 0.0;
    const bool linear =
        !in_log_ &&
        (first ? tables.pi_min * smallest_emission >= reference::kSafeDensityProduct
               : alpha_min_ * tables.a_min * smallest_emission >= reference::kSafeDensityProduct);
    if (linear) {
      linear_step(first, best);
      return;
    }
    double* log_b = log_b_.data();
    reference::log_densities(tables, observation, log_b, scratch_.data());
    best = kNegativeInfinity;
    for (int j = 0; j < n; ++j) best = std::max(best, log_b[j]);
    for (int j = 0; j < n; ++j) log_b[j] -= best;
    log_space_step(first, best);
  }

  // The frozen linear step from emission_ (b̃_j).
  void linear_step(bool first, double best) {
    const detail::DensityTables& tables = *tables_;
    const int n = tables.states;
    const int padded = tables.padded_states;
    double* emission = emission_.data();
    {
      double* alpha = alpha_.data();
      if (first) {
        for (int j = 0; j < n; ++j) alpha[j] = tables.pi[static_cast<std::size_t>(j)] * emission[j];
      } else {
        double* next = scratch_.data();
        const double* a = tables.A_padded.data();
        for (int block = 0; block < padded; block += reference::kBlock) {
          reference::Block sum = {0.0, 0.0, 0.0, 0.0};
          for (int i = 0; i < n; ++i) sum += alpha[i] * reference::block_at(a + i * padded + block);
          reference::block_at(next + block) = sum * reference::block_at(emission + block);
        }
        for (int j = 0; j < n; ++j) alpha[j] = next[j];
      }
      double smallest = 0.0;
      const double scale = reference::normalize(alpha, n, smallest);
      alpha_min_ = smallest;
      if (scale == 0.0) {
        impossible_ = true;
        return;
      }
      log_scale_ += best + std::log(scale);
    }
  }

  // The frozen log-space step from log_b_ (log b_j − best).
  void log_space_step(bool first, double best) {
    const detail::DensityTables& tables = *tables_;
    const int n = tables.states;
    const double* log_b = log_b_.data();
    ++log_steps_;
    double* terms = scratch_.data();
    // std::log, as the filter takes it since exported plugins replay it (not Eigen's own log).
    Eigen::VectorXd previous(n);
    for (int i = 0; i < n; ++i) previous(i) = in_log_ ? log_alpha_(i) : std::log(alpha_(i));
    for (int j = 0; j < n; ++j) {
      if (first) {
        log_alpha_(j) = tables.log_pi[static_cast<std::size_t>(j)] + log_b[j];
        continue;
      }
      for (int i = 0; i < n; ++i) {
        terms[i] =
            previous(i) + tables.log_A[static_cast<std::size_t>(i) * static_cast<std::size_t>(n) +
                                       static_cast<std::size_t>(j)];
      }
      log_alpha_(j) = reference::log_sum_exp(terms, n) + log_b[j];
    }
    const double log_scale = reference::log_normalize(log_alpha_.data(), n);
    if (log_scale == kNegativeInfinity) {
      impossible_ = true;
      alpha_.setZero();
      return;
    }
    log_scale_ += best + log_scale;
    for (int j = 0; j < n; ++j) alpha_(j) = std::exp(log_alpha_(j));
    double smallest_log = std::numeric_limits<double>::infinity();
    for (int j = 0; j < n; ++j) {
      if (log_alpha_(j) > kNegativeInfinity) smallest_log = std::min(smallest_log, log_alpha_(j));
    }
    in_log_ = smallest_log < std::log(reference::kSafeDensityProduct);
    alpha_min_ = std::exp(smallest_log);
  }

  MixtureStep mixture_;
  std::shared_ptr<const detail::DensityTables> tables_;
  Eigen::VectorXd alpha_;
  Eigen::VectorXd log_alpha_;
  Eigen::VectorXd log_b_;
  Eigen::VectorXd emission_;
  Eigen::VectorXd scratch_;
  Eigen::VectorXd components_;  // K > 1: e_jk, padded to whole blocks
  double alpha_min_ = 0.0;
  bool in_log_ = false;
  bool impossible_ = false;
  std::size_t length_ = 0;
  double log_scale_ = 0.0;
  std::size_t log_steps_ = 0;
};

}  // namespace augur::test
