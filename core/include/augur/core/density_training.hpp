// density_training.hpp: training of a DensityHmm: Baum-Welch for Gaussian mixtures, k-means and
// random initial models, seeded restarts and model selection.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "augur/core/baum_welch.hpp"
#include "augur/core/density_hmm.hpp"
#include "augur/core/error.hpp"

namespace augur {

/// The smallest variance a trainer gives any component in feature d:
///   f_d = max(absolute_d, relative · s²_d, kMinVariance),
/// where absolute_d is per_feature[d] when per_feature is given (else `absolute`) and s²_d is
/// the pooled variance of feature d over every observation trained on (weighted by the sequence
/// weights). The larger of the absolute and the relative floor wins. The defaults floor each
/// feature at 1/1000 of its data variance, and a feature that is constant in all the data at
/// 1e-9; both 0 leave only kMinVariance, which a DensityHmm needs to stay valid.
struct VarianceFloor {
  double absolute = 1e-9;           ///< finite, >= 0
  std::vector<double> per_feature;  ///< D values, finite, >= 0; empty: `absolute` for every d
  double relative = 1e-3;           ///< fraction of the pooled data variance; finite, >= 0
};

/// Baum-Welch options for a DensityHmm; the fields shared with BaumWelchOptions mean the same.
struct DensityBaumWelchOptions {
  /// Maximum number of iterations, >= 0. With tolerance == 0, exactly this many are run.
  int max_iterations = 100;
  /// Stop when L_k - L_{k-1} < tolerance · max(|L_{k-1}|, 1); >= 0, 0 disables the test.
  double tolerance = 0.0;
  /// Dirichlet pseudocount of every parameter of π, A and the mixture weights that is not a
  /// structural zero; >= 0. pi_, A_ and weights_pseudocount override it for one of them each.
  /// Means and variances take no pseudocount.
  double pseudocount = 0.0;
  std::optional<double> pi_pseudocount;
  std::optional<double> A_pseudocount;
  std::optional<double> weights_pseudocount;
  /// A frozen part keeps its initial values through every iteration; freeze_emissions freezes
  /// the weights, means and variances of every state.
  bool freeze_pi = false;
  bool freeze_A = false;
  bool freeze_emissions = false;
  /// Per-sequence weights (finite, >= 0), one per sequence; empty means all 1.
  std::vector<double> weights;
  /// Worker threads over sequences, >= 1. Results do not depend on it, bit for bit. Made for each
  /// E-step and joined after it, unless `pool` is set.
  int threads = 1;
  /// Threads the caller owns, to run every E-step on instead (then `threads` is not used); must
  /// outlive the call.
  ThreadPool* pool = nullptr;
  /// Applied to every re-estimated variance (not to the initial model's).
  VarianceFloor variance_floor;
  /// Called after each iteration with (iteration, log-likelihood before it); may be empty.
  std::function<void(int, double)> on_iteration;
};

/// The first broken rule of `options` for `sequence_count` sequences of `dimensions` features:
/// those of check_options(BaumWelchOptions) (max_iterations, tolerance, pseudocount,
/// pi_pseudocount, A_pseudocount, threads, weights, weights/S), then weights_pseudocount,
/// variance_floor/absolute, variance_floor/per_feature (count), variance_floor/per_feature/D
/// and variance_floor/relative; as augur::Error [augur.train.302] whose location names the
/// option. Nothing when they are valid.
std::optional<Error> check_options(const DensityBaumWelchOptions& options,
                                   std::size_t sequence_count, int dimensions);

/// The floor f_d of VarianceFloor for these sequences (those of weight 0 and empty ones do not
/// count); D values. The options must be valid (check_options) and the sequences finite.
Eigen::VectorXd effective_variance_floor(const VarianceFloor& floor, int dimensions,
                                         const std::vector<FeatureSequence>& sequences,
                                         const std::vector<double>& weights = {});

struct DensityBaumWelchResult {
  DensityHmm model;
  /// L_0..L_n: total (weighted) log-likelihood of the used sequences under the model after k
  /// iterations.
  std::vector<double> loglik_history;
  /// Sequences skipped: empty, of weight 0, or impossible under a model of the run.
  std::vector<std::size_t> skipped_sequences;
  int iterations = 0;
  bool converged = false;
  /// The floor f_d applied to the re-estimated variances (D values).
  Eigen::VectorXd variance_floor;
};

/// Baum-Welch for Gaussian-mixture emissions (Rabiner 1989, eqs. 40a-b for π and A and
/// eqs. 52-54 for the mixtures, summed over sequences with weights w_s), from `initial`:
///   γ_t(j, k) = γ_t(j) · w_jk N(O_t; μ_jk, σ²_jk) / b_j(O_t),
///   w_jk = Σ w_s Σ_t γ_t(j, k) / Σ w_s Σ_t γ_t(j),
///   μ_jk = Σ w_s Σ_t γ_t(j, k) O_t / Σ w_s Σ_t γ_t(j, k),
///   σ²_jkd = max(f_d, Σ w_s Σ_t γ_t(j, k) (O_td − μ_jkd)² / Σ w_s Σ_t γ_t(j, k)).
/// π and A are re-estimated as baum_welch() does (the same pseudocounts, structural zeros and
/// unvisited rows); the weights of a state are a row like those of B. Everything is computed in
/// log space; the variances around the previous means, so no sum cancels.
///
/// A component with no responsibility (Σ γ_t(j, k) = 0: a structural zero, a state never
/// visited, or a mean too far from every observation) keeps its mean and variances unchanged;
/// without a pseudocount its weight becomes 0. So does a component whose statistics overflow
/// (data beyond some 1e150 in magnitude). The floor keeps every re-estimated variance at or
/// above f_d, so no component collapses onto a single repeated value.
///
/// The log-likelihood never decreases (up to rounding) without pseudocounts: the floor is a
/// constrained M-step (for each variance the expected log-likelihood only grows towards its
/// unconstrained maximum), so this holds with the floor active too, from the first model whose
/// variances satisfy it.
/// @throws augur::Error [augur.train.302] on invalid options, [augur.train.301] when no sequence
///         is usable; std::invalid_argument naming the sequence ("sequence 3: step 7, feature 1
///         is NaN, ...") on a wrong width or a value that is not finite (check_features).
DensityBaumWelchResult density_baum_welch(const DensityHmm& initial,
                                          const std::vector<FeatureSequence>& sequences,
                                          const DensityBaumWelchOptions& options = {});

/// Options of the initial models.
struct DensityInitOptions {
  /// Lloyd iterations of each k-means at most (>= 0); they stop early once no label changes.
  int kmeans_iterations = 50;
  /// Added to every count taken from the cluster labels (π, A, the mixture weights); > 0, so
  /// that an initial model has no structural zero.
  double label_pseudocount = 1.0;
  /// Floors the initial variances as the trainer floors its own.
  VarianceFloor variance_floor;
  /// Per-sequence weights, as in DensityBaumWelchOptions (empty: all 1).
  std::vector<double> weights;
};

/// A k-means initial model with `states` states of `components` components, reproducible from
/// the seed on every platform. Features are standardised by their pooled standard deviation
/// (a constant feature is left as it is) for the distances:
///   1. seeded k-means++ over every observation (weighted by its sequence's weight) for N
///      clusters, then Lloyd iterations; a cluster that loses every point keeps its centre;
///   2. within each cluster, the same for K sub-clusters: the component means;
///   3. variances: each sub-cluster's spread around its mean (the cluster's when it has fewer
///      than 2 observations, the pooled data variance when the cluster has too), floored;
///      weights: the sub-clusters' shares plus label_pseudocount each;
///   4. π and A: counted from the cluster label of each observation, along each sequence, plus
///      label_pseudocount each.
/// With fewer distinct observations than clusters some states coincide (still a valid model).
/// @throws augur::Error [augur.train.302] (states, components, kmeans_iterations,
///         label_pseudocount, weights, variance_floor), [augur.train.301] without observations;
///         std::invalid_argument naming a sequence with a bad value or width (widths follow the
///         first non-empty sequence).
DensityHmm kmeans_density_hmm(int states, int components,
                              const std::vector<FeatureSequence>& sequences, std::uint64_t seed,
                              const DensityInitOptions& options = {});

/// A random initial model, reproducible from the seed: every mean an observation drawn from the
/// data (weighted by the sequence weights), every variance the pooled data variance (floored),
/// and π, A and the weights drawn uniformly from [0.2, 1.2) and normalised (as random_hmm).
/// Of `options` only variance_floor and weights matter. Throws as kmeans_density_hmm().
DensityHmm random_density_hmm(int states, int components,
                              const std::vector<FeatureSequence>& sequences, std::uint64_t seed,
                              const DensityInitOptions& options = {});

/// How restarts after the first are initialised.
enum class DensityRestartInit {
  kmeans,  ///< k-means with the restart's seed
  random,  ///< random_density_hmm with the restart's seed
};

struct DensityTrainingOptions {
  int states = 4;
  int components = 1;
  int restarts = 1;
  std::uint64_t seed = 1;
  /// Restart 0 always starts from k-means with `seed`.
  DensityRestartInit restart_init = DensityRestartInit::kmeans;
  /// kmeans_iterations and label_pseudocount of the initial models (DensityInitOptions); their
  /// floor and weights are those of baum_welch.
  int kmeans_iterations = 50;
  double label_pseudocount = 1.0;
  DensityBaumWelchOptions baum_welch;
  /// Called after each restart with (restart index, final log-likelihood).
  std::function<void(int, double)> on_restart;
};

struct DensityTrainingResult {
  DensityBaumWelchResult best;
  int best_restart = 0;
  std::vector<double> restart_logliks;
};

/// Trains from scratch: restart r starts from an initial model with seed
/// seed + r · 0x9E3779B97F4A7C15 (r = 0: `seed`), k-means for r = 0, and then as restart_init
/// says; keeps the restart with the highest final log-likelihood (the first of equals).
/// @throws augur::Error [augur.train.302] when states, components or restarts < 1, or on invalid
///         options; as density_baum_welch() otherwise.
DensityTrainingResult train_density(const std::vector<FeatureSequence>& sequences,
                                    const DensityTrainingOptions& options);

/// Free parameters of a DensityHmm: for π and each row of A, its positive entries minus one; per
/// state, its positive weights minus one plus 2·D per component of positive weight (its means
/// and variances). With every weight positive: K − 1 + 2·K·D per state.
int free_parameters(const DensityHmm& hmm);

/// Heavy tails for noise beyond what the training data had (a contaminated Gaussian, Tukey 1960):
/// every component (w, μ, σ²) of every state becomes two, (1 − weight)·w at (μ, σ²) and weight·w
/// at (μ, scale²·σ²). An event measured with more noise than training saw then costs each model a
/// bounded penalty, about −log(weight / scale^D), instead of one that grows with the square of the
/// error and lets whichever model has the widest variances win. docs/training.md, "Heavy tails".
struct HeavyTails {
  double weight = 0.0;  ///< in [0, 1): 0 leaves the model unchanged
  double scale = 1.0;   ///< the tails' standard deviation over the component's, finite, >= 1
};

/// Why `tails` is invalid [augur.train.302], or nothing.
std::optional<Error> check_heavy_tails(const HeavyTails& tails);

/// `hmm` with heavy tails: K becomes 2K (component k's tail is component K + k), π and A are
/// unchanged, and mirror-tied states stay tied. weight 0 or scale 1 returns `hmm` as it is (the
/// density would be the same).
/// @throws augur::Error [augur.train.302] when check_heavy_tails() fails or a tail's variance
///         is not finite.
DensityHmm with_heavy_tails(const DensityHmm& hmm, const HeavyTails& tails);

struct DensitySelectionOptions {
  int min_states = 2;
  int max_states = 8;
  /// K = min_components..max_components is tried for every N (default K = 1 only).
  int min_components = 1;
  int max_components = 1;
  SelectionCriterion criterion = SelectionCriterion::bic;
  /// With heldout: sequence s is held out when s % heldout_every == heldout_every - 1 (>= 2).
  int heldout_every = 5;
  /// Restarts, seed, initialisation and Baum-Welch options for every size (`states` and
  /// `components` are ignored).
  DensityTrainingOptions training;
};

struct DensitySelectionCandidate {
  int states = 0;
  int components = 0;
  int parameters = 0;           ///< free_parameters() of the trained model
  double loglik = 0.0;          ///< final log-likelihood on the training sequences
  double bic = 0.0;             ///< −2 loglik + parameters · ln(training observations)
  double heldout_loglik = 0.0;  ///< log-likelihood of the held-out sequences (heldout only)
};

struct DensitySelectionResult {
  DensityTrainingResult best;  ///< the winner's training
  int best_states = 0;
  int best_components = 0;
  std::vector<DensitySelectionCandidate> candidates;  ///< N ascending, then K ascending
  std::vector<std::size_t> heldout;                   ///< indices of the held-out sequences
};

/// Model selection over N = min_states..max_states (and K = min_components..max_components), as
/// select_model() does: each size trained with train_density(), the best kept by the criterion,
/// ties to the earlier candidate (smaller N, then smaller K). With heldout, sizes are trained on
/// the other sequences only (their weights kept), and the held-out log-likelihood is the
/// unweighted sum over the held-out sequences (-inf when one is impossible).
/// @throws augur::Error [augur.train.302] when the states or components range is empty or
///         starts below 1, heldout_every < 2, or heldout leaves no sequence to train on or none
///         to score; as train_density() otherwise.
DensitySelectionResult select_density_model(const std::vector<FeatureSequence>& sequences,
                                            const DensitySelectionOptions& options);

}  // namespace augur
