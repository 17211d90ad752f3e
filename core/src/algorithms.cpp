// algorithms.cpp: batch likelihood (scalar and 8-lane interleaved), Viterbi, posteriors, sampling.
#include "augur/core/algorithms.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>

#include "forward_lanes.hpp"
#include "forward_step.hpp"

namespace augur {
namespace {

constexpr double kNegativeInfinity = -std::numeric_limits<double>::infinity();

double score_one(const detail::ForwardTables& tables, const Sequence& sequence) {
  if (sequence.empty()) return 0.0;
  const int n = tables.num_states;
  std::vector<double> alpha(n), next(n);
  detail::ScaleAccumulator log_scale;
  for (std::size_t t = 0; t < sequence.size(); ++t) {
    const double scale = t == 0 ? detail::forward_first(tables, sequence[t], next.data())
                                : detail::forward_next(tables, alpha.data(), sequence[t], next.data());
    if (scale <= 0.0) return kNegativeInfinity;
    log_scale.add(scale);
    alpha.swap(next);
  }
  return log_scale.total();
}

// A uniform double in [0, 1) from 53 random bits: the same on every platform.
double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// Index k drawn with probability weights[k] (weights sum to 1).
template <typename Weights>
int draw(const Weights& weights, int size, std::mt19937_64& rng) {
  const double u = uniform01(rng);
  double cumulative = 0.0;
  int last_positive = 0;
  for (int k = 0; k < size; ++k) {
    if (weights(k) <= 0.0) continue;
    last_positive = k;
    cumulative += weights(k);
    if (u < cumulative) return k;
  }
  return last_positive;  // rounding left u above the total
}

}  // namespace

double log_likelihood(const Hmm& hmm, const Sequence& sequence) {
  detail::check_sequence(sequence, hmm.num_symbols());
  return score_one(*hmm.tables(), sequence);
}

std::vector<double> log_likelihoods(const Hmm& hmm, const std::vector<Sequence>& sequences) {
  detail::check_sequences(sequences, hmm.num_symbols());
  // Longest first, so the lanes of one block have similar lengths and little idle work.
  std::vector<std::size_t> order(sequences.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) {
    return sequences[x].size() > sequences[y].size();
  });
  std::vector<double> results(sequences.size());
  constexpr int kLanes = detail::kForwardLanes;
  const Sequence* lanes[kLanes];
  double lane_results[kLanes];
  for (std::size_t start = 0; start < order.size(); start += kLanes) {
    const int used = static_cast<int>(std::min<std::size_t>(kLanes, order.size() - start));
    for (int l = 0; l < used; ++l) lanes[l] = &sequences[order[start + l]];
    detail::forward_lanes(*hmm.tables(), lanes, used, lane_results);
    for (int l = 0; l < used; ++l) results[order[start + l]] = lane_results[l];
  }
  return results;
}

ViterbiResult viterbi(const Hmm& hmm, const Sequence& sequence) {
  detail::check_sequence(sequence, hmm.num_symbols());
  const int n = hmm.num_states();
  const std::size_t length = sequence.size();
  if (length == 0) return {{}, 0.0};
  const Eigen::VectorXd log_pi = hmm.pi().array().log();
  const Eigen::MatrixXd log_A = hmm.A().array().log();
  const Eigen::MatrixXd log_B = hmm.B().array().log();
  // δ_t(j) = max_i [δ_{t-1}(i) + log a_ij] + log b_j(O_t); ψ_t(j) = the argmax (Rabiner eqs. 32-35).
  std::vector<double> delta(n), next(n);
  std::vector<int> backpointer(length * n, 0);
  for (int j = 0; j < n; ++j) delta[j] = log_pi(j) + log_B(j, sequence[0]);
  for (std::size_t t = 1; t < length; ++t) {
    for (int j = 0; j < n; ++j) {
      double best = kNegativeInfinity;
      int best_state = 0;
      for (int i = 0; i < n; ++i) {
        const double candidate = delta[i] + log_A(i, j);
        if (candidate > best) {  // strict: ties keep the lowest state index
          best = candidate;
          best_state = i;
        }
      }
      next[j] = best + log_B(j, sequence[t]);
      backpointer[t * n + j] = best_state;
    }
    delta.swap(next);
  }
  double best = kNegativeInfinity;
  int state = 0;
  for (int i = 0; i < n; ++i) {
    if (delta[i] > best) {
      best = delta[i];
      state = i;
    }
  }
  if (best == kNegativeInfinity) return {{}, kNegativeInfinity};
  std::vector<int> path(length);
  path[length - 1] = state;
  for (std::size_t t = length - 1; t > 0; --t) {
    state = backpointer[t * n + state];
    path[t - 1] = state;
  }
  return {path, best};
}

Eigen::MatrixXd posterior_states(const Hmm& hmm, const Sequence& sequence) {
  detail::check_sequence(sequence, hmm.num_symbols());
  const int n = hmm.num_states();
  Eigen::MatrixXd gamma = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(sequence.size()), n);
  std::vector<double> alpha, beta, scale;
  if (!detail::forward_backward(*hmm.tables(), sequence, alpha, beta, scale)) return gamma;
  for (std::size_t t = 0; t < sequence.size(); ++t) {
    for (int i = 0; i < n; ++i) gamma(static_cast<Eigen::Index>(t), i) = alpha[t * n + i] * beta[t * n + i];
  }
  return gamma;
}

std::vector<SampledSequence> sample(const Hmm& hmm, int count, int length, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<SampledSequence> result(static_cast<std::size_t>(std::max(count, 0)));
  for (auto& sampled : result) {
    sampled.states.reserve(static_cast<std::size_t>(std::max(length, 0)));
    sampled.symbols.reserve(static_cast<std::size_t>(std::max(length, 0)));
    int state = -1;
    for (int t = 0; t < length; ++t) {
      state = t == 0 ? draw(hmm.pi(), hmm.num_states(), rng)
                     : draw(hmm.A().row(state), hmm.num_states(), rng);
      sampled.states.push_back(state);
      sampled.symbols.push_back(draw(hmm.B().row(state), hmm.num_symbols(), rng));
    }
  }
  return result;
}

}  // namespace augur
