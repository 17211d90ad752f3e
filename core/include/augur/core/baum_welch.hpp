// baum_welch.hpp: Baum-Welch re-estimation over many variable-length sequences.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "augur/core/algorithms.hpp"
#include "augur/core/hmm.hpp"

namespace augur {

struct BaumWelchOptions {
  /// Maximum number of iterations. With tolerance == 0, exactly this many are run.
  int max_iterations = 100;
  /// Stop when (L_k - L_{k-1}) / |L_{k-1}| < tolerance. 0 disables the test.
  double tolerance = 0.0;
  /// Pseudocount added to every expected count whose parameter is not a structural zero.
  double pseudocount = 0.0;
  /// Worker threads over sequences; 1 runs on the calling thread. Results do not depend on it.
  int threads = 1;
  /// Called after each iteration with (iteration, log-likelihood before it); may be empty.
  std::function<void(int, double)> on_iteration;
};

struct BaumWelchResult {
  Hmm model;
  /// L_0..L_n: total log-likelihood of the used sequences under the model after k iterations.
  std::vector<double> loglik_history;
  /// Indices of sequences skipped because they are impossible under the initial model (or empty).
  std::vector<std::size_t> skipped_sequences;
  int iterations = 0;
  bool converged = false;
};

/// Baum-Welch (Rabiner 1989, eqs. 40a-c and 109-110 for several sequences), started from `initial`.
///
/// Conventions (those of tests/data/hmm): equal sequence weights; π re-estimated as the mean of
/// γ_1; a_ij = Σξ / Σ_{t<T} γ; b_j(k) = Σ_{O_t=k} γ / Σ γ; a row whose denominator is 0 is left
/// unchanged; a parameter that is 0 in `initial` stays 0 (structural zero), pseudocounts included.
/// The log-likelihood never decreases (up to rounding) without pseudocounts.
/// @throws augur::Error when no sequence is usable, std::out_of_range on a symbol outside [0, M).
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

/// Trains from scratch: `restarts` seeded random initial models (Dirichlet-like draws), each run
/// through Baum-Welch; keeps the one with the highest final log-likelihood.
TrainingResult train(int num_symbols, const std::vector<Sequence>& sequences,
                     const TrainingOptions& options);

/// A random valid HMM, reproducible from the seed.
Hmm random_hmm(int num_states, int num_symbols, std::uint64_t seed);

}  // namespace augur
