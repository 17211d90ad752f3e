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

/// Everything an online filter knows besides its α̂ (and its log-space buffers): one per
/// ForwardFilter, one per slot of a ForwardFilterBank.
struct FilterProgress {
  std::size_t length = 0;
  std::size_t log_space_steps = 0;
  bool impossible = false;
  bool log_steps = false;  ///< the next step runs in log space
  ScaleAccumulator log_scale;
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
  std::size_t length() const { return progress_.length; }

  /// Steps since construction or reset() that ran in log space (the linear range did not hold).
  std::size_t log_space_steps() const { return progress_.log_space_steps; }

  /// True once an observation had probability 0.
  bool impossible() const { return progress_.impossible; }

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
  std::shared_ptr<const detail::ForwardTables> tables_;
  detail::LinearStep linear_step_;  ///< the linear step for this N and CPU, chosen at construction
  Eigen::VectorXd alpha_;
  Eigen::VectorXd scratch_;
  Eigen::VectorXd log_alpha_;  ///< log α̂_t, while stepping in log space (empty before the first)
  Eigen::VectorXd log_terms_;  ///< scratch of the log-space step (empty before the first)
  detail::FilterProgress progress_;
};

/// Many online forward filters of one HMM, each in a *slot*, their α̂ side by side in one block
/// of memory: for a caller that runs many filters of the same model over the same stream (the
/// spotter's hypotheses, which begin at different events). Each slot runs ForwardFilter's very
/// arithmetic, so its log P, α̂ and predictions equal, bit for bit, those of a ForwardFilter fed
/// the same symbols; only where the state lives differs (one allocation for every slot, stepped
/// in one pass, instead of three heap blocks per filter).
///
/// Slot numbers stay valid until close(); a closed slot's number may be given out again by
/// open(). Not thread-safe.
///
/// Example:
///   augur::ForwardFilterBank bank(hmm);
///   std::size_t early = bank.open();
///   bank.add_to_all(2);                       // early has seen {2}
///   std::size_t late = bank.open();
///   bank.add_to_all(1);                       // early {2, 1}, late {1}
///   double lp = bank.log_likelihood(early);   // as ForwardFilter after observe(2), observe(1)
class ForwardFilterBank {
 public:
  explicit ForwardFilterBank(const Hmm& hmm);

  /// A slot as a new filter (α̂ = π, no observation).
  std::size_t open();
  /// Gives the slot up; its number may come back from a later open().
  void close(std::size_t slot);
  /// Slots open now.
  std::size_t num_open() const { return num_open_; }

  /// Adds one observation to one slot, as ForwardFilter::add.
  /// @throws std::out_of_range when symbol is outside [0, M) (nothing changes then).
  void add(std::size_t slot, int symbol);
  /// Adds one observation to every open slot, in one pass.
  /// @throws std::out_of_range when symbol is outside [0, M) (nothing changes then).
  void add_to_all(int symbol);

  /// Per slot, as the ForwardFilter members of the same names.
  double log_likelihood(std::size_t slot) const;
  std::size_t length(std::size_t slot) const { return progress_[slot].length; }
  std::size_t log_space_steps(std::size_t slot) const { return progress_[slot].log_space_steps; }
  bool impossible(std::size_t slot) const { return progress_[slot].impossible; }
  /// P(q_t = i | O_1..t) of the slot: N values.
  const double* state_probabilities(std::size_t slot) const {
    return alpha_.data() + slot * num_states_;
  }
  double predict_symbol(std::size_t slot, int symbol) const;
  void predict_next_symbol(std::size_t slot, double* next_symbol) const;

 private:
  double* alpha_of(std::size_t slot) { return alpha_.data() + slot * num_states_; }

  std::shared_ptr<const detail::ForwardTables> tables_;
  detail::LinearStep linear_step_;
  std::size_t num_states_;
  std::vector<double> alpha_;                     ///< α̂ of slot s at [s·N, (s + 1)·N)
  std::vector<detail::FilterProgress> progress_;  ///< per slot
  std::vector<char> open_;                        ///< per slot
  std::vector<std::size_t> closed_;               ///< slots to give out again
  std::vector<Eigen::VectorXd> log_alpha_;        ///< per slot, made at its first log-space step
  Eigen::VectorXd scratch_;
  Eigen::VectorXd log_terms_;
  std::size_t num_open_ = 0;
};

}  // namespace augur
