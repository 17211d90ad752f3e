// density_test_support.hpp: random density HMMs and brute force over state (and component)
// paths, for the tests of the DensityHmm algorithms and trainer (small N, K and T only: O(N^T)).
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

/// Two states forced to alternate (π = e_1, A swaps them), both centred at 0 in three features,
/// with variances 1e-300 and 1e12: densities some e^1080 apart, beyond one double's range.
inline DensityHmm alternating_extreme_hmm() {
  Eigen::VectorXd pi(2);
  pi << 1.0, 0.0;
  Eigen::MatrixXd A(2, 2);
  A << 0, 1,  //
      1, 0;
  std::vector<GaussianMixture> emissions;
  for (double variance : {1e-300, 1e12}) {
    emissions.push_back(GaussianMixture{Eigen::VectorXd::Ones(1), Eigen::MatrixXd::Zero(1, 3),
                                        Eigen::MatrixXd::Constant(1, 3, variance)});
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
      product *=
          std::exp(-z * z / (2 * b.variances(c, f))) / std::sqrt(2 * M_PI * b.variances(c, f));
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
inline std::pair<std::vector<int>, double> brute_force_viterbi(
    const DensityHmm& hmm, const FeatureSequence& observations) {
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

/// w_jk N(o; μ_jk, σ²_jk) computed directly from the formula.
inline double direct_component_density(const DensityHmm& hmm, int state, int component,
                                       const double* observation) {
  const GaussianMixture& b = hmm.emissions()[static_cast<std::size_t>(state)];
  double product = b.weights(component);
  for (int f = 0; f < hmm.num_dimensions(); ++f) {
    const double z = observation[f] - b.means(component, f);
    const double variance = b.variances(component, f);
    product *= std::exp(-z * z / (2 * variance)) / std::sqrt(2 * M_PI * variance);
  }
  return product;
}

/// One EM iteration's parameters (Rabiner 1989, eqs. 40a-b and 52-54 over weighted sequences,
/// no pseudocounts, no floor), from the posteriors of every joint path of states and components:
/// p(O, q, m) = π_q1 w_q1m1 N_q1m1(O_1) Π_t a_q(t-1)q(t) w_q(t)m(t) N_q(t)m(t)(O_t). Rows with no
/// expected count and components with no responsibility keep their values; the variances are
/// taken around the new means. `log_likelihood` is Σ_s w_s log p(O_s).
struct BruteForceUpdate {
  Eigen::VectorXd pi;
  Eigen::MatrixXd A;
  std::vector<GaussianMixture> emissions;
  double log_likelihood = 0.0;
};

inline BruteForceUpdate brute_force_update(const DensityHmm& hmm,
                                           const std::vector<FeatureSequence>& sequences,
                                           const std::vector<double>& weights) {
  const int n = hmm.num_states();
  const int k = hmm.num_components();
  const int d = hmm.num_dimensions();
  const int cells = n * k;  // joint (state, component) c = j*K + m
  Eigen::VectorXd pi = Eigen::VectorXd::Zero(n);
  Eigen::MatrixXd xi = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd from = Eigen::VectorXd::Zero(n);  // Σ_t<T γ_t(i)
  double total_weight = 0.0;
  double log_likelihood = 0.0;
  // Per sequence, γ_t(c) for the second pass (variances around the new means).
  std::vector<Eigen::MatrixXd> gammas;
  for (std::size_t s = 0; s < sequences.size(); ++s) {
    const FeatureSequence& o = sequences[s];
    const auto length = static_cast<std::size_t>(o.rows());
    Eigen::MatrixXd gamma = Eigen::MatrixXd::Zero(o.rows(), cells);
    Eigen::MatrixXd pair = Eigen::MatrixXd::Zero(n, n);
    double total = 0.0;
    std::vector<int> path(length, 0);
    while (true) {
      double p = 1.0;
      for (std::size_t t = 0; t < length; ++t) {
        const int state = path[t] / k;
        p *= (t == 0 ? hmm.pi()(state) : hmm.A()(path[t - 1] / k, state)) *
             direct_component_density(hmm, state, path[t] % k,
                                      o.row(static_cast<Eigen::Index>(t)).data());
      }
      total += p;
      for (std::size_t t = 0; t < length; ++t) {
        gamma(static_cast<Eigen::Index>(t), path[t]) += p;
        if (t + 1 < length) pair(path[t] / k, path[t + 1] / k) += p;
      }
      std::size_t digit = 0;
      while (digit < length && ++path[digit] == cells) path[digit++] = 0;
      if (digit == length) break;
    }
    gamma /= total;
    pair /= total;
    const double w = weights.empty() ? 1.0 : weights[s];
    total_weight += w;
    log_likelihood += w * std::log(total);
    for (int j = 0; j < n; ++j) {
      pi(j) += w * gamma.row(0).segment(j * k, k).sum();
      for (std::size_t t = 0; t + 1 < length; ++t) {
        from(j) += w * gamma.row(static_cast<Eigen::Index>(t)).segment(j * k, k).sum();
      }
    }
    xi += w * pair;
    gammas.push_back(w * gamma);
  }
  BruteForceUpdate update{pi / total_weight, hmm.A(), hmm.emissions(), log_likelihood};
  for (int i = 0; i < n; ++i) {
    if (from(i) > 0.0) update.A.row(i) = xi.row(i) / from(i);
  }
  for (int j = 0; j < n; ++j) {
    GaussianMixture& b = update.emissions[static_cast<std::size_t>(j)];
    Eigen::VectorXd count = Eigen::VectorXd::Zero(k);
    Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(k, d);
    for (std::size_t s = 0; s < sequences.size(); ++s) {
      for (int m = 0; m < k; ++m) {
        count(m) += gammas[s].col(j * k + m).sum();
        sum.row(m) += gammas[s].col(j * k + m).transpose() * sequences[s];
      }
    }
    if (count.sum() > 0.0) b.weights = count / count.sum();
    for (int m = 0; m < k; ++m) {
      if (!(count(m) > 0.0)) continue;
      b.means.row(m) = sum.row(m) / count(m);
      Eigen::RowVectorXd spread = Eigen::RowVectorXd::Zero(d);
      for (std::size_t s = 0; s < sequences.size(); ++s) {
        for (Eigen::Index t = 0; t < sequences[s].rows(); ++t) {
          spread += gammas[s](t, j * k + m) *
                    (sequences[s].row(t) - b.means.row(m)).array().square().matrix();
        }
      }
      b.variances.row(m) = spread / count(m);
    }
  }
  return update;
}

}  // namespace augur::test
