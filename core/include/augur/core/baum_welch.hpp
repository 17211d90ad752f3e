// baum_welch.hpp: Baum-Welch re-estimation over many variable-length sequences.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "augur/core/algorithms.hpp"
#include "augur/core/hmm.hpp"

namespace augur {

struct BaumWelchOptions {
  /// Maximum number of iterations, >= 0. With tolerance == 0, exactly this many are run.
  int max_iterations = 100;
  /// Stop when L_k - L_{k-1} < tolerance · max(|L_{k-1}|, 1) (relative improvement, absolute
  /// below |L| = 1 so that it never divides by zero). >= 0; 0 disables the test.
  double tolerance = 0.0;
  /// Dirichlet pseudocount (added to the expected count) of every parameter that is not a
  /// structural zero, in every matrix; >= 0. pi_pseudocount, A_pseudocount and B_pseudocount
  /// override it for one matrix each.
  double pseudocount = 0.0;
  std::optional<double> pi_pseudocount;
  std::optional<double> A_pseudocount;
  std::optional<double> B_pseudocount;
  /// A frozen matrix keeps its initial values through every iteration.
  bool freeze_pi = false;
  bool freeze_A = false;
  bool freeze_B = false;
  /// Per-sequence weights (finite, >= 0), one per sequence; empty means all 1. A sequence's
  /// expected counts are multiplied by its weight, and L is the weighted sum of log P.
  std::vector<double> weights;
  /// Worker threads over sequences, >= 1; 1 runs on the calling thread. Results do not depend on
  /// it. Made for each E-step and joined after it, unless `pool` is set.
  int threads = 1;
  /// Threads the caller owns, to run every E-step on instead (then `threads` is not used); must
  /// outlive the call. Saves starting threads every iteration (about 26 µs each).
  ThreadPool* pool = nullptr;
  /// Called after each iteration with (iteration, log-likelihood before it); may be empty.
  std::function<void(int, double)> on_iteration;
};

/// The first broken rule of `options` for `sequence_count` sequences (max_iterations < 0, a
/// negative or non-finite tolerance or pseudocount, threads < 1, weights of the wrong count or
/// negative), as augur::Error [augur.train.302] naming the option; nothing when they are valid.
std::optional<Error> check_options(const BaumWelchOptions& options, std::size_t sequence_count);

struct BaumWelchResult {
  Hmm model;
  /// L_0..L_n: total (weighted) log-likelihood of the used sequences under the model after k
  /// iterations.
  std::vector<double> loglik_history;
  /// Indices of sequences skipped because they are impossible under the initial model (or empty,
  /// or of weight 0).
  std::vector<std::size_t> skipped_sequences;
  int iterations = 0;
  bool converged = false;
};

/// Baum-Welch (Rabiner 1989, eqs. 40a-c and 109-110 for several sequences), started from `initial`.
///
/// Conventions (those of tests/data/hmm): sequence weights w_s (1 unless given); π re-estimated
/// as Σ_s w_s γ_1 / Σ_s w_s; a_ij = Σ w ξ / Σ_{t<T} w γ; b_j(k) = Σ_{O_t=k} w γ / Σ w γ.
/// With a pseudocount c for a matrix, c is added to the numerator of every parameter of that
/// matrix that is not a structural zero, and the denominator grows by c times their count (the
/// MAP estimate under a Dirichlet(c + 1) prior).
/// A structural zero (a parameter that is 0 in `initial`) stays exactly 0, pseudocounts included.
/// A row whose total (expected count plus pseudocounts) is 0 — a state never visited, without
/// pseudocounts — is left unchanged; with a pseudocount c > 0 an unvisited row becomes uniform
/// over its non-structural entries (pseudocounts only). Every re-estimated row is renormalised
/// to sum to 1 (as on load), so rounding never accumulates.
/// The log-likelihood never decreases (up to rounding) without pseudocounts.
/// @throws augur::Error [augur.train.302] on invalid options (check_options), [augur.train.301]
///         when no sequence is usable; std::out_of_range on a symbol outside [0, M).
BaumWelchResult baum_welch(const Hmm& initial, const std::vector<Sequence>& sequences,
                           const BaumWelchOptions& options = {});

struct TrainingOptions {
  int states = 4;
  int restarts = 1;
  std::uint64_t seed = 1;
  BaumWelchOptions baum_welch;
  /// Called after each restart with (restart index, final log-likelihood).
  std::function<void(int, double)> on_restart;
};

struct TrainingResult {
  BaumWelchResult best;
  int best_restart = 0;
  std::vector<double> restart_logliks;
};

/// Trains from scratch: `restarts` seeded random initial models (random_hmm), each run through
/// Baum-Welch; keeps the one with the highest final log-likelihood.
/// @throws augur::Error [augur.train.302] when states < 1 or restarts < 1, or on invalid options.
TrainingResult train(int num_symbols, const std::vector<Sequence>& sequences,
                     const TrainingOptions& options);

/// Free parameters of an HMM: for π and each row of A and B, its positive entries minus one (a
/// structural zero is not a parameter, and each row's sum-to-1 removes one).
int free_parameters(const Hmm& hmm);

/// How select_model() compares the candidate sizes.
enum class SelectionCriterion {
  /// Bayesian information criterion −2 L + p ln(T_total) on the training data (lowest wins).
  bic,
  /// log-likelihood of held-out sequences (every `heldout_every`-th one, not trained on; highest
  /// wins).
  heldout,
};

struct SelectionOptions {
  int min_states = 2;
  int max_states = 8;
  SelectionCriterion criterion = SelectionCriterion::bic;
  /// With heldout: sequence s is held out when s % heldout_every == heldout_every - 1 (>= 2).
  int heldout_every = 5;
  /// Restarts, seed and Baum-Welch options for every size (`states` is ignored).
  TrainingOptions training;
};

struct SelectionCandidate {
  int states = 0;
  int parameters = 0;           ///< free_parameters() of the trained model
  double loglik = 0.0;          ///< final log-likelihood on the training sequences
  double bic = 0.0;             ///< −2 loglik + parameters · ln(training observations)
  double heldout_loglik = 0.0;  ///< log-likelihood of the held-out sequences (heldout only)
};

struct SelectionResult {
  TrainingResult best;  ///< the winning size's training
  int best_states;
  std::vector<SelectionCandidate> candidates;  ///< one per size, min_states..max_states
  std::vector<std::size_t> heldout;            ///< indices of the held-out sequences
};

/// Model selection over N = min_states..max_states: trains each size with train() and keeps the
/// best by the criterion (ties to the smaller N). With heldout, sizes are trained on the other
/// sequences only; a held-out sequence impossible under a candidate makes its held-out
/// log-likelihood -inf.
/// @throws augur::Error [augur.train.302] when min_states < 1, max_states < min_states,
///         heldout_every < 2, or heldout leaves no sequence to train on or none to score.
SelectionResult select_model(int num_symbols, const std::vector<Sequence>& sequences,
                             const SelectionOptions& options);

/// A random valid HMM, reproducible from the seed: every entry of π, A and B is drawn uniformly
/// from [0.2, 1.2) and each row divided by its sum (not a Dirichlet draw: entries stay within a
/// factor 6 of each other, so no state starts out dead).
Hmm random_hmm(int num_states, int num_symbols, std::uint64_t seed);

}  // namespace augur
