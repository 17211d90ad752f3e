// density_algorithms.hpp: the algorithms of a DensityHmm: likelihood (batch and online), Viterbi,
// posteriors, k-step prediction and sampling.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "augur/core/algorithms.hpp"
#include "augur/core/density_hmm.hpp"
#include "augur/core/thread_pool.hpp"

namespace augur {

namespace detail {
struct DensityLaneResume;  // core/src/density_lanes.hpp
}

/// Throws std::invalid_argument unless `observations` has D columns and every value is finite;
/// the message names the step and the feature ("step 7, feature 1 is NaN"), after `prefix`
/// (e.g. "sequence 3: ").
void check_features(const DensityHmm& hmm, const FeatureSequence& observations,
                    const std::string& prefix = "");
/// The same checks against a width of `dimensions` features, for callers without a model yet
/// (the initialisers of density_training.hpp).
void check_features(int dimensions, const FeatureSequence& observations,
                    const std::string& prefix = "");

/// Online forward filter over feature vectors (Rabiner 1989, eqs. 19-21 with the scaling of
/// section V.A, densities in place of b_j(O_t)).
///
/// Each step factors the largest log-density out (b̃_j = exp(log b_j(o) − max_i log b_i(o)), so
/// the linear arithmetic never sees a density above 1) and runs in linear scaled arithmetic when
/// that is exact to rounding: every positive product α̂(i)·a_ij·b̃_j at or above 1e-280, checked
/// from the smallest positive α̂, a_ij and b̃_j. For a mixture (K > 1) the largest term is the
/// largest component's, c = max_jk log w_jk N_jk(o), and b̃_j = Σ_k exp(log w_jk N_jk(o) − c)
/// (no logarithm per state; b̃_j in [0, K]), checked from the smallest max_k of those terms.
/// Otherwise (a state whose density is some e^-640 below the best one's) the step runs in log
/// space, exactly, from log b_j by log-sum-exp over the components. So log p(O) is finite for every
/// observation a state's density does not underflow on, and a result never depends on how the
/// sequence was cut: batch scoring runs these very steps.
///
/// log p(O) is -inf (never NaN) only when every state's log-density is -inf (an observation some
/// 1e150 standard deviations away from every mean); the filter then stays at -inf until reset().
///
/// Example:
///   augur::DensityForwardFilter filter(hmm);
///   filter.observe(Eigen::Vector3d(90.0, 0.2, 1.0));
///   double lp = filter.log_likelihood();
class DensityForwardFilter {
 public:
  explicit DensityForwardFilter(const DensityHmm& hmm);

  /// Forgets every observation.
  void reset();
  /// Adds one observation (D finite values); returns log p(O_1..t).
  /// @throws std::invalid_argument when the size is not D or a value is not finite.
  double observe(const Eigen::Ref<const Eigen::VectorXd>& observation);
  /// The same without the checks, for callers that checked already (batch scoring).
  /// @pre observation points at D finite values.
  void add(const double* observation);

  /// log p(O_1..t | λ); 0 before any observation, -inf once impossible.
  double log_likelihood() const {
    return impossible_ ? -std::numeric_limits<double>::infinity() : log_scale_;
  }
  std::size_t length() const { return length_; }
  bool impossible() const { return impossible_; }
  /// P(q_t = i | O_1..t); π before any observation; all zeros once impossible.
  const Eigen::VectorXd& state_probabilities() const { return alpha_; }

 private:
  friend struct detail::DensityLaneResume;  // the batch lane kernel hands a lane over mid-sequence
  // add() for N <= 16 (P = 4·kBlocks padded states, held in registers), and for any N; both run
  // the same operations, in the same order, per element.
  template <int kBlocks>
  void add_blocks(const double* observation, bool first);
  void add_any_size(const double* observation, bool first);
  // Whether this step can be linear: every positive product α̂(i)·a_ij·b̃_j (or π_j·b̃_j on the
  // first step) stays at or above the safe floor, given the smallest positive b̃_j.
  bool linear_step_allowed(bool first, double smallest_emission) const;
  // The log-space step from log_b_ (log b_j − best).
  void log_space_step(bool first, double best);
  // For K > 1: log_b_ by log-sum-exp over the components, then log_space_step().
  void mixture_log_space_step(const double* observation, bool first);

  std::shared_ptr<const detail::DensityTables> tables_;
  Eigen::VectorXd alpha_;      // α̂_t, summing to 1 (valid unless in_log_)
  Eigen::VectorXd log_alpha_;  // log α̂_t, while in log space
  Eigen::VectorXd log_b_;      // scratch: log b_j(o_t), padded with -inf to whole blocks
  Eigen::VectorXd emission_;   // scratch: b̃_j = exp(log b_j − max_i log b_i), padded (K > 1:
                               // Σ_k exp(c_jk − max c), DensityTables::mixture_emissions)
  Eigen::VectorXd scratch_;
  double alpha_min_ = 0.0;  // smallest positive α̂_t(i)
  bool in_log_ = false;
  bool impossible_ = false;
  std::size_t length_ = 0;
  double log_scale_ = 0.0;
};

/// log p(O | λ); 0 for an empty sequence. The same bits as DensityForwardFilter.
/// @throws std::invalid_argument on a wrong width or a value that is not finite (check_features).
double log_likelihood(const DensityHmm& hmm, const FeatureSequence& observations);

/// log p of many sequences on `threads` worker threads (>= 1): each result has the bits
/// DensityForwardFilter (and log_likelihood) gives that sequence alone, whatever the thread count
/// and the other sequences of the batch.
///
/// Every worker runs the lane kernel (core/src/density_lanes.hpp): eight sequences at once, one
/// per SIMD lane, each lane running the filter's linear steps operation for operation and taking
/// the next sequence when its own ends, so sequences of different lengths share the lanes. A
/// sequence that needs a log-space step, and the last two or fewer still running, are finished by
/// the filter from the exact state their lane reached. With K = 1 this scores a batch faster than
/// the filter one sequence at a time (bench/README.md, "Density HMMs"), and with K > 1 too (the
/// components' exponentials eight lanes at a time).
/// @throws std::invalid_argument when threads < 1, or naming the sequence of a bad value.
std::vector<double> log_likelihoods(const DensityHmm& hmm,
                                    const std::vector<FeatureSequence>& sequences, int threads = 1);
/// The same on the threads of a pool the caller owns (no thread started or stopped).
std::vector<double> log_likelihoods(const DensityHmm& hmm,
                                    const std::vector<FeatureSequence>& sequences,
                                    ThreadPool& pool);

/// Most likely state path, in log space (Rabiner 1989, eq. 105). Ties go to the lowest state.
ViterbiResult viterbi(const DensityHmm& hmm, const FeatureSequence& observations);

/// γ_t(i) = P(q_t = i | O, λ), T×N, from the forward-backward recursion in log space; rows of an
/// impossible sequence are 0. Finite on every valid model and finite sequence.
Eigen::MatrixXd posterior_states(const DensityHmm& hmm, const FeatureSequence& observations);

/// What the model expects k = 1..steps observations after the sequence (row k-1 each):
/// the state distribution P(q_{t+k} | O_1..t) and the mean and per-feature variance of the
/// predictive density p(O_{t+k} | O_1..t) (a mixture over states and components; its moments).
/// All zeros for an impossible sequence.
struct FeaturePrediction {
  Eigen::MatrixXd states;    ///< steps × N
  Eigen::MatrixXd mean;      ///< steps × D
  Eigen::MatrixXd variance;  ///< steps × D
};
/// @throws std::invalid_argument when steps < 0 or on a bad observation.
FeaturePrediction predict_features(const DensityHmm& hmm, const FeatureSequence& observations,
                                   int steps);

struct SampledFeatures {
  std::vector<int> states;
  FeatureSequence observations;  ///< length × D
};

/// Draws `count` sequences of `length` observations; the same seed gives the same sequences on
/// every platform (std::mt19937_64 with hand-written draws: a state, a component, then D
/// Box-Muller normals).
std::vector<SampledFeatures> sample(const DensityHmm& hmm, int count, int length,
                                    std::uint64_t seed);

}  // namespace augur
