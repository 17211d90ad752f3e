// density_test_support.hpp: random density HMMs and brute force over state paths, for the tests
// of the DensityHmm algorithms (small N and T only: O(N^T)).
#pragma once

#include <cmath>
#include <cstdint>
#include <random>
#include <utility>
#include <vector>

#include "augur/core/density_hmm.hpp"

namespace augur::test {

/// A random DensityHmm with N states, K components and D features: rows of π, A and the weights
/// drawn from [0.05, 1.05), means from [-3, 3), variances from [0.2, 2.2).
inline DensityHmm random_density_hmm(int n, int k, int d, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  auto row = [&](int size) {
    Eigen::VectorXd values(size);
    for (int i = 0; i < size; ++i) values(i) = uniform(rng) + 0.05;
    return Eigen::VectorXd(values / values.sum());
  };
  Eigen::VectorXd pi = row(n);
  Eigen::MatrixXd A(n, n);
  for (int i = 0; i < n; ++i) A.row(i) = row(n).transpose();
  std::vector<GaussianMixture> emissions;
  for (int j = 0; j < n; ++j) {
    GaussianMixture b{row(k), Eigen::MatrixXd(k, d), Eigen::MatrixXd(k, d)};
    for (int c = 0; c < k; ++c) {
      for (int f = 0; f < d; ++f) {
        b.means(c, f) = 6.0 * uniform(rng) - 3.0;
        b.variances(c, f) = 0.2 + 2.0 * uniform(rng);
      }
    }
    emissions.push_back(b);
  }
  return DensityHmm(pi, A, emissions);
}

/// b_j(o) computed directly from the formula (linear, not log space).
inline double direct_density(const DensityHmm& hmm, int state, const double* observation) {
  const GaussianMixture& b = hmm.emissions()[static_cast<std::size_t>(state)];
  double density = 0.0;
  for (int c = 0; c < hmm.num_components(); ++c) {
    double product = b.weights(c);
    for (int f = 0; f < hmm.num_dimensions(); ++f) {
      const double z = observation[f] - b.means(c, f);
      product *= std::exp(-z * z / (2 * b.variances(c, f))) / std::sqrt(2 * M_PI * b.variances(c, f));
    }
    density += product;
  }
  return density;
}

/// Calls visit(path, p(O, path)) for every state path of the sequence.
template <typename Visit>
void for_each_path(const DensityHmm& hmm, const FeatureSequence& observations, Visit visit) {
  const int n = hmm.num_states();
  const auto length = static_cast<std::size_t>(observations.rows());
  std::vector<int> path(length, 0);
  while (true) {
    double p = hmm.pi()(path[0]) * direct_density(hmm, path[0], observations.row(0).data());
    for (std::size_t t = 1; t < length; ++t) {
      p *= hmm.A()(path[t - 1], path[t]) *
           direct_density(hmm, path[t], observations.row(static_cast<Eigen::Index>(t)).data());
    }
    visit(path, p);
    std::size_t k = 0;
    while (k < length && ++path[k] == n) path[k++] = 0;
    if (k == length) break;
  }
}

/// p(O | λ) summed over every state path.
inline double brute_force_density(const DensityHmm& hmm, const FeatureSequence& observations) {
  double total = 0.0;
  for_each_path(hmm, observations, [&](const std::vector<int>&, double p) { total += p; });
  return total;
}

/// The most likely path (first in enumeration order on ties) and log p(O, path).
inline std::pair<std::vector<int>, double> brute_force_viterbi(const DensityHmm& hmm,
                                                                const FeatureSequence& observations) {
  std::vector<int> best;
  double best_p = -1.0;
  for_each_path(hmm, observations, [&](const std::vector<int>& path, double p) {
    if (p > best_p) {
      best_p = p;
      best = path;
    }
  });
  return {best, std::log(best_p)};
}

/// γ_t(j) = Σ over paths through j at t of p(O, path) / p(O).
inline Eigen::MatrixXd brute_force_posteriors(const DensityHmm& hmm,
                                              const FeatureSequence& observations) {
  Eigen::MatrixXd gamma = Eigen::MatrixXd::Zero(observations.rows(), hmm.num_states());
  double total = 0.0;
  for_each_path(hmm, observations, [&](const std::vector<int>& path, double p) {
    total += p;
    for (std::size_t t = 0; t < path.size(); ++t) gamma(static_cast<Eigen::Index>(t), path[t]) += p;
  });
  return gamma / total;
}

}  // namespace augur::test
