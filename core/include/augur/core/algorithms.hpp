// algorithms.hpp: batch HMM operations: likelihood, Viterbi, posteriors and sampling.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <vector>

#include "augur/core/hmm.hpp"
#include "augur/core/thread_pool.hpp"

namespace augur {

using Sequence = std::vector<int>;

/// log P(O | λ) by the scaled forward recursion (Rabiner 1989, eqs. 19-21, 91-92);
/// -inf for an impossible sequence, 0 for an empty one.
/// @throws std::out_of_range when a symbol is outside [0, M).
double log_likelihood(const Hmm& hmm, const Sequence& sequence);

/// log P(O | λ) of many sequences. Sequences are interleaved sixteen at a time across SIMD lanes;
/// each result is bit-identical to log_likelihood() and to ForwardFilter (a sequence whose
/// forward vector leaves the linear kernels' range is scored again by the filter's steps).
std::vector<double> log_likelihoods(const Hmm& hmm, const std::vector<Sequence>& sequences);

/// The same on `threads` worker threads (>= 1; 1 runs on the calling thread); the results do not
/// depend on the thread count, bit for bit.
/// @throws std::invalid_argument when threads < 1.
std::vector<double> log_likelihoods(const Hmm& hmm, const std::vector<Sequence>& sequences,
                                    int threads);

/// The same on the threads of a pool the caller owns (all of them, the calling thread among
/// them): no thread is started or stopped. The results are those of one thread, bit for bit.
std::vector<double> log_likelihoods(const Hmm& hmm, const std::vector<Sequence>& sequences,
                                    ThreadPool& pool);

/// Many sequences stored one after another in one buffer, seen without a copy (NumPy's
/// concatenated X with its lengths, a 2-D array's rows, a file read in one piece): sequence s is
/// symbols[offsets[s]] .. symbols[offsets[s + 1] - 1]. offsets has count + 1 non-decreasing
/// entries (not read when count is 0); offsets[0] need not be 0. The buffer and the offsets must
/// outlive the view.
class SequenceBatch {
 public:
  /// A template only so that a braced list of sequences such as {{0}, {0}, {1}} never converts
  /// to a batch (a 0 would be a null pointer): it keeps calling the std::vector overloads.
  template <
      class Symbol, class Offset,
      std::enable_if_t<std::is_same_v<Symbol, int> && std::is_same_v<Offset, std::size_t>, int> = 0>
  SequenceBatch(const Symbol* symbols, const Offset* offsets, std::size_t count)
      : symbols_(symbols), offsets_(offsets), count_(count) {}

  /// The number of sequences.
  std::size_t size() const { return count_; }
  /// Where sequence s starts in the buffer (s <= size(): offset(size()) is where the last ends).
  std::size_t offset(std::size_t s) const { return offsets_[s]; }
  /// The first symbol of sequence s (s < size()).
  const int* symbols(std::size_t s) const { return symbols_ + offsets_[s]; }
  /// The length of sequence s (s < size()).
  std::size_t length(std::size_t s) const { return offsets_[s + 1] - offsets_[s]; }

 private:
  const int* symbols_;
  const std::size_t* offsets_;
  std::size_t count_;
};

/// log_likelihoods() of the sequences of a flat batch: the same implementation, the same bits
/// and the same errors (an out-of-range symbol names the sequence and position as above).
/// @throws std::invalid_argument when threads < 1 or an offset is below the one before it;
///         std::out_of_range when a symbol is outside [0, M).
std::vector<double> log_likelihoods(const Hmm& hmm, const SequenceBatch& sequences,
                                    int threads = 1);
/// The same on a pool the caller owns.
std::vector<double> log_likelihoods(const Hmm& hmm, const SequenceBatch& sequences,
                                    ThreadPool& pool);

struct ViterbiResult {
  std::vector<int> path;   ///< most likely state sequence q_1..q_T; empty when impossible
  double log_probability;  ///< log P(O, Q* | λ); -inf when impossible
};

/// Most likely state path (Rabiner 1989, eqs. 105 in log space). Ties go to the lowest state index.
ViterbiResult viterbi(const Hmm& hmm, const Sequence& sequence);

/// γ_t(i) = P(q_t = i | O, λ) (Rabiner 1989, eq. 27), T×N; rows of an impossible sequence are 0.
/// Finite (never NaN) on every valid model and sequence: see detail::posteriors.
Eigen::MatrixXd posterior_states(const Hmm& hmm, const Sequence& sequence);

/// Maximum a posteriori state of each step, argmax_i γ_t(i) (ties to the lowest index); -1 for
/// an all-zero row (an impossible sequence).
std::vector<int> posterior_decode(const Eigen::MatrixXd& gamma);

/// P(O_{t+k} = o | O_1..t, λ) for k = 1..steps (row k-1, size M each, summing to 1), where t is
/// the length of `sequence`; all zeros for an impossible sequence.
/// @throws std::invalid_argument when steps < 0; std::out_of_range on a symbol outside [0, M).
Eigen::MatrixXd predict_symbols(const Hmm& hmm, const Sequence& sequence, int steps);

struct SampledSequence {
  std::vector<int> states;
  std::vector<int> symbols;
};

/// Draws `count` sequences of `length` symbols; the same seed gives the same sequences on every
/// platform (std::mt19937_64 with hand-written draws, no std distributions).
std::vector<SampledSequence> sample(const Hmm& hmm, int count, int length, std::uint64_t seed);

}  // namespace augur
