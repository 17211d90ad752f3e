// density_hmm.cpp: validation of (π, A, {b_j}) and the log-density of a Gaussian mixture.
#include "augur/core/density_hmm.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "density_steps.hpp"
#include "forward_step.hpp"
#include "hmm_checks.hpp"

namespace augur {
namespace {

using detail::hmm_error;

std::string shape(Eigen::Index rows, Eigen::Index cols) {
  return std::to_string(rows) + "x" + std::to_string(cols);
}

// Means must be finite; variances finite and at least kMinVariance.
std::optional<Error> check_parameters(const Eigen::MatrixXd& values, const std::string& location,
                                      const char* what, bool variances) {
  for (Eigen::Index k = 0; k < values.rows(); ++k) {
    for (Eigen::Index d = 0; d < values.cols(); ++d) {
      const double value = values(k, d);
      const std::string cell = location + "/" + std::to_string(k) + "/" + std::to_string(d);
      if (!std::isfinite(value)) {
        return hmm_error("augur.model.202", cell, std::string(what) + " is not a finite number");
      }
      if (variances && !(value >= kMinVariance)) {
        return hmm_error("augur.model.205", cell,
                         "variance " + detail::format_number(value) + " is below " +
                             detail::format_number(kMinVariance) + ", expected > 0");
      }
    }
  }
  return std::nullopt;
}

}  // namespace

std::optional<Error> DensityHmm::check(const Eigen::VectorXd& pi, const Eigen::MatrixXd& A,
                                       const std::vector<GaussianMixture>& emissions) {
  if (auto error = detail::check_pi_and_A(pi, A)) return error;
  const auto n = static_cast<std::size_t>(pi.size());
  if (emissions.size() != n) {
    return hmm_error("augur.model.201", "/emissions",
                     "emissions has " + std::to_string(emissions.size()) + " states, expected " +
                         std::to_string(n) + " (N = size of pi)");
  }
  const Eigen::Index components = emissions[0].weights.size();
  const Eigen::Index dimensions = emissions[0].means.cols();
  for (std::size_t j = 0; j < n; ++j) {
    const GaussianMixture& mixture = emissions[j];
    const std::string location = "/emissions/" + std::to_string(j);
    if (mixture.weights.size() < 1) {
      return hmm_error("augur.model.201", location + "/weights",
                       "weights is empty, expected K >= 1 components");
    }
    if (mixture.weights.size() != components) {
      return hmm_error("augur.model.201", location + "/weights",
                       "state " + std::to_string(j) + " has " +
                           std::to_string(mixture.weights.size()) + " components, expected " +
                           std::to_string(components) +
                           " (K of state 0; every state has the same K)");
    }
    if (dimensions < 1) {
      return hmm_error("augur.model.201", "/emissions/0/means/0",
                       "means are empty, expected D >= 1 features");
    }
    for (const auto& [matrix, key] :
         {std::pair{&mixture.means, "means"}, std::pair{&mixture.variances, "variances"}}) {
      if (matrix->rows() != components || matrix->cols() != dimensions) {
        return hmm_error("augur.model.201", location + "/" + key,
                         std::string(key) + " is " + shape(matrix->rows(), matrix->cols()) +
                             ", expected " + shape(components, dimensions) +
                             " (K components × D features)");
      }
    }
    if (auto error = detail::check_row(mixture.weights.transpose(), location + "/weights",
                                       "weights of state " + std::to_string(j),
                                       "weights[" + std::to_string(j) + "]")) {
      return error;
    }
    if (auto error = check_parameters(mixture.means, location + "/means", "mean", false)) {
      return error;
    }
    if (auto error =
            check_parameters(mixture.variances, location + "/variances", "variance", true)) {
      return error;
    }
  }
  return std::nullopt;
}

DensityHmm::DensityHmm(Eigen::VectorXd pi, Eigen::MatrixXd A,
                       std::vector<GaussianMixture> emissions)
    : pi_(std::move(pi)), A_(std::move(A)), emissions_(std::move(emissions)) {
  if (auto error = check(pi_, A_, emissions_)) throw *error;
  detail::renormalise(pi_);
  for (Eigen::Index i = 0; i < A_.rows(); ++i) detail::renormalise(A_.row(i));
  for (GaussianMixture& mixture : emissions_) detail::renormalise(mixture.weights);
  components_ = static_cast<int>(emissions_[0].weights.size());
  dimensions_ = static_cast<int>(emissions_[0].means.cols());
  tables_ = std::make_shared<const detail::DensityTables>(*this);
}

void DensityHmm::log_component_densities(int state, const double* observation, double* out) const {
  tables_->log_component_densities(state, observation, out);
}

double DensityHmm::log_density(int state, const double* observation) const {
  std::vector<double> terms(static_cast<std::size_t>(components_));
  tables_->log_component_densities(state, observation, terms.data());
  return detail::log_sum_exp(terms.data(), components_);
}

void DensityHmm::log_densities(const double* observation, double* out) const {
  std::vector<double> scratch(static_cast<std::size_t>(tables_->padded_components));
  tables_->log_densities(observation, out, scratch.data());
}

namespace detail {

DensityTables::DensityTables(const DensityHmm& hmm)
    : states(hmm.num_states()),
      components(hmm.num_components()),
      dimensions(hmm.num_dimensions()),
      pi_min(std::numeric_limits<double>::infinity()),
      a_min(std::numeric_limits<double>::infinity()) {
  for (int j = 0; j < states; ++j) {
    pi.push_back(hmm.pi()(j));
    log_pi.push_back(std::log(hmm.pi()(j)));
    if (hmm.pi()(j) > 0.0) pi_min = std::min(pi_min, hmm.pi()(j));
  }
  padded_states = (states + kBlock - 1) / kBlock * kBlock;
  A_padded.assign(static_cast<std::size_t>(states) * static_cast<std::size_t>(padded_states), 0.0);
  for (int i = 0; i < states; ++i) {
    for (int j = 0; j < states; ++j) {
      const double a = hmm.A()(i, j);
      A_padded[static_cast<std::size_t>(i * padded_states + j)] = a;
      A.push_back(a);
      log_A.push_back(std::log(a));
      if (a > 0.0) a_min = std::min(a_min, a);
    }
  }
  const double log_two_pi = std::log(2.0 * M_PI);
  for (const GaussianMixture& mixture : hmm.emissions()) {
    for (int k = 0; k < components; ++k) {
      double norm = std::log(mixture.weights(k));
      for (int d = 0; d < dimensions; ++d) {
        const double variance = mixture.variances(k, d);
        norm -= 0.5 * (log_two_pi + std::log(variance));
        means.push_back(mixture.means(k, d));
        precisions.push_back(1.0 / variance);
      }
      log_norm.push_back(norm);
    }
  }
  const int used = states * components;
  padded_components = (used + kBlock - 1) / kBlock * kBlock;
  const auto size = static_cast<std::size_t>(padded_components);
  log_norm_padded.assign(size, -std::numeric_limits<double>::infinity());
  means_by_feature.assign(size * static_cast<std::size_t>(dimensions), 0.0);
  precisions_by_feature.assign(size * static_cast<std::size_t>(dimensions), 0.0);
  for (std::size_t c = 0; c < static_cast<std::size_t>(used); ++c) {
    log_norm_padded[c] = log_norm[c];
    for (std::size_t d = 0; d < static_cast<std::size_t>(dimensions); ++d) {
      means_by_feature[d * size + c] = means[c * static_cast<std::size_t>(dimensions) + d];
      precisions_by_feature[d * size + c] =
          precisions[c * static_cast<std::size_t>(dimensions) + d];
    }
  }
  const auto width = static_cast<std::size_t>(padded_states);
  const auto count = static_cast<std::size_t>(components);
  mixture_log_norm.assign(count * width, -std::numeric_limits<double>::infinity());
  mixture_means.assign(static_cast<std::size_t>(dimensions) * count * width, 0.0);
  mixture_precisions.assign(static_cast<std::size_t>(dimensions) * count * width, 0.0);
  for (std::size_t j = 0; j < static_cast<std::size_t>(states); ++j) {
    for (std::size_t k = 0; k < count; ++k) {
      const std::size_t c = j * count + k;
      mixture_log_norm[k * width + j] = log_norm[c];
      for (std::size_t d = 0; d < static_cast<std::size_t>(dimensions); ++d) {
        const std::size_t at = (d * count + k) * width + j;
        mixture_means[at] = means[c * static_cast<std::size_t>(dimensions) + d];
        mixture_precisions[at] = precisions[c * static_cast<std::size_t>(dimensions) + d];
      }
    }
  }
}

}  // namespace detail
}  // namespace augur
