// recognizer.hpp: online recognition over a set of behaviors that share an encoder.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "augur/core/density_algorithms.hpp"
#include "augur/core/forward_filter.hpp"
#include "augur/core/model.hpp"

namespace augur {

/// Exclusive posterior P(λ_i | O) = P(O|λ_i) / Σ_j P(O|λ_j), computed in log space (log-sum-exp).
/// Entries with log P = -inf get 0; when every entry is -inf all posteriors are 0.
std::vector<double> exclusive_posterior(const std::vector<double>& log_p);
/// The same posteriors, bit for bit, written into posterior[0..n) without allocating (the
/// per-event form for callers that keep their own buffers).
void exclusive_posterior(const double* log_p, std::size_t n, double* posterior);

/// Index of the largest posterior (lowest index on ties), or -1 when all are 0.
int most_likely(const std::vector<double>& posterior);
/// The same for posterior[0..n).
int most_likely(const double* posterior, std::size_t n);

/// The paper's non-exclusive likelihood
///   L_i(t) = P(O_1..t | λ_i) / max_O' P(O'_1..t | λ_i) · min(t, T_i) / T_i.
/// Past T_i the fraction factor saturates at 1: the behavior should be complete, and L then
/// measures how typical the sequence is. For t beyond the normaliser table the last entry is
/// extended by `log_growth` per step (below; for a discrete model it is used as it is, since
/// max P(O_1..t) never increases with t), which overestimates the normaliser, so L is a lower
/// bound; it is reported as not exact. L always uses the certified upper bound of the
/// normaliser, so L is never overestimated. A ratio above 1 by more than rounding (1e-9) means
/// the normaliser is not an upper bound: it is returned as it is, with exact = false, not clamped.
/// @throws std::invalid_argument when `normalizer` is empty (the precondition).
struct Likelihood {
  double value;
  bool exact;
};
///
/// `log_growth` bounds how much the normaliser can grow per step past the table:
/// max_O p(O_1..t+1) ≤ e^log_growth · max_O p(O_1..t). For a discrete model it is 0 (a
/// probability never grows); for a density model it is log max_j max_o b_j(o), which may be
/// positive (density_log_growth()). Past the table, log_upper(T) + (t − T)·log_growth is used.
Likelihood nonexclusive_likelihood(double log_p, std::size_t t, double expected_length,
                                   const std::vector<NormalizerBound>& normalizer,
                                   double log_growth = 0.0);

/// An upper bound on log max_j max_o b_j(o), the most a density model's normaliser can grow by
/// per step: log Σ_k w_jk Π_d (2π σ²_jkd)^(-1/2), the most over states (each component at its
/// mean). See docs/recognition.md.
double density_log_growth(const DensityHmm& hmm);

/// What one model says after t observations.
struct ModelScore {
  double log_p = 0.0;
  double posterior = 0.0;
  double likelihood = 0.0;
  double fraction = 0.0;  ///< t / T_i, not capped
  bool occurring = false;
  bool normalizer_exact = true;
};

/// Online recogniser set (the paper, section "Behavior prediction").
///
/// Holds one ForwardFilter per model; observe() costs O(Σ N_i²). Models are shared immutable
/// snapshots, so a hot-swapped model never changes under a running set.
/// @pre every model has the same encoder key and a computed normaliser (with_normalizer()).
/// @throws augur::Error from the constructor when encoders differ [augur.recognizer.501] or a
///         model has no normaliser [augur.recognizer.502]; std::out_of_range from observe() when
///         a symbol is outside [0, M).
///
/// Example:
///   augur::RecognizerSet set({square, triangle});
///   set.observe(3);
///   auto scores = set.scores();
///   int best = set.most_likely();
class RecognizerSet {
 public:
  explicit RecognizerSet(std::vector<std::shared_ptr<const BehaviorModel>> models);

  void reset();
  void observe(int symbol);

  std::size_t length() const { return length_; }
  int num_symbols() const { return num_symbols_; }
  const std::vector<std::shared_ptr<const BehaviorModel>>& models() const { return models_; }
  const std::vector<ModelScore>& scores() const { return scores_; }
  /// Index of the most likely model, -1 when none is possible.
  int most_likely() const { return most_likely_; }
  /// The set of models whose L_i reached their threshold.
  std::vector<int> occurring() const;
  /// P(O_{t+1} | O_1..t) under model i.
  Eigen::VectorXd predict_next_symbol(int model_index) const;

 private:
  void update_scores();

  std::vector<std::shared_ptr<const BehaviorModel>> models_;
  std::vector<ForwardFilter> filters_;
  std::vector<ModelScore> scores_;
  int num_symbols_ = 0;
  std::size_t length_ = 0;
  int most_likely_ = -1;
};

/// Online recognition over a set of density models that share a feature encoder: the same scores
/// as RecognizerSet (posterior, L_i, fraction, occurring), fed feature vectors.
/// @pre every model has the same encoder key and a computed normaliser.
/// @throws augur::Error from the constructor as RecognizerSet's; std::invalid_argument from
///         observe() on a vector of the wrong size or with a value that is not finite.
class DensityRecognizerSet {
 public:
  explicit DensityRecognizerSet(std::vector<std::shared_ptr<const DensityBehaviorModel>> models);

  void reset();
  void observe(const Eigen::Ref<const Eigen::VectorXd>& features);

  std::size_t length() const { return length_; }
  int num_dimensions() const { return dimensions_; }
  const std::vector<std::shared_ptr<const DensityBehaviorModel>>& models() const { return models_; }
  const std::vector<ModelScore>& scores() const { return scores_; }
  int most_likely() const { return most_likely_; }
  std::vector<int> occurring() const;
  /// P(q_t = i | O_1..t) under model i.
  const Eigen::VectorXd& state_probabilities(int model_index) const;

 private:
  void update_scores();

  std::vector<std::shared_ptr<const DensityBehaviorModel>> models_;
  std::vector<DensityForwardFilter> filters_;
  std::vector<double> log_growth_;
  std::vector<ModelScore> scores_;
  int dimensions_ = 0;
  std::size_t length_ = 0;
  int most_likely_ = -1;
};

}  // namespace augur
