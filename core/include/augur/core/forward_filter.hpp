// forward_filter.hpp: the online scaled forward recursion, one observation at a time.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstddef>
#include <memory>
#include <vector>

#include "augur/core/hmm.hpp"

namespace augur {

namespace detail {
/// One linear step of the filter from α̂_{t-1} (core/src/forward_step.hpp: forward_next, or
/// forward_next_fixed for its N), picked once per filter for its N and the CPU.
using LinearStep = double (*)(const ForwardTables& tables, const double* alpha, int symbol,
                              double* alpha_out, bool& in_range);

/// Accumulates log Π c_t over the forward scales c_t ∈ (0, 1], taking the logarithm only every
/// kLogEvery scales (or sooner, before the running product could underflow). Online and batch
/// scoring both use it, which keeps them bit-identical.
class ScaleAccumulator {
 public:
  static constexpr int kLogEvery = 16;
  static constexpr double kFlushBelow = 1e-150;  // product * scale then stays above DBL_MIN

  void add(double scale) {
    if (count_ == kLogEvery || product_ < kFlushBelow || scale < kFlushBelow) {
      log_sum_ += std::log(product_);
      product_ = 1.0;
      count_ = 0;
    }
    product_ *= scale;
    ++count_;
  }
  /// Adds a scale given by its logarithm (the log-space steps).
  void add_log(double log_scale) { log_sum_ += log_scale; }
  double total() const { return log_sum_ + std::log(product_); }

 private:
  double log_sum_ = 0.0;
  double product_ = 1.0;
  int count_ = 0;
};
}  // namespace detail

/// Online forward filter (Rabiner 1989, eqs. 19-21 with the scaling of section V.A).
///
/// After t observations it holds the scaled forward variable α̂_t(i) = P(q_t = i | O_1..t) and
/// the cumulative log P(O_1..t | λ). Each observe() costs O(N²) and never underflows.
/// Batch scoring (log_likelihood) runs the very same arithmetic, so scoring a sequence here one
/// symbol at a time gives bit-identical results.
///
/// Steps run in the linear scaled arithmetic while it is exact to rounding (every positive
/// forward probability far enough above the smallest normal double, checked per state: see
/// core/src/forward_step.hpp); where a state's probability falls out of that range (a decaying
/// state of a left-right chain, probabilities near 1e-300) the filter steps in log space until
/// the range allows linear steps again. So log P is finite for every possible sequence, whatever
/// the model. Batch scoring makes the same choices at the same steps. A log-space step costs
/// some twenty times a linear one: log_space_steps() counts them, for callers that report it.
///
/// An impossible observation makes log P = -inf (never NaN); the filter then stays at -inf until
/// reset(). The filter shares the Hmm's immutable parameter tables, so it does not depend on the
/// Hmm object's lifetime.
///
/// @pre 0 <= symbol < hmm.num_symbols() for observe(); violating it throws std::out_of_range.
///
/// Example:
///   augur::ForwardFilter filter(hmm);
///   for (int s : {0, 2, 1}) filter.observe(s);
///   double lp = filter.log_likelihood();
///   Eigen::VectorXd next = filter.predict_next_symbol();
class ForwardFilter {
 public:
  explicit ForwardFilter(const Hmm& hmm);

  /// Forgets every observation; the filter is as new.
  void reset();

  /// Adds one observation; returns log P(O_1..t).
  /// @throws std::out_of_range when symbol is outside [0, M).
  double observe(int symbol);

  /// Adds one observation, like observe(), without forming log P (saves a logarithm per step
  /// where only the final value is needed). Same state afterwards, bit for bit.
  /// @throws std::out_of_range when symbol is outside [0, M).
  void add(int symbol);

  /// log P(O_1..t | λ); 0 before any observation, -inf once impossible.
  double log_likelihood() const;

  /// Number of observations since construction or reset().
  std::size_t length() const { return length_; }

  /// Steps since construction or reset() that ran in log space (the linear range did not hold).
  std::size_t log_space_steps() const { return log_space_steps_; }

  /// True once an observation had probability 0.
  bool impossible() const { return impossible_; }

  /// P(q_t = i | O_1..t); π before any observation; all zeros once impossible.
  const Eigen::VectorXd& state_probabilities() const { return alpha_; }

  /// P(O_{t+1} = k | O_1..t), size M, summing to 1; all zeros once impossible.
  Eigen::VectorXd predict_next_symbol() const;
  /// The same prediction written into next_symbol[0..M), without allocating; bit for bit the
  /// values of predict_next_symbol().
  void predict_next_symbol(double* next_symbol) const;
  /// P(O_{t+1} = symbol | O_1..t) alone, bit for bit that entry of predict_next_symbol(), in
  /// O(N²) (no O(N·M) part); 0 once impossible.
  /// @throws std::out_of_range when symbol is outside [0, M).
  double predict_symbol(int symbol) const;

 private:
  /// P(q_{t+1} = j | O_1..t) = Σ_i α̂_t(i) a_ij (π before any observation), summed in order of i.
  double next_state_probability(int j) const;

  std::shared_ptr<const detail::ForwardTables> tables_;
  detail::LinearStep linear_step_;  ///< the linear step for this N and CPU, chosen at construction
  Eigen::VectorXd alpha_;
  Eigen::VectorXd scratch_;
  Eigen::VectorXd log_alpha_;  ///< log α̂_t, while stepping in log space (empty before the first)
  Eigen::VectorXd log_terms_;  ///< scratch of the log-space step (empty before the first)
  bool log_steps_ = false;     ///< the next step runs in log space
  std::size_t log_space_steps_ = 0;
  std::size_t length_ = 0;
  bool impossible_ = false;
  detail::ScaleAccumulator log_scale_;
};

}  // namespace augur
