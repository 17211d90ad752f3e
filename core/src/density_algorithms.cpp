// density_algorithms.cpp: forward filter, batch likelihood, Viterbi, forward-backward, posteriors,
// prediction and sampling for a DensityHmm.
#include "augur/core/density_algorithms.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

#include "batch_work.hpp"
#include "cpu_clones.hpp"
#include "density_lanes.hpp"
#include "density_steps.hpp"
#include "forward_step.hpp"
#include "random_draws.hpp"
#include "vector_exp.hpp"

namespace augur {
namespace {

constexpr double kNegativeInfinity = -std::numeric_limits<double>::infinity();

std::size_t cell(int t, int n, int j) {
  return static_cast<std::size_t>(t) * static_cast<std::size_t>(n) + static_cast<std::size_t>(j);
}

}  // namespace

void check_features(const DensityHmm& hmm, const FeatureSequence& observations,
                    const std::string& prefix) {
  check_features(hmm.num_dimensions(), observations, prefix);
}

void check_features(int dimensions, const FeatureSequence& observations,
                    const std::string& prefix) {
  if (observations.cols() != dimensions && observations.rows() > 0) {
    throw std::invalid_argument(prefix + "observations have " +
                                std::to_string(observations.cols()) + " features, expected " +
                                std::to_string(dimensions));
  }
  for (Eigen::Index t = 0; t < observations.rows(); ++t) {
    for (Eigen::Index d = 0; d < observations.cols(); ++d) {
      if (!std::isfinite(observations(t, d))) {
        throw std::invalid_argument(
            prefix + "step " + std::to_string(t) + ", feature " + std::to_string(d) + " is " +
            (std::isnan(observations(t, d)) ? "NaN" : "infinite") + ", expected a finite number");
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Online forward filter

DensityForwardFilter::DensityForwardFilter(const DensityHmm& hmm)
    : tables_(hmm.tables()),
      alpha_(hmm.pi()),
      log_alpha_(hmm.num_states()),
      log_b_(Eigen::VectorXd::Constant(hmm.tables()->padded_states, kNegativeInfinity)),
      emission_(hmm.tables()->padded_states),
      scratch_(std::max({hmm.tables()->padded_states, hmm.tables()->padded_components,
                         hmm.tables()->components * hmm.tables()->padded_states})) {}

void DensityForwardFilter::reset() {
  alpha_ = Eigen::Map<const Eigen::VectorXd>(tables_->pi.data(), tables_->states);
  in_log_ = false;
  impossible_ = false;
  length_ = 0;
  log_scale_ = 0.0;
}

__attribute__((always_inline)) inline bool DensityForwardFilter::linear_step_allowed(
    bool first, double smallest_emission) const {
  const detail::DensityTables& tables = *tables_;
  return !in_log_ &&
         (first ? tables.pi_min * smallest_emission >= detail::kSafeDensityProduct
                : alpha_min_ * tables.a_min * smallest_emission >= detail::kSafeDensityProduct);
}

// add() below, for N <= 16: α̂, log b and b̃ of one step held in kBlocks vectors of four states
// (P = 4·kBlocks, the padding states at -inf / 0), the loops unrolled. Per element it runs the
// operations of add_any_size() in the same order, so both give the same bits (tests/core compare
// both with the filter as it was, tests/core/density_filter_reference.hpp). What differs is only
// scheduling: Σ_i α̂(i) a_ij, which does not depend on the observation, is formed first so that
// it overlaps the densities and their exponentials; the largest log-density and the smallest
// b̃_j and α̂(j) are reduced four at a time (max and min are exact in any order: no value here is
// NaN or -0.0); nothing goes through memory but the result.
template <int kBlocks>
__attribute__((always_inline)) inline void DensityForwardFilter::add_blocks(
    const double* observation, bool first) {
  using detail::Block;
  using detail::block_at;
  constexpr int kPadded = kBlocks * detail::kBlock;
  const detail::DensityTables& tables = *tables_;
  const int n = tables.states;
  const Block minus_infinity = {kNegativeInfinity, kNegativeInfinity, kNegativeInfinity,
                                kNegativeInfinity};
  // b̃_j and the smallest of them where b_j > 0 (K = 1); for K > 1 the mixture's b̃_j and the
  // smallest of its states' largest components (DensityTables::mixture_emissions).
  Block log_b[kBlocks];  // K = 1: log b_j(o) − best, -inf on the padding
  Block emission[kBlocks];
  double best = kNegativeInfinity;
  Block smallest_emissions = {1.0, 1.0, 1.0, 1.0};
  if (tables.components == 1) {  // padded_components == P: the log-densities of log_densities()
    const double* means = tables.means_by_feature.data();
    const double* precisions = tables.precisions_by_feature.data();
    Block squared[kBlocks];
    for (int b = 0; b < kBlocks; ++b) squared[b] = Block{0.0, 0.0, 0.0, 0.0};
    for (int d = 0; d < tables.dimensions; ++d) {  // each feature read once for every block
      const double feature = observation[d];
      for (int b = 0; b < kBlocks; ++b) {
        const int at = d * kPadded + b * detail::kBlock;
        const Block difference = feature - block_at(means + at);
        squared[b] += difference * difference * block_at(precisions + at);
      }
    }
    for (int b = 0; b < kBlocks; ++b) {
      log_b[b] = block_at(tables.log_norm_padded.data() + b * detail::kBlock) - 0.5 * squared[b];
    }
    if (n != kPadded) {  // the padding's log-density: -inf (its computed one may be NaN)
      const Block index = {0.0, 1.0, 2.0, 3.0};
      const Block last = index + static_cast<double>(kPadded - detail::kBlock);
      log_b[kBlocks - 1] = last < static_cast<double>(n) ? log_b[kBlocks - 1] : minus_infinity;
    }
    Block largest = log_b[0];
    for (int b = 1; b < kBlocks; ++b) largest = largest < log_b[b] ? log_b[b] : largest;
    best = largest[0];
    for (int k = 1; k < detail::kBlock; ++k) best = std::max(best, largest[k]);
    if (best == kNegativeInfinity) {
      impossible_ = true;
      alpha_.setZero();
      return;
    }
    // b̃_j = exp(log b_j − best), and the smallest of them where b_j > 0.
    for (int b = 0; b < kBlocks; ++b) log_b[b] -= best;
    detail::exp_nonpositive_blocks<kBlocks>(reinterpret_cast<const double*>(log_b),
                                            reinterpret_cast<double*>(emission));
    for (int b = 0; b < kBlocks; ++b) {
      const Block smaller = emission[b] < smallest_emissions ? emission[b] : smallest_emissions;
      smallest_emissions = log_b[b] > minus_infinity ? smaller : smallest_emissions;
    }
  } else {
    double smallest_mixture = 1.0;
    best = tables.mixture_emissions(observation, kPadded, emission_.data(), smallest_mixture,
                                    scratch_.data());
    if (best == kNegativeInfinity) {
      impossible_ = true;
      alpha_.setZero();
      return;
    }
    for (int b = 0; b < kBlocks; ++b) {
      emission[b] = block_at(emission_.data() + b * detail::kBlock);
      log_b[b] = minus_infinity;  // unused: the log-space step takes its own (log-sum-exp)
    }
    smallest_emissions = Block{0.0, 0.0, 0.0, 0.0} + smallest_mixture;
  }
  // Σ_i α̂(i) a_ij, the sum over i ascending from 0.0: used only if the step is linear;
  // formed after the exponentials are issued, so that it runs while they are in flight.
  Block sum[kBlocks];
  for (int b = 0; b < kBlocks; ++b) sum[b] = Block{0.0, 0.0, 0.0, 0.0};
  if (!first && !in_log_) {
    const double* a = tables.A_padded.data();
    const double* alpha = alpha_.data();
    for (int i = 0; i < kPadded && i < n; ++i) {
      const double from = alpha[i];
      for (int b = 0; b < kBlocks; ++b) {
        sum[b] += from * block_at(a + i * kPadded + b * detail::kBlock);
      }
    }
  }
  double smallest_emission = smallest_emissions[0];
  for (int k = 1; k < detail::kBlock; ++k) {
    smallest_emission = std::min(smallest_emission, smallest_emissions[k]);
  }
  const bool linear = linear_step_allowed(first, smallest_emission);
  if (!linear) {
    if (tables.components > 1) {
      mixture_log_space_step(observation, first);
      return;
    }
    for (int b = 0; b < kBlocks; ++b) block_at(log_b_.data() + b * detail::kBlock) = log_b[b];
    log_space_step(first, best);
    return;
  }
  // Loops over j run to the constant P and stop at N (N > P - 4), so that they unroll.
  Block next[kBlocks];
  if (first) {
    for (int b = 0; b < kBlocks; ++b) next[b] = Block{0.0, 0.0, 0.0, 0.0};
    for (int j = 0; j < kPadded && j < n; ++j) {
      next[j / detail::kBlock][j % detail::kBlock] =
          tables.pi[static_cast<std::size_t>(j)] * emission[j / detail::kBlock][j % detail::kBlock];
    }
  } else {
    for (int b = 0; b < kBlocks; ++b) next[b] = sum[b] * emission[b];
  }
  // normalize(): the scale summed over j ascending, α̂ divided by it, its smallest positive entry.
  double scale = 0.0;
  if (n == kPadded) {  // the elements taken from registers, no bounds to test
    for (int b = 0; b < kBlocks; ++b) {
      for (int k = 0; k < detail::kBlock; ++k) scale += next[b][k];
    }
  } else {
    for (int j = 0; j < kPadded && j < n; ++j)
      scale += next[j / detail::kBlock][j % detail::kBlock];
  }
  double smallest = std::numeric_limits<double>::infinity();
  if (scale > 0.0) {
    const double inverse = 1.0 / scale;
    const Block infinity = -minus_infinity;
    Block smallest_alphas = infinity;
    for (int b = 0; b < kBlocks; ++b) {
      next[b] *= inverse;
      const Block positive = next[b] > 0.0 ? next[b] : infinity;  // the padding is 0
      smallest_alphas = positive < smallest_alphas ? positive : smallest_alphas;
    }
    for (int k = 0; k < detail::kBlock; ++k) {
      smallest = smallest_alphas[k] < smallest ? smallest_alphas[k] : smallest;
    }
  }
  double* alpha = alpha_.data();
  if (n == kPadded) {
    for (int b = 0; b < kBlocks; ++b) block_at(alpha + b * detail::kBlock) = next[b];
  } else {
    for (int j = 0; j < kPadded && j < n; ++j)
      alpha[j] = next[j / detail::kBlock][j % detail::kBlock];
  }
  alpha_min_ = smallest;
  if (scale == 0.0) {
    impossible_ = true;
    return;
  }
  log_scale_ += best + std::log(scale);
}

// add() for any N.
__attribute__((always_inline)) inline void DensityForwardFilter::add_any_size(
    const double* observation, bool first) {
  const detail::DensityTables& tables = *tables_;
  const int n = tables.states;
  const int padded = tables.padded_states;
  double* emission = emission_.data();
  double best = kNegativeInfinity;
  double smallest_emission = 1.0;
  if (tables.components > 1) {  // b̃_j of the mixtures, no logarithm per state
    best =
        tables.mixture_emissions(observation, padded, emission, smallest_emission, scratch_.data());
    if (best == kNegativeInfinity) {
      impossible_ = true;
      alpha_.setZero();
      return;
    }
  } else {
    double* log_b = log_b_.data();  // padded to a whole block with -inf
    tables.log_densities(observation, log_b, scratch_.data());
    for (int j = 0; j < n; ++j) best = std::max(best, log_b[j]);
    if (best == kNegativeInfinity) {
      impossible_ = true;
      alpha_.setZero();
      return;
    }
    // b̃_j = exp(log b_j − best) in [0, 1], and the smallest of them where b_j > 0 (0 when one
    // underflowed: then the step cannot be linear).
    for (int j = 0; j < padded; ++j) log_b[j] -= best;  // -inf padding stays -inf
    for (int block = 0; block < padded; block += detail::kBlock) {
      detail::exp_nonpositive(log_b + block, emission + block);
    }
    for (int j = 0; j < n; ++j) {
      if (log_b[j] > kNegativeInfinity)
        smallest_emission = std::min(smallest_emission, emission[j]);
    }
  }
  const bool linear = linear_step_allowed(first, smallest_emission);
  if (!linear) {
    if (tables.components > 1) {
      mixture_log_space_step(observation, first);
    } else {
      log_space_step(first, best);
    }
    return;
  }
  double* alpha = alpha_.data();
  if (first) {
    for (int j = 0; j < n; ++j) alpha[j] = tables.pi[static_cast<std::size_t>(j)] * emission[j];
  } else {
    // [Σ_i α̂(i) a_ij] b̃_j for four j at a time, the sum over i in ascending order.
    double* next = scratch_.data();
    const double* a = tables.A_padded.data();
    for (int block = 0; block < padded; block += detail::kBlock) {
      detail::Block sum = {0.0, 0.0, 0.0, 0.0};
      for (int i = 0; i < n; ++i) sum += alpha[i] * detail::block_at(a + i * padded + block);
      detail::block_at(next + block) = sum * detail::block_at(emission + block);
    }
    for (int j = 0; j < n; ++j) alpha[j] = next[j];
  }
  double smallest = 0.0;  // a local: a member would be stored and reloaded every iteration
  const double scale = detail::normalize(alpha, n, smallest);
  alpha_min_ = smallest;
  if (scale == 0.0) {
    impossible_ = true;
    return;
  }
  log_scale_ += best + std::log(scale);
}

// The log-space step of a mixture (K > 1) from the log-sum-exp over its components
// (log_densities(), libm exp and log): the step as it was before mixture_emissions(), so that the
// rare exact path keeps its numbers. Not cloned, like log_space_step().
void DensityForwardFilter::mixture_log_space_step(const double* observation, bool first) {
  const detail::DensityTables& tables = *tables_;
  const int n = tables.states;
  double* log_b = log_b_.data();
  tables.log_densities(observation, log_b, scratch_.data());
  double best = kNegativeInfinity;  // finite: some component is (mixture_emissions())
  for (int j = 0; j < n; ++j) best = std::max(best, log_b[j]);
  for (int j = 0; j < n; ++j) log_b[j] -= best;
  log_space_step(first, best);
}

// Log space, exact whatever the range (log_b_ holds log b_j − best: best is added to the scale).
// Not cloned: it is rare, and runs the same scalar operations on every instruction set.
void DensityForwardFilter::log_space_step(bool first, double best) {
  const detail::DensityTables& tables = *tables_;
  const int n = tables.states;
  const double* log_b = log_b_.data();
  double* terms = scratch_.data();
  // std::log, not Eigen's vectorised log (Eigen 3.4 has its own log for pairs of doubles, which
  // is not libm's): exported density plugins (plugins/export) replay this step with C's log(),
  // bit for bit.
  Eigen::VectorXd previous(n);
  for (int i = 0; i < n; ++i) previous(i) = in_log_ ? log_alpha_(i) : std::log(alpha_(i));
  for (int j = 0; j < n; ++j) {
    if (first) {
      log_alpha_(j) = tables.log_pi[static_cast<std::size_t>(j)] + log_b[j];
      continue;
    }
    for (int i = 0; i < n; ++i) terms[i] = previous(i) + tables.log_A[cell(i, n, j)];
    log_alpha_(j) = detail::log_sum_exp(terms, n) + log_b[j];
  }
  const double log_scale = detail::log_normalize(log_alpha_.data(), n);
  if (log_scale == kNegativeInfinity) {
    impossible_ = true;
    alpha_.setZero();
    return;
  }
  log_scale_ += best + log_scale;
  // std::exp, not Eigen's vectorised exp: that one returns ~5.6e-309 for exp(-inf), which would
  // give a state ruled out by π or A a weight, and a density e^1000 above the others a say.
  for (int j = 0; j < n; ++j) alpha_(j) = std::exp(log_alpha_(j));
  // Back to linear steps once every positive α̂(i) is a normal double again.
  double smallest_log = std::numeric_limits<double>::infinity();
  for (int j = 0; j < n; ++j) {
    if (log_alpha_(j) > kNegativeInfinity) smallest_log = std::min(smallest_log, log_alpha_(j));
  }
  in_log_ = smallest_log < std::log(detail::kSafeDensityProduct);
  alpha_min_ = std::exp(smallest_log);
}

// Compiled for AVX2 and for the baseline, chosen at run time; both run the same element-wise
// arithmetic, so the results are the same bits.
AUGUR_AVX2_CLONES void DensityForwardFilter::add(const double* observation) {
  const bool first = length_ == 0;
  ++length_;
  if (impossible_) return;
  switch (tables_->padded_states) {
    case 4:
      add_blocks<1>(observation, first);
      return;
    case 8:
      add_blocks<2>(observation, first);
      return;
    case 12:
      add_blocks<3>(observation, first);
      return;
    case 16:
      add_blocks<4>(observation, first);
      return;
    default:
      add_any_size(observation, first);
  }
}

// Defined after add(): clang refuses a call before a target_clones definition.
double DensityForwardFilter::observe(const Eigen::Ref<const Eigen::VectorXd>& observation) {
  if (observation.size() != tables_->dimensions) {
    throw std::invalid_argument("observation has " + std::to_string(observation.size()) +
                                " features, expected " + std::to_string(tables_->dimensions));
  }
  for (Eigen::Index d = 0; d < observation.size(); ++d) {
    if (!std::isfinite(observation(d))) {
      throw std::invalid_argument("feature " + std::to_string(d) + " is " +
                                  (std::isnan(observation(d)) ? "NaN" : "infinite") +
                                  ", expected a finite number");
    }
  }
  const Eigen::VectorXd copy = observation;  // contiguous, whatever the stride of the input
  add(copy.data());
  return log_likelihood();
}

// ---------------------------------------------------------------------------------------------
// Batch likelihood

namespace {

double score_one(const DensityHmm& hmm, const FeatureSequence& observations) {
  DensityForwardFilter filter(hmm);
  for (Eigen::Index t = 0; t < observations.rows(); ++t) {
    filter.add(observations.row(t).data());
    if (filter.impossible()) return kNegativeInfinity;
  }
  return filter.log_likelihood();
}

}  // namespace

double log_likelihood(const DensityHmm& hmm, const FeatureSequence& observations) {
  check_features(hmm, observations);
  return score_one(hmm, observations);
}

namespace {
std::vector<double> score_batch(const DensityHmm& hmm,
                                const std::vector<FeatureSequence>& sequences, int threads,
                                ThreadPool* pool) {
  if (pool == nullptr && threads < 1) {
    throw std::invalid_argument("threads = " + std::to_string(threads) + ", expected >= 1");
  }
  for (std::size_t s = 0; s < sequences.size(); ++s) {
    const FeatureSequence& x = sequences[s];
    if ((x.cols() == hmm.num_dimensions() || x.rows() == 0) && x.allFinite()) continue;
    check_features(hmm, x, "sequence " + std::to_string(s) + ": ");  // throws, naming it
  }
  // Every worker runs the lane kernel, its lanes taking sequences from one counter as they
  // finish: each result is the filter's, whichever worker and lane scores it.
  std::vector<double> results(sequences.size());
  std::atomic<std::size_t> next{0};
  auto work = [&] { detail::density_lanes(hmm, sequences, next, results.data()); };
  const std::size_t lanes = static_cast<std::size_t>(detail::kDensityLanes);
  detail::run_workers(pool, threads, (sequences.size() + lanes - 1) / lanes, work);
  return results;
}
}  // namespace

std::vector<double> log_likelihoods(const DensityHmm& hmm,
                                    const std::vector<FeatureSequence>& sequences, int threads) {
  return score_batch(hmm, sequences, threads, nullptr);
}

std::vector<double> log_likelihoods(const DensityHmm& hmm,
                                    const std::vector<FeatureSequence>& sequences,
                                    ThreadPool& pool) {
  return score_batch(hmm, sequences, 1, &pool);
}

// ---------------------------------------------------------------------------------------------
// Viterbi

ViterbiResult viterbi(const DensityHmm& hmm, const FeatureSequence& observations) {
  check_features(hmm, observations);
  const detail::DensityTables& tables = *hmm.tables();
  const int n = tables.states;
  const int length = static_cast<int>(observations.rows());
  if (length == 0) return {{}, 0.0};
  std::vector<double> log_b(static_cast<std::size_t>(n));
  std::vector<double> scratch(static_cast<std::size_t>(tables.padded_components));
  std::vector<double> delta(static_cast<std::size_t>(n));
  std::vector<double> next(static_cast<std::size_t>(n));
  std::vector<int> back(static_cast<std::size_t>(length) * static_cast<std::size_t>(n), 0);
  tables.log_densities(observations.row(0).data(), log_b.data(), scratch.data());
  for (int j = 0; j < n; ++j) delta[j] = tables.log_pi[j] + log_b[j];
  for (int t = 1; t < length; ++t) {
    tables.log_densities(observations.row(t).data(), log_b.data(), scratch.data());
    for (int j = 0; j < n; ++j) {
      double best = kNegativeInfinity;
      int argbest = 0;
      for (int i = 0; i < n; ++i) {
        const double value = delta[i] + tables.log_A[cell(i, n, j)];
        if (value > best) {
          best = value;
          argbest = i;
        }
      }
      next[j] = best + log_b[j];
      back[cell(t, n, j)] = argbest;
    }
    delta.swap(next);
  }
  const auto last = std::max_element(delta.begin(), delta.end());  // first of ties
  if (*last == kNegativeInfinity) return {{}, kNegativeInfinity};
  ViterbiResult result{std::vector<int>(static_cast<std::size_t>(length)), *last};
  result.path.back() = static_cast<int>(last - delta.begin());
  for (int t = length - 1; t > 0; --t) {
    result.path[static_cast<std::size_t>(t - 1)] =
        back[cell(t, n, result.path[static_cast<std::size_t>(t)])];
  }
  return result;
}

// ---------------------------------------------------------------------------------------------
// Forward-backward and posteriors

void detail::density_forward_backward(const DensityTables& tables,
                                      const FeatureSequence& observations,
                                      DensityForwardBackward& work) {
  const int n = tables.states;
  const int length = static_cast<int>(observations.rows());
  const std::size_t size = static_cast<std::size_t>(length) * static_cast<std::size_t>(n);
  work.length = length;
  work.states = n;
  work.log_b.resize(size);
  work.log_alpha.resize(size);
  work.log_beta.resize(size);
  work.terms.resize(static_cast<std::size_t>(std::max(n, tables.padded_components)));
  double* terms = work.terms.data();
  for (int t = 0; t < length; ++t) {
    tables.log_densities(observations.row(t).data(), work.log_b.data() + cell(t, n, 0), terms);
  }
  if (length == 0) {
    work.log_p = 0.0;
    return;
  }
  for (int j = 0; j < n; ++j)
    work.log_alpha[cell(0, n, j)] = tables.log_pi[j] + work.log_b[cell(0, n, j)];
  for (int t = 1; t < length; ++t) {
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i)
        terms[i] = work.log_alpha[cell(t - 1, n, i)] + tables.log_A[cell(i, n, j)];
      work.log_alpha[cell(t, n, j)] = log_sum_exp(terms, n) + work.log_b[cell(t, n, j)];
    }
  }
  for (int i = 0; i < n; ++i) work.log_beta[cell(length - 1, n, i)] = 0.0;
  for (int t = length - 2; t >= 0; --t) {
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) {
        terms[j] = tables.log_A[cell(i, n, j)] + work.log_b[cell(t + 1, n, j)] +
                   work.log_beta[cell(t + 1, n, j)];
      }
      work.log_beta[cell(t, n, i)] = log_sum_exp(terms, n);
    }
  }
  work.log_p = log_sum_exp(work.log_alpha.data() + cell(length - 1, n, 0), n);
}

Eigen::MatrixXd posterior_states(const DensityHmm& hmm, const FeatureSequence& observations) {
  check_features(hmm, observations);
  detail::DensityForwardBackward work;
  detail::density_forward_backward(*hmm.tables(), observations, work);
  const int n = hmm.num_states();
  Eigen::MatrixXd gamma = Eigen::MatrixXd::Zero(work.length, n);
  if (work.log_p == kNegativeInfinity) return gamma;
  for (int t = 0; t < work.length; ++t) {
    for (int j = 0; j < n; ++j) gamma(t, j) = std::exp(work.log_gamma(t, j));
    const double sum = gamma.row(t).sum();  // 1 to rounding; divided so that rows sum to 1
    if (sum > 0.0) gamma.row(t) /= sum;
  }
  return gamma;
}

// ---------------------------------------------------------------------------------------------
// Prediction and sampling

FeaturePrediction predict_features(const DensityHmm& hmm, const FeatureSequence& observations,
                                   int steps) {
  if (steps < 0) {
    throw std::invalid_argument("steps = " + std::to_string(steps) + ", expected >= 0");
  }
  check_features(hmm, observations);
  const int n = hmm.num_states();
  const int dimensions = hmm.num_dimensions();
  FeaturePrediction result{Eigen::MatrixXd::Zero(steps, n),
                           Eigen::MatrixXd::Zero(steps, dimensions),
                           Eigen::MatrixXd::Zero(steps, dimensions)};
  DensityForwardFilter filter(hmm);
  for (Eigen::Index t = 0; t < observations.rows(); ++t) filter.add(observations.row(t).data());
  if (filter.impossible()) return result;
  // Each state's own moments: E[o] = Σ_k w_k μ_k, E[o²] = Σ_k w_k (σ²_k + μ_k²).
  Eigen::MatrixXd state_mean(n, dimensions);
  Eigen::MatrixXd state_second(n, dimensions);
  for (int j = 0; j < n; ++j) {
    const GaussianMixture& mixture = hmm.emissions()[static_cast<std::size_t>(j)];
    state_mean.row(j) = mixture.weights.transpose() * mixture.means;
    state_second.row(j) = mixture.weights.transpose() *
                          (mixture.variances.array() + mixture.means.array().square()).matrix();
  }
  Eigen::RowVectorXd state = filter.state_probabilities().transpose();
  for (int k = 0; k < steps; ++k) {
    if (k > 0 || observations.rows() > 0) state = state * hmm.A();
    result.states.row(k) = state;
    result.mean.row(k) = state * state_mean;
    result.variance.row(k) = (state * state_second).array() - result.mean.row(k).array().square();
    result.variance.row(k) = result.variance.row(k).cwiseMax(0.0);  // rounding
  }
  return result;
}

std::vector<SampledFeatures> sample(const DensityHmm& hmm, int count, int length,
                                    std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const int dimensions = hmm.num_dimensions();
  std::vector<SampledFeatures> result(static_cast<std::size_t>(std::max(count, 0)));
  for (auto& sampled : result) {
    sampled.states.reserve(static_cast<std::size_t>(std::max(length, 0)));
    sampled.observations.resize(std::max(length, 0), dimensions);
    int state = -1;
    for (int t = 0; t < length; ++t) {
      state = t == 0 ? detail::draw(hmm.pi(), hmm.num_states(), rng)
                     : detail::draw(hmm.A().row(state), hmm.num_states(), rng);
      sampled.states.push_back(state);
      const GaussianMixture& mixture = hmm.emissions()[static_cast<std::size_t>(state)];
      const int component = detail::draw(mixture.weights, hmm.num_components(), rng);
      for (int d = 0; d < dimensions; ++d) {
        sampled.observations(t, d) =
            mixture.means(component, d) +
            std::sqrt(mixture.variances(component, d)) * detail::standard_normal(rng);
      }
    }
  }
  return result;
}

}  // namespace augur
