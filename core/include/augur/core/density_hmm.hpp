// density_hmm.hpp: a validated HMM over feature vectors whose states emit mixtures of diagonal
// Gaussians, λ = (π, A, {b_j}).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <vector>

#include "augur/core/error.hpp"

namespace augur {

namespace detail {
struct DensityTables;  // kernel layout of (π, A, {b_j}); see core/src/density_steps.hpp
}

/// A sequence of feature vectors, one observation per row: T × D, row-major (the memory layout
/// of a C-ordered NumPy array of shape (T, D)).
using FeatureSequence = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// Variances below this are rejected: 1 / variance must stay finite, so that a density is never
/// NaN (0 · ∞) at its own mean. Trainers floor variances far above it (VarianceFloor in
/// density_training.hpp).
inline constexpr double kMinVariance = 1e-300;

/// The emission density of one state, a mixture of K diagonal Gaussians over D features:
///   b(o) = Σ_k w_k Π_d N(o_d; μ_kd, σ²_kd).
/// K = 1 is a plain diagonal Gaussian.
struct GaussianMixture {
  Eigen::VectorXd weights;    ///< K, each >= 0, summing to 1
  Eigen::MatrixXd means;      ///< K × D, finite
  Eigen::MatrixXd variances;  ///< K × D, finite, >= kMinVariance
};

/// An HMM with N states over D-dimensional feature vectors (Rabiner 1989, section IV.A: "continuous
/// observation densities in HMMs"), every state's emission a GaussianMixture with the same K and D.
///
///   - `pi(i)`   = P(q_1 = i), size N;
///   - `A(i, j)` = P(q_{t+1} = j | q_t = i), N×N, each row sums to 1;
///   - `emissions()[j]` = b_j, the density of O_t given q_t = j.
///
/// The constructor validates everything, as Hmm does; π and the rows of A and of every weight
/// vector are divided by their sum when they pass the tolerance. A constructed DensityHmm is
/// always valid and immutable. Densities are evaluated in log space (log b_j(o) is finite for
/// every finite o that is not astronomically far from a mean, and -inf, never NaN, beyond that).
/// @throws augur::Error when a shape is wrong [augur.model.201], a value is not finite
///         [augur.model.202], a probability is negative [augur.model.203], a row does not sum to 1
///         [augur.model.204] or a variance is below kMinVariance [augur.model.205]. The location
///         is a JSON pointer relative to the HMM object, e.g. "/emissions/2/variances/0/1".
///
/// Example:
///   augur::DensityHmm hmm(pi, A, {augur::GaussianMixture{w0, mu0, var0}, ...});
///   double lp = augur::log_likelihood(hmm, observations);  // density_algorithms.hpp
class DensityHmm {
 public:
  DensityHmm(Eigen::VectorXd pi, Eigen::MatrixXd A, std::vector<GaussianMixture> emissions);

  int num_states() const { return static_cast<int>(pi_.size()); }
  /// D, the length of every feature vector.
  int num_dimensions() const { return dimensions_; }
  /// K, the mixture components of every state.
  int num_components() const { return components_; }
  const Eigen::VectorXd& pi() const { return pi_; }
  const Eigen::MatrixXd& A() const { return A_; }
  const std::vector<GaussianMixture>& emissions() const { return emissions_; }

  /// log w_jk + log N(o; μ_jk, diag σ²_jk) for k = 0..K-1 into out[0..K).
  /// @pre `observation` points at D finite values (the algorithms check them first).
  void log_component_densities(int state, const double* observation, double* out) const;
  /// log b_j(o) (log-sum-exp over the components).
  double log_density(int state, const double* observation) const;
  /// log b_j(o) for every state into out[0..N).
  void log_densities(const double* observation, double* out) const;

  /// Returns the first broken rule, or nothing when the parameters form a valid DensityHmm.
  static std::optional<Error> check(const Eigen::VectorXd& pi, const Eigen::MatrixXd& A,
                                    const std::vector<GaussianMixture>& emissions);

  /// The parameters in the layout the algorithms read; shared by copies of this model and by
  /// every DensityForwardFilter made from it (immutable, so sharing is safe across threads).
  const std::shared_ptr<const detail::DensityTables>& tables() const { return tables_; }

 private:
  Eigen::VectorXd pi_;
  Eigen::MatrixXd A_;
  std::vector<GaussianMixture> emissions_;
  int dimensions_ = 0;
  int components_ = 0;
  std::shared_ptr<const detail::DensityTables> tables_;
};

}  // namespace augur
