// recognizer.cpp: exclusive posterior, the paper's non-exclusive likelihood, recogniser sets.
#include "augur/core/recognizer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace augur {

std::vector<double> exclusive_posterior(const std::vector<double>& log_p) {
  std::vector<double> posterior(log_p.size(), 0.0);
  double largest = -std::numeric_limits<double>::infinity();
  for (double value : log_p) largest = std::max(largest, value);
  if (!std::isfinite(largest)) return posterior;
  // log Σ_j P_j = m + log Σ_j exp(log P_j - m), with m the largest term.
  double sum = 0.0;
  for (double value : log_p) sum += std::exp(value - largest);
  const double log_total = largest + std::log(sum);
  for (std::size_t i = 0; i < log_p.size(); ++i) posterior[i] = std::exp(log_p[i] - log_total);
  return posterior;
}

int most_likely(const std::vector<double>& posterior) {
  int best = -1;
  double best_value = 0.0;
  for (std::size_t i = 0; i < posterior.size(); ++i) {
    if (posterior[i] > best_value) {
      best_value = posterior[i];
      best = static_cast<int>(i);
    }
  }
  return best;
}

Likelihood nonexclusive_likelihood(double log_p, std::size_t t, double expected_length,
                                   const std::vector<NormalizerBound>& normalizer) {
  if (normalizer.empty()) {
    throw std::invalid_argument(
        "nonexclusive_likelihood needs a normaliser (compute it with augur::with_normalizer)");
  }
  if (t == 0) return {0.0, true};
  const bool beyond_table = t > normalizer.size();
  const NormalizerBound& bound = normalizer[std::min(t, normalizer.size()) - 1];
  const bool exact = bound.exact && !beyond_table;
  if (!std::isfinite(log_p) || !std::isfinite(bound.log_upper)) return {0.0, exact};
  const double fraction = std::min(static_cast<double>(t), expected_length) / expected_length;
  const double value = std::exp(log_p - bound.log_upper) * fraction;
  // A certified upper bound keeps the ratio at most 1 but for rounding, which alone is clamped.
  // Above that the normaliser is not an upper bound for this sequence: L is reported as it is,
  // above 1, and not exact.
  constexpr double kRounding = 1e-9;
  if (value > 1.0 + kRounding) return {value, false};
  return {std::min(value, 1.0), exact};
}

RecognizerSet::RecognizerSet(std::vector<std::shared_ptr<const BehaviorModel>> models)
    : models_(std::move(models)) {
  for (const auto& model : models_) {
    if (model->encoder.key() != models_.front()->encoder.key()) {
      throw Error("augur.recognizer.501", model->name, "/encoder",
                  "encoder differs from that of \"" + models_.front()->name +
                      "\"; a recogniser set needs one shared encoder");
    }
    if (model->normalizer.empty()) {
      throw Error("augur.recognizer.502", model->name, "/normalizer",
                  "the model has no normaliser; a recogniser needs one (augur::with_normalizer)");
    }
    filters_.emplace_back(model->hmm);
  }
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
  const std::vector<double> posterior = exclusive_posterior(log_p);
  for (std::size_t i = 0; i < models_.size(); ++i) {
    const BehaviorModel& model = *models_[i];
    const Likelihood likelihood =
        nonexclusive_likelihood(log_p[i], length_, model.expected_length, model.normalizer);
    ModelScore& score = scores_[i];
    score.log_p = log_p[i];
    score.posterior = length_ == 0 ? 0.0 : posterior[i];
    score.likelihood = likelihood.value;
    score.normalizer_exact = likelihood.exact;
    score.fraction = static_cast<double>(length_) / model.expected_length;
    score.occurring = length_ > 0 && likelihood.value >= model.threshold;
  }
  most_likely_ = length_ == 0 ? -1 : augur::most_likely(posterior);
}

std::vector<int> RecognizerSet::occurring() const {
  std::vector<int> indices;
  for (std::size_t i = 0; i < scores_.size(); ++i) {
    if (scores_[i].occurring) indices.push_back(static_cast<int>(i));
  }
  return indices;
}

Eigen::VectorXd RecognizerSet::predict_next_symbol(int model_index) const {
  return filters_.at(static_cast<std::size_t>(model_index)).predict_next_symbol();
}

}  // namespace augur
