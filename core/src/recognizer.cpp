// recognizer.cpp: exclusive posterior, the paper's non-exclusive likelihood, recogniser sets.
#include "augur/core/recognizer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace augur {

std::vector<double> exclusive_posterior(const std::vector<double>& log_p) {
  std::vector<double> posterior(log_p.size(), 0.0);
  exclusive_posterior(log_p.data(), log_p.size(), posterior.data());
  return posterior;
}

void exclusive_posterior(const double* log_p, std::size_t n, double* posterior) {
  std::fill(posterior, posterior + n, 0.0);
  double largest = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) largest = std::max(largest, log_p[i]);
  if (!std::isfinite(largest)) return;
  // log Σ_j P_j = m + log Σ_j exp(log P_j - m), with m the largest term.
  double sum = 0.0;
  for (std::size_t i = 0; i < n; ++i) sum += std::exp(log_p[i] - largest);
  const double log_total = largest + std::log(sum);
  for (std::size_t i = 0; i < n; ++i) posterior[i] = std::exp(log_p[i] - log_total);
}

int most_likely(const std::vector<double>& posterior) {
  return most_likely(posterior.data(), posterior.size());
}

int most_likely(const double* posterior, std::size_t n) {
  int best = -1;
  double best_value = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    if (posterior[i] > best_value) {
      best_value = posterior[i];
      best = static_cast<int>(i);
    }
  }
  return best;
}

Likelihood nonexclusive_likelihood(double log_p, std::size_t t, double expected_length,
                                   const std::vector<NormalizerBound>& normalizer,
                                   double log_growth) {
  if (normalizer.empty()) {
    throw std::invalid_argument(
        "nonexclusive_likelihood needs a normaliser (compute it with augur::with_normalizer)");
  }
  if (t == 0) return {0.0, true};
  const bool beyond_table = t > normalizer.size();
  const NormalizerBound& bound = normalizer[std::min(t, normalizer.size()) - 1];
  const bool exact = bound.exact && !beyond_table;
  if (!std::isfinite(log_p) || !std::isfinite(bound.log_upper)) return {0.0, exact};
  const double log_upper =
      beyond_table ? bound.log_upper + static_cast<double>(t - normalizer.size()) * log_growth
                   : bound.log_upper;
  const double fraction = std::min(static_cast<double>(t), expected_length) / expected_length;
  const double value = std::exp(log_p - log_upper) * fraction;
  // A certified upper bound keeps the ratio at most 1 but for rounding, which alone is clamped.
  // Above that the normaliser is not an upper bound for this sequence: L is reported as it is,
  // above 1, and not exact.
  constexpr double kRounding = 1e-9;
  if (value > 1.0 + kRounding) return {value, false};
  return {std::min(value, 1.0), exact};
}

namespace {

// The models of a set share one encoder and each has a normaliser [augur.recognizer.501/502].
template <class Model>
void check_set(const std::vector<std::shared_ptr<const Model>>& models) {
  for (const auto& model : models) {
    if (model->encoder.key() != models.front()->encoder.key()) {
      throw Error("augur.recognizer.501", model->name, "/encoder",
                  "encoder differs from that of \"" + models.front()->name +
                      "\"; a recogniser set needs one shared encoder");
    }
    if (model->normalizer.empty()) {
      throw Error("augur.recognizer.502", model->name, "/normalizer",
                  "the model has no normaliser; a recogniser needs one (augur::with_normalizer)");
    }
  }
}

// Every model's score after `length` observations with log P `log_p`, and each model's
// normaliser growth per step past its table (nullptr: 0 for every model); returns the most likely
// model's index (-1 before any observation).
template <class Model>
int score_models(const std::vector<std::shared_ptr<const Model>>& models,
                 const std::vector<double>& log_p, const double* log_growth, std::size_t length,
                 std::vector<ModelScore>& scores) {
  const std::vector<double> posterior = exclusive_posterior(log_p);
  for (std::size_t i = 0; i < models.size(); ++i) {
    const Model& model = *models[i];
    const Likelihood likelihood = nonexclusive_likelihood(
        log_p[i], length, model.expected_length, model.normalizer,
        log_growth != nullptr ? log_growth[i] : 0.0);
    ModelScore& score = scores[i];
    score.log_p = log_p[i];
    score.posterior = length == 0 ? 0.0 : posterior[i];
    score.likelihood = likelihood.value;
    score.normalizer_exact = likelihood.exact;
    score.fraction = static_cast<double>(length) / model.expected_length;
    score.occurring = length > 0 && likelihood.value >= model.threshold;
  }
  return length == 0 ? -1 : augur::most_likely(posterior);
}

std::vector<int> occurring_indices(const std::vector<ModelScore>& scores) {
  std::vector<int> indices;
  for (std::size_t i = 0; i < scores.size(); ++i) {
    if (scores[i].occurring) indices.push_back(static_cast<int>(i));
  }
  return indices;
}

}  // namespace

double density_log_growth(const DensityHmm& hmm) {
  double largest = -std::numeric_limits<double>::infinity();
  for (const GaussianMixture& b : hmm.emissions()) {
    double peak = 0.0;  // Σ_k w_k max_o N_k(o) >= max_o b(o)
    for (Eigen::Index k = 0; k < b.weights.size(); ++k) {
      double log_peak = 0.0;
      for (Eigen::Index d = 0; d < b.variances.cols(); ++d) {
        log_peak -= 0.5 * std::log(2.0 * M_PI * b.variances(k, d));
      }
      peak += b.weights(k) * std::exp(log_peak);
    }
    largest = std::max(largest, std::log(peak));
  }
  return largest;
}

RecognizerSet::RecognizerSet(std::vector<std::shared_ptr<const BehaviorModel>> models)
    : models_(std::move(models)) {
  check_set(models_);
  for (const auto& model : models_) filters_.emplace_back(model->hmm);
  num_symbols_ = models_.empty() ? 0 : models_.front()->hmm.num_symbols();
  scores_.resize(models_.size());
  update_scores();
}

void RecognizerSet::reset() {
  for (auto& filter : filters_) filter.reset();
  length_ = 0;
  update_scores();
}

void RecognizerSet::observe(int symbol) {
  for (auto& filter : filters_) filter.observe(symbol);
  ++length_;
  update_scores();
}

void RecognizerSet::update_scores() {
  std::vector<double> log_p(models_.size());
  for (std::size_t i = 0; i < models_.size(); ++i) log_p[i] = filters_[i].log_likelihood();
  most_likely_ = score_models(models_, log_p, nullptr, length_, scores_);
}

std::vector<int> RecognizerSet::occurring() const { return occurring_indices(scores_); }

Eigen::VectorXd RecognizerSet::predict_next_symbol(int model_index) const {
  return filters_.at(static_cast<std::size_t>(model_index)).predict_next_symbol();
}

DensityRecognizerSet::DensityRecognizerSet(
    std::vector<std::shared_ptr<const DensityBehaviorModel>> models)
    : models_(std::move(models)) {
  check_set(models_);
  for (const auto& model : models_) {
    filters_.emplace_back(model->hmm);
    log_growth_.push_back(density_log_growth(model->hmm));
  }
  dimensions_ = models_.empty() ? 0 : models_.front()->hmm.num_dimensions();
  scores_.resize(models_.size());
  update_scores();
}

void DensityRecognizerSet::reset() {
  for (auto& filter : filters_) filter.reset();
  length_ = 0;
  update_scores();
}

void DensityRecognizerSet::observe(const Eigen::Ref<const Eigen::VectorXd>& features) {
  if (filters_.empty()) {
    ++length_;
    return;
  }
  filters_.front().observe(features);  // checks the size and the values, once for the set
  const Eigen::VectorXd contiguous = features;
  for (std::size_t i = 1; i < filters_.size(); ++i) filters_[i].add(contiguous.data());
  ++length_;
  update_scores();
}

void DensityRecognizerSet::update_scores() {
  std::vector<double> log_p(models_.size());
  for (std::size_t i = 0; i < models_.size(); ++i) log_p[i] = filters_[i].log_likelihood();
  most_likely_ = score_models(models_, log_p, log_growth_.data(), length_, scores_);
}

std::vector<int> DensityRecognizerSet::occurring() const { return occurring_indices(scores_); }

const Eigen::VectorXd& DensityRecognizerSet::state_probabilities(int model_index) const {
  return filters_.at(static_cast<std::size_t>(model_index)).state_probabilities();
}

}  // namespace augur
