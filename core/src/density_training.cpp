// density_training.cpp: Baum-Welch for Gaussian-mixture emissions, k-means and random initial
// models, seeded restarts and model selection for a DensityHmm.
#include "augur/core/density_training.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <iterator>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

#include "augur/core/density_algorithms.hpp"
#include "batch_work.hpp"
#include "density_steps.hpp"
#include "random_draws.hpp"
#include "reestimation.hpp"

namespace augur {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();
constexpr double kLargest = std::numeric_limits<double>::max();

// Sequences are accumulated in fixed chunks and the chunk totals summed in chunk order, so the
// result is the same whatever the number of threads (as in baum_welch.cpp).
constexpr std::size_t kChunkSize = 32;

std::size_t index(std::size_t row, std::size_t width, std::size_t column) {
  return row * width + column;
}

Error option_error(const std::string& option, const std::string& rule) {
  return Error("augur.train.302", "<training options>", option, rule);
}

std::string format_value(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

Error no_usable_sequence(std::size_t count) {
  return Error("augur.train.301", "<training data>", "",
               "no usable sequence: all " + std::to_string(count) +
                   " are empty, of weight 0 or impossible under the initial model");
}

double weight_of(const std::vector<double>& weights, std::size_t s) {
  return weights.empty() ? 1.0 : weights[s];
}

// Runs work(chunk, state) for chunk = 0..chunks-1 on the caller's pool, or on up to `threads`
// threads of this call (batch_work.hpp), each thread with its own default-constructed State.
template <typename State, typename Work>
void run_chunks(std::size_t chunks, int threads, ThreadPool* pool, Work work) {
  std::atomic<std::size_t> next{0};
  auto worker = [&] {
    State state;
    for (std::size_t c = next++; c < chunks; c = next++) work(c, state);
  };
  detail::run_workers(pool, threads, chunks, worker);
}

// ---------------------------------------------------------------------------------------------
// E-step

// Expected statistics of one E-step: the chain's, and the mixtures' (Rabiner 1989, eqs. 52-54,
// summed over sequences). The first and second moments are taken around the current means μ_jk.
struct DensityCounts : detail::ChainCounts {
  DensityCounts(int n, int k, int d)
      : ChainCounts(static_cast<std::size_t>(n)),
        state(static_cast<std::size_t>(n), 0.0),
        component(static_cast<std::size_t>(n) * static_cast<std::size_t>(k), 0.0),
        first(component.size() * static_cast<std::size_t>(d), 0.0),
        second(component.size() * static_cast<std::size_t>(d), 0.0) {}

  void add(const DensityCounts& other) {
    add_chain(other);
    detail::add_to(state, other.state);
    detail::add_to(component, other.component);
    detail::add_to(first, other.first);
    detail::add_to(second, other.second);
  }

  std::vector<double> state;      // Σ w Σ_t γ_t(j)
  std::vector<double> component;  // Σ w Σ_t γ_t(j, k), at [j * K + k]
  std::vector<double> first;   // Σ w Σ_t γ_t(j, k) (O_td − μ_jkd), at [(j * K + k) * D + d]
  std::vector<double> second;  // Σ w Σ_t γ_t(j, k) (O_td − μ_jkd)²
};

struct Workspace {
  detail::DensityForwardBackward tables;
  std::vector<double> log_components;  // K
  std::vector<double> right;           // N: log b_j(O_t+1) + log β_t+1(j)
};

void accumulate_sequence(const detail::DensityTables& model, const FeatureSequence& observations,
                         std::size_t sequence, double weight, Workspace& work,
                         DensityCounts& counts) {
  detail::DensityForwardBackward& fb = work.tables;
  detail::density_forward_backward(model, observations, fb);
  const double log_p = fb.log_p;
  if (!(log_p > -kInfinity)) {
    counts.impossible.push_back(sequence);
    return;
  }
  counts.log_likelihood += weight * log_p;
  counts.weight_used += weight;
  const std::size_t n = static_cast<std::size_t>(model.states);
  const std::size_t components = static_cast<std::size_t>(model.components);
  const std::size_t dimensions = static_cast<std::size_t>(model.dimensions);
  const std::size_t length = static_cast<std::size_t>(fb.length);
  work.log_components.resize(components);
  work.right.resize(n);
  for (std::size_t t = 0; t < length; ++t) {
    const double* observation = observations.row(static_cast<Eigen::Index>(t)).data();
    for (std::size_t j = 0; j < n; ++j) {
      const double log_gamma = fb.log_gamma(static_cast<int>(t), static_cast<int>(j));
      if (log_gamma == -kInfinity) continue;              // also every component's share
      const double gamma = weight * std::exp(log_gamma);  // w γ_t(j)
      if (t == 0) counts.pi[j] += gamma;
      if (t + 1 < length) counts.A_denominator[j] += gamma;
      counts.state[j] += gamma;
      // γ_t(j, k) = γ_t(j) w_jk N_jk(O_t) / b_j(O_t); b_j(O_t) > 0 since γ_t(j) > 0.
      double* shares = work.log_components.data();
      if (components == 1) {
        shares[0] = gamma;
      } else {
        model.log_component_densities(static_cast<int>(j), observation, shares);
        const double log_b = fb.log_b[index(t, n, j)];
        for (std::size_t k = 0; k < components; ++k)
          shares[k] = gamma * std::exp(shares[k] - log_b);
      }
      for (std::size_t k = 0; k < components; ++k) {
        const double share = shares[k];
        if (share == 0.0) continue;
        const std::size_t c = index(j, components, k);
        counts.component[c] += share;
        const double* mean = model.means.data() + c * dimensions;
        double* first = counts.first.data() + c * dimensions;
        double* second = counts.second.data() + c * dimensions;
        for (std::size_t d = 0; d < dimensions; ++d) {
          const double difference = observation[d] - mean[d];
          const double weighted = share * difference;
          first[d] += weighted;
          second[d] += weighted * difference;
        }
      }
    }
    if (t + 1 == length) continue;
    // ξ_t(i, j) = α_t(i) a_ij b_j(O_t+1) β_t+1(j) / p(O)  (eq. 37), in log space.
    for (std::size_t j = 0; j < n; ++j) {
      work.right[j] = fb.log_b[index(t + 1, n, j)] + fb.log_beta[index(t + 1, n, j)];
    }
    for (std::size_t i = 0; i < n; ++i) {
      const double left = fb.log_alpha[index(t, n, i)] - log_p;
      if (left == -kInfinity) continue;
      const double* log_a = model.log_A.data() + index(i, n, 0);
      double* numerator = counts.A_numerator.data() + index(i, n, 0);
      for (std::size_t j = 0; j < n; ++j) {
        const double log_xi = left + log_a[j] + work.right[j];
        if (log_xi > -kInfinity) numerator[j] += weight * std::exp(log_xi);
      }
    }
  }
}

DensityCounts expectation(const DensityHmm& hmm, const std::vector<FeatureSequence>& sequences,
                          const std::vector<double>& weights, const std::vector<std::size_t>& used,
                          int threads, ThreadPool* pool) {
  const detail::DensityTables& tables = *hmm.tables();
  const std::size_t chunks = (used.size() + kChunkSize - 1) / kChunkSize;
  const DensityCounts zero(tables.states, tables.components, tables.dimensions);
  std::vector<DensityCounts> chunk_counts(chunks, zero);
  run_chunks<Workspace>(chunks, threads, pool, [&](std::size_t c, Workspace& work) {
    const std::size_t end = std::min(used.size(), (c + 1) * kChunkSize);
    for (std::size_t u = c * kChunkSize; u < end; ++u) {
      accumulate_sequence(tables, sequences[used[u]], used[u], weight_of(weights, used[u]), work,
                          chunk_counts[c]);
    }
  });
  DensityCounts total = zero;
  for (const auto& counts : chunk_counts) total.add(counts);
  std::sort(total.impossible.begin(), total.impossible.end());
  return total;
}

// Σ w log p(O) of the used sequences by the forward filter (their L under the final model).
double total_log_likelihood(const DensityHmm& hmm, const std::vector<FeatureSequence>& sequences,
                            const std::vector<double>& weights,
                            const std::vector<std::size_t>& used, int threads, ThreadPool* pool) {
  std::vector<double> log_p(used.size());
  const std::size_t chunks = (used.size() + kChunkSize - 1) / kChunkSize;
  struct NoState {};
  run_chunks<NoState>(chunks, threads, pool, [&](std::size_t c, NoState&) {
    DensityForwardFilter filter(hmm);
    const std::size_t end = std::min(used.size(), (c + 1) * kChunkSize);
    for (std::size_t u = c * kChunkSize; u < end; ++u) {
      filter.reset();
      const FeatureSequence& observations = sequences[used[u]];
      for (Eigen::Index t = 0; t < observations.rows() && !filter.impossible(); ++t) {
        filter.add(observations.row(t).data());
      }
      log_p[u] = filter.log_likelihood();
    }
  });
  double total = 0.0;
  for (std::size_t u = 0; u < used.size(); ++u) total += weight_of(weights, used[u]) * log_p[u];
  return total;
}

// ---------------------------------------------------------------------------------------------
// M-step

using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// The re-estimated mixture of state j (eqs. 52-54), its variances floored.
GaussianMixture reestimate_mixture(const GaussianMixture& initial, const GaussianMixture& current,
                                   const DensityCounts& counts, int j, double pseudocount,
                                   const Eigen::VectorXd& floor) {
  const int components = static_cast<int>(current.weights.size());
  const int dimensions = static_cast<int>(current.means.cols());
  GaussianMixture mixture = current;
  const std::size_t first_component =
      static_cast<std::size_t>(j) * static_cast<std::size_t>(components);
  detail::reestimate_row(counts.component.data() + first_component,
                         counts.state[static_cast<std::size_t>(j)], initial.weights.data(),
                         current.weights.data(), components, pseudocount, mixture.weights.data());
  Eigen::RowVectorXd mean(dimensions), variance(dimensions);
  for (int k = 0; k < components; ++k) {
    const std::size_t c = first_component + static_cast<std::size_t>(k);
    const double total = counts.component[c];
    if (!(total > 0.0)) continue;  // no responsibility: unchanged
    bool finite = true;
    for (int d = 0; d < dimensions; ++d) {
      const std::size_t cell =
          index(c, static_cast<std::size_t>(dimensions), static_cast<std::size_t>(d));
      const double shift = counts.first[cell] / total;  // μ_new − μ_old
      mean(d) = current.means(k, d) + shift;
      variance(d) = std::max(counts.second[cell] / total - shift * shift, floor(d));
      finite = finite && std::isfinite(mean(d)) && variance(d) <= kLargest;
    }
    if (!finite) continue;  // statistics overflowed: unchanged
    mixture.means.row(k) = mean;
    mixture.variances.row(k) = variance;
  }
  return mixture;
}

DensityHmm maximization(const DensityHmm& initial, const DensityHmm& current,
                        const DensityCounts& counts, const DensityBaumWelchOptions& options,
                        const Eigen::VectorXd& floor) {
  const int n = current.num_states();
  const RowMajor initial_A = initial.A();
  const RowMajor current_A = current.A();
  RowMajor A = current_A;
  Eigen::VectorXd pi = current.pi();
  if (!options.freeze_pi) {
    detail::reestimate_row(counts.pi.data(), counts.weight_used, initial.pi().data(),
                           current.pi().data(), n,
                           options.pi_pseudocount.value_or(options.pseudocount), pi.data());
  }
  if (!options.freeze_A) {
    for (int i = 0; i < n; ++i) {
      detail::reestimate_row(counts.A_numerator.data() +
                                 index(static_cast<std::size_t>(i), static_cast<std::size_t>(n), 0),
                             counts.A_denominator[static_cast<std::size_t>(i)],
                             initial_A.row(i).data(), current_A.row(i).data(), n,
                             options.A_pseudocount.value_or(options.pseudocount), A.row(i).data());
    }
  }
  std::vector<GaussianMixture> emissions = current.emissions();
  if (!options.freeze_emissions) {
    for (int j = 0; j < n; ++j) {
      emissions[static_cast<std::size_t>(j)] =
          reestimate_mixture(initial.emissions()[static_cast<std::size_t>(j)],
                             current.emissions()[static_cast<std::size_t>(j)], counts, j,
                             options.weights_pseudocount.value_or(options.pseudocount), floor);
    }
  }
  return DensityHmm(pi, A, std::move(emissions));
}

// ---------------------------------------------------------------------------------------------
// Data shared by the initialisers

// The width of the first non-empty sequence, or 0 when every sequence is empty.
int first_width(const std::vector<FeatureSequence>& sequences) {
  for (const FeatureSequence& sequence : sequences) {
    if (sequence.rows() > 0) return static_cast<int>(sequence.cols());
  }
  return 0;
}

// Weighted mean and variance of every feature over the observations of the sequences of positive
// weight (the variance is 0 without observations, and at most the largest double).
struct Pooled {
  Eigen::VectorXd mean;
  Eigen::VectorXd variance;
  double weight = 0.0;
};

Pooled pooled_moments(int dimensions, const std::vector<FeatureSequence>& sequences,
                      const std::vector<double>& weights) {
  Pooled pooled{Eigen::VectorXd::Zero(dimensions), Eigen::VectorXd::Zero(dimensions), 0.0};
  for (std::size_t s = 0; s < sequences.size(); ++s) {
    const double w = weight_of(weights, s);
    if (!(w > 0.0)) continue;
    for (Eigen::Index t = 0; t < sequences[s].rows(); ++t) {
      pooled.mean += w * sequences[s].row(t).transpose();
      pooled.weight += w;
    }
  }
  if (!(pooled.weight > 0.0)) return pooled;
  pooled.mean /= pooled.weight;
  for (std::size_t s = 0; s < sequences.size(); ++s) {
    const double w = weight_of(weights, s);
    if (!(w > 0.0)) continue;
    for (Eigen::Index t = 0; t < sequences[s].rows(); ++t) {
      pooled.variance +=
          w * (sequences[s].row(t).transpose() - pooled.mean).array().square().matrix();
    }
  }
  pooled.variance /= pooled.weight;
  for (Eigen::Index d = 0; d < dimensions; ++d) {
    if (!(pooled.variance(d) <= kLargest)) pooled.variance(d) = kLargest;
    if (!std::isfinite(pooled.mean(d))) pooled.mean(d) = 0.0;  // sums overflowed
  }
  return pooled;
}

Eigen::VectorXd floor_from(const VarianceFloor& floor, const Eigen::VectorXd& pooled_variance) {
  const Eigen::Index dimensions = pooled_variance.size();
  Eigen::VectorXd result(dimensions);
  for (Eigen::Index d = 0; d < dimensions; ++d) {
    const double absolute =
        floor.per_feature.empty() ? floor.absolute : floor.per_feature[static_cast<std::size_t>(d)];
    result(d) =
        std::min(kLargest, std::max({absolute, floor.relative * pooled_variance(d), kMinVariance}));
  }
  return result;
}

// The observations the initialisers cluster: those of the non-empty sequences of positive
// weight, in sequence order, and their pooled moments.
struct Points {
  int dimensions = 0;
  std::vector<std::size_t> sequences;  // which sequence each run of points comes from
  std::vector<std::size_t> begin;      // first point of each such sequence, then the end
  RowMajor raw;                        // points × D
  std::vector<double> weights;         // of each point: its sequence's weight
  Pooled pooled;
  Eigen::VectorXd floor;
};

Points collect_points(int states, int components, const std::vector<FeatureSequence>& sequences,
                      const DensityInitOptions& options) {
  if (states < 1) {
    throw option_error("states", "states = " + std::to_string(states) + ", expected >= 1");
  }
  if (components < 1) {
    throw option_error("components",
                       "components = " + std::to_string(components) + ", expected >= 1");
  }
  if (options.kmeans_iterations < 0) {
    throw option_error(
        "kmeans_iterations",
        "kmeans_iterations = " + std::to_string(options.kmeans_iterations) + ", expected >= 0");
  }
  if (!(options.label_pseudocount > 0.0) || !std::isfinite(options.label_pseudocount)) {
    throw option_error("label_pseudocount",
                       "label_pseudocount = " + format_value(options.label_pseudocount) +
                           ", expected a finite number > 0");
  }
  const int dimensions = first_width(sequences);
  DensityBaumWelchOptions shared;  // the weights and floor rules of the trainer
  shared.weights = options.weights;
  shared.variance_floor = options.variance_floor;
  if (auto error = check_options(shared, sequences.size(), std::max(dimensions, 1))) throw *error;
  for (std::size_t s = 0; s < sequences.size(); ++s) {
    check_features(dimensions, sequences[s], "sequence " + std::to_string(s) + ": ");
  }
  Points points;
  points.dimensions = dimensions;
  std::size_t count = 0;
  for (std::size_t s = 0; s < sequences.size(); ++s) {
    if (sequences[s].rows() == 0 || !(weight_of(options.weights, s) > 0.0)) continue;
    points.sequences.push_back(s);
    points.begin.push_back(count);
    count += static_cast<std::size_t>(sequences[s].rows());
  }
  points.begin.push_back(count);
  if (count == 0) {
    throw Error("augur.train.301", "<training data>", "",
                "no observation to initialise from: all " + std::to_string(sequences.size()) +
                    " sequences are empty or of weight 0");
  }
  points.raw.resize(static_cast<Eigen::Index>(count), dimensions);
  points.weights.resize(count);
  for (std::size_t u = 0; u < points.sequences.size(); ++u) {
    const FeatureSequence& sequence = sequences[points.sequences[u]];
    points.raw.middleRows(static_cast<Eigen::Index>(points.begin[u]), sequence.rows()) = sequence;
    std::fill(points.weights.begin() + static_cast<std::ptrdiff_t>(points.begin[u]),
              points.weights.begin() + static_cast<std::ptrdiff_t>(points.begin[u + 1]),
              weight_of(options.weights, points.sequences[u]));
  }
  points.pooled = pooled_moments(dimensions, sequences, options.weights);
  points.floor = floor_from(options.variance_floor, points.pooled.variance);
  return points;
}

// Index k drawn with probability mass[k] / total (total > 0 and finite); as detail::draw().
std::size_t draw_mass(const std::vector<double>& mass, double total, std::mt19937_64& rng) {
  const double u = detail::uniform01(rng) * total;
  double cumulative = 0.0;
  std::size_t last_positive = 0;
  for (std::size_t k = 0; k < mass.size(); ++k) {
    if (!(mass[k] > 0.0)) continue;
    last_positive = k;
    cumulative += mass[k];
    if (u < cumulative) return k;
  }
  return last_positive;
}

// Weighted k-means (k-means++ seeding, then Lloyd) of the points `members` of `scaled`; returns
// each member's cluster (lowest index on ties) and the centres (clusters × D).
std::pair<std::vector<int>, RowMajor> kmeans(const RowMajor& scaled,
                                             const std::vector<double>& weights,
                                             const std::vector<std::size_t>& members, int clusters,
                                             int iterations, std::mt19937_64& rng) {
  const std::size_t m = members.size();
  const Eigen::Index dimensions = scaled.cols();
  RowMajor centres(clusters, dimensions);
  auto distance = [&](std::size_t member, int c) {
    return (scaled.row(static_cast<Eigen::Index>(members[member])) - centres.row(c)).squaredNorm();
  };
  std::vector<double> nearest(m, kInfinity);
  std::vector<double> mass(m);
  for (int c = 0; c < clusters; ++c) {
    double total = 0.0;
    for (std::size_t i = 0; i < m; ++i) {
      mass[i] = weights[members[i]] * (c == 0 ? 1.0 : nearest[i]);
      total += mass[i];
    }
    if (!(total > 0.0) || !std::isfinite(total)) {
      // Every point is a centre already (or the distances overflowed): draw by weight alone.
      total = 0.0;
      for (std::size_t i = 0; i < m; ++i) total += mass[i] = weights[members[i]];
    }
    const std::size_t pick = draw_mass(mass, total, rng);
    centres.row(c) = scaled.row(static_cast<Eigen::Index>(members[pick]));
    for (std::size_t i = 0; i < m; ++i) nearest[i] = std::min(nearest[i], distance(i, c));
  }
  std::vector<int> labels(m, -1);
  auto assign = [&] {
    bool changed = false;
    for (std::size_t i = 0; i < m; ++i) {
      int best = 0;
      double best_distance = distance(i, 0);
      for (int c = 1; c < clusters; ++c) {
        const double value = distance(i, c);
        if (value < best_distance) {
          best_distance = value;
          best = c;
        }
      }
      changed = changed || labels[i] != best;
      labels[i] = best;
    }
    return changed;
  };
  assign();
  for (int iteration = 0; iteration < iterations; ++iteration) {
    RowMajor sums = RowMajor::Zero(clusters, dimensions);
    std::vector<double> totals(static_cast<std::size_t>(clusters), 0.0);
    for (std::size_t i = 0; i < m; ++i) {
      const double w = weights[members[i]];
      sums.row(labels[i]) += w * scaled.row(static_cast<Eigen::Index>(members[i]));
      totals[static_cast<std::size_t>(labels[i])] += w;
    }
    for (int c = 0; c < clusters; ++c) {
      const double total = totals[static_cast<std::size_t>(c)];
      if (total > 0.0 && sums.row(c).allFinite()) centres.row(c) = sums.row(c) / total;
    }
    if (!assign()) break;
  }
  return {labels, centres};
}

// Weighted mean and variance of the points `members` (members non-empty).
std::pair<Eigen::RowVectorXd, Eigen::RowVectorXd> moments(const Points& points,
                                                          const std::vector<std::size_t>& members) {
  const Eigen::Index dimensions = points.raw.cols();
  Eigen::RowVectorXd mean = Eigen::RowVectorXd::Zero(dimensions);
  Eigen::RowVectorXd variance = Eigen::RowVectorXd::Zero(dimensions);
  double total = 0.0;
  for (std::size_t i : members) {
    mean += points.weights[i] * points.raw.row(static_cast<Eigen::Index>(i));
    total += points.weights[i];
  }
  mean /= total;
  for (std::size_t i : members) {
    variance += points.weights[i] *
                (points.raw.row(static_cast<Eigen::Index>(i)) - mean).array().square().matrix();
  }
  variance /= total;
  return {mean, variance};
}

// A probability row from counts, each plus `pseudocount`.
Eigen::VectorXd from_counts(const Eigen::VectorXd& counts, double pseudocount) {
  const Eigen::VectorXd row = counts.array() + pseudocount;
  return row / row.sum();
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Options and floors

std::optional<Error> check_options(const DensityBaumWelchOptions& options,
                                   std::size_t sequence_count, int dimensions) {
  BaumWelchOptions shared;
  shared.max_iterations = options.max_iterations;
  shared.tolerance = options.tolerance;
  shared.pseudocount = options.pseudocount;
  shared.pi_pseudocount = options.pi_pseudocount;
  shared.A_pseudocount = options.A_pseudocount;
  shared.threads = options.threads;
  shared.weights = options.weights;
  if (auto error = check_options(shared, sequence_count)) return error;
  auto non_negative = [](const std::string& name, double value) -> std::optional<Error> {
    if (value >= 0.0 && std::isfinite(value)) return std::nullopt;
    return option_error(name,
                        name + " = " + format_value(value) + ", expected a finite number >= 0");
  };
  if (auto error = non_negative("weights_pseudocount", options.weights_pseudocount.value_or(0.0))) {
    return error;
  }
  const VarianceFloor& floor = options.variance_floor;
  if (auto error = non_negative("variance_floor/absolute", floor.absolute)) return error;
  if (!floor.per_feature.empty() &&
      floor.per_feature.size() != static_cast<std::size_t>(dimensions)) {
    return option_error("variance_floor/per_feature",
                        std::to_string(floor.per_feature.size()) + " per-feature floors for " +
                            std::to_string(dimensions) + " features, expected one per feature");
  }
  for (std::size_t d = 0; d < floor.per_feature.size(); ++d) {
    if (auto error =
            non_negative("variance_floor/per_feature/" + std::to_string(d), floor.per_feature[d])) {
      return error;
    }
  }
  if (auto error = non_negative("variance_floor/relative", floor.relative)) return error;
  return std::nullopt;
}

Eigen::VectorXd effective_variance_floor(const VarianceFloor& floor, int dimensions,
                                         const std::vector<FeatureSequence>& sequences,
                                         const std::vector<double>& weights) {
  return floor_from(floor, pooled_moments(dimensions, sequences, weights).variance);
}

// ---------------------------------------------------------------------------------------------
// Baum-Welch

DensityBaumWelchResult density_baum_welch(const DensityHmm& initial,
                                          const std::vector<FeatureSequence>& sequences,
                                          const DensityBaumWelchOptions& options) {
  const int dimensions = initial.num_dimensions();
  if (auto error = check_options(options, sequences.size(), dimensions)) throw *error;
  for (std::size_t s = 0; s < sequences.size(); ++s) {
    check_features(initial, sequences[s], "sequence " + std::to_string(s) + ": ");
  }
  std::vector<std::size_t> used;
  std::vector<std::size_t> skipped;
  for (std::size_t s = 0; s < sequences.size(); ++s) {
    const bool weightless = !options.weights.empty() && options.weights[s] == 0.0;
    (sequences[s].rows() == 0 || weightless ? skipped : used).push_back(s);
  }
  DensityBaumWelchResult result{
      initial,
      {},
      {},
      0,
      false,
      effective_variance_floor(options.variance_floor, dimensions, sequences, options.weights)};
  for (int k = 0;; ++k) {
    if (used.empty()) throw no_usable_sequence(sequences.size());
    if (k == options.max_iterations) {
      // L_n only needs the forward pass.
      result.loglik_history.push_back(total_log_likelihood(result.model, sequences, options.weights,
                                                           used, options.threads, options.pool));
      break;
    }
    DensityCounts counts =
        expectation(result.model, sequences, options.weights, used, options.threads, options.pool);
    if (!counts.impossible.empty()) {
      // Sequences impossible under the current model carry no information: dropped for good.
      skipped.insert(skipped.end(), counts.impossible.begin(), counts.impossible.end());
      std::vector<std::size_t> still_used;
      std::set_difference(used.begin(), used.end(), counts.impossible.begin(),
                          counts.impossible.end(), std::back_inserter(still_used));
      used.swap(still_used);
      if (used.empty()) throw no_usable_sequence(sequences.size());
    }
    result.loglik_history.push_back(counts.log_likelihood);
    if (options.on_iteration) options.on_iteration(k, counts.log_likelihood);
    if (k > 0 && options.tolerance > 0.0) {
      const double previous = result.loglik_history[static_cast<std::size_t>(k - 1)];
      const double improvement = counts.log_likelihood - previous;
      if (improvement < options.tolerance * std::max(std::abs(previous), 1.0)) {
        result.converged = true;
        break;
      }
    }
    result.model = maximization(initial, result.model, counts, options, result.variance_floor);
    ++result.iterations;
  }
  std::sort(skipped.begin(), skipped.end());
  result.skipped_sequences = skipped;
  return result;
}

// ---------------------------------------------------------------------------------------------
// Initial models

DensityHmm kmeans_density_hmm(int states, int components,
                              const std::vector<FeatureSequence>& sequences, std::uint64_t seed,
                              const DensityInitOptions& options) {
  const Points points = collect_points(states, components, sequences, options);
  const int dimensions = points.dimensions;
  const std::size_t count = points.weights.size();
  // Distances in units of each feature's pooled standard deviation.
  RowMajor scaled = points.raw;
  Eigen::RowVectorXd scale = Eigen::RowVectorXd::Ones(dimensions);
  for (int d = 0; d < dimensions; ++d) {
    const double deviation = std::sqrt(points.pooled.variance(d));
    if (deviation > 0.0 && std::isfinite(1.0 / deviation)) scale(d) = deviation;
    scaled.col(d) /= scale(d);
  }
  std::mt19937_64 rng(seed);
  std::vector<std::size_t> everyone(count);
  for (std::size_t i = 0; i < count; ++i) everyone[i] = i;
  const auto [labels, centres] =
      kmeans(scaled, points.weights, everyone, states, options.kmeans_iterations, rng);

  const double c = options.label_pseudocount;
  std::vector<GaussianMixture> emissions;
  for (int j = 0; j < states; ++j) {
    std::vector<std::size_t> members;
    for (std::size_t i = 0; i < count; ++i) {
      if (labels[i] == j) members.push_back(i);
    }
    GaussianMixture mixture{Eigen::VectorXd(components), Eigen::MatrixXd(components, dimensions),
                            Eigen::MatrixXd(components, dimensions)};
    if (members.empty()) {  // a cluster without points: its centre, the data's spread
      for (int k = 0; k < components; ++k) {
        mixture.means.row(k) = centres.row(j).cwiseProduct(scale);
        mixture.variances.row(k) =
            points.pooled.variance.transpose().cwiseMax(points.floor.transpose());
      }
      mixture.weights.setConstant(1.0 / components);
      emissions.push_back(std::move(mixture));
      continue;
    }
    const auto cluster = moments(points, members);
    const Eigen::RowVectorXd cluster_variance =
        members.size() >= 2 ? cluster.second
                            : Eigen::RowVectorXd(points.pooled.variance.transpose());
    const auto [sublabels, subcentres] =
        kmeans(scaled, points.weights, members, components, options.kmeans_iterations, rng);
    Eigen::VectorXd shares = Eigen::VectorXd::Zero(components);
    for (int k = 0; k < components; ++k) {
      std::vector<std::size_t> part;
      for (std::size_t i = 0; i < members.size(); ++i) {
        if (sublabels[i] == k) part.push_back(members[i]);
      }
      Eigen::RowVectorXd variance = cluster_variance;
      if (part.empty()) {
        mixture.means.row(k) = subcentres.row(k).cwiseProduct(scale);
      } else {
        const auto component = moments(points, part);
        mixture.means.row(k) = component.first;
        if (part.size() >= 2) variance = component.second;
        for (std::size_t i : part) shares(k) += points.weights[i];
      }
      mixture.variances.row(k) = variance.cwiseMax(points.floor.transpose()).cwiseMin(kLargest);
    }
    mixture.weights = from_counts(shares, c);
    emissions.push_back(std::move(mixture));
  }
  // π and A from the label sequence of each sequence.
  Eigen::VectorXd first = Eigen::VectorXd::Zero(states);
  Eigen::MatrixXd transitions = Eigen::MatrixXd::Zero(states, states);
  for (std::size_t u = 0; u + 1 < points.begin.size(); ++u) {
    const double w = points.weights[points.begin[u]];
    first(labels[points.begin[u]]) += w;
    for (std::size_t i = points.begin[u] + 1; i < points.begin[u + 1]; ++i) {
      transitions(labels[i - 1], labels[i]) += w;
    }
  }
  Eigen::MatrixXd A(states, states);
  for (int i = 0; i < states; ++i)
    A.row(i) = from_counts(transitions.row(i).transpose(), c).transpose();
  return DensityHmm(from_counts(first, c), A, std::move(emissions));
}

DensityHmm random_density_hmm(int states, int components,
                              const std::vector<FeatureSequence>& sequences, std::uint64_t seed,
                              const DensityInitOptions& options) {
  const Points points = collect_points(states, components, sequences, options);
  std::mt19937_64 rng(seed);
  auto random_row = [&](int size) {
    Eigen::VectorXd row(size);
    for (int k = 0; k < size; ++k) row(k) = 0.2 + detail::uniform01(rng);  // bounded away from 0
    return Eigen::VectorXd(row / row.sum());
  };
  double total_weight = 0.0;
  for (double w : points.weights) total_weight += w;
  const Eigen::RowVectorXd variance =
      points.pooled.variance.transpose().cwiseMax(points.floor.transpose()).cwiseMin(kLargest);
  Eigen::VectorXd pi = random_row(states);
  Eigen::MatrixXd A(states, states);
  for (int i = 0; i < states; ++i) A.row(i) = random_row(states).transpose();
  std::vector<GaussianMixture> emissions;
  for (int j = 0; j < states; ++j) {
    GaussianMixture mixture{random_row(components), Eigen::MatrixXd(components, points.dimensions),
                            Eigen::MatrixXd(components, points.dimensions)};
    for (int k = 0; k < components; ++k) {
      const std::size_t pick = draw_mass(points.weights, total_weight, rng);
      mixture.means.row(k) = points.raw.row(static_cast<Eigen::Index>(pick));
      mixture.variances.row(k) = variance;
    }
    emissions.push_back(std::move(mixture));
  }
  return DensityHmm(pi, A, std::move(emissions));
}

// ---------------------------------------------------------------------------------------------
// Restarts and selection

DensityTrainingResult train_density(const std::vector<FeatureSequence>& sequences,
                                    const DensityTrainingOptions& options) {
  if (options.states < 1) {
    throw option_error("states", "states = " + std::to_string(options.states) + ", expected >= 1");
  }
  if (options.components < 1) {
    throw option_error("components",
                       "components = " + std::to_string(options.components) + ", expected >= 1");
  }
  if (options.restarts < 1) {
    throw option_error("restarts",
                       "restarts = " + std::to_string(options.restarts) + ", expected >= 1");
  }
  if (auto error = check_options(options.baum_welch, sequences.size(),
                                 std::max(first_width(sequences), 1))) {
    throw *error;
  }
  DensityInitOptions init;
  init.kmeans_iterations = options.kmeans_iterations;
  init.label_pseudocount = options.label_pseudocount;
  init.variance_floor = options.baum_welch.variance_floor;
  init.weights = options.baum_welch.weights;
  std::optional<DensityTrainingResult> result;
  for (int r = 0; r < options.restarts; ++r) {
    // Well-separated seeds per restart (golden-ratio increment, as in splitmix64).
    const std::uint64_t seed = options.seed + static_cast<std::uint64_t>(r) * 0x9E3779B97F4A7C15ull;
    const DensityHmm start =
        r == 0 || options.restart_init == DensityRestartInit::kmeans
            ? kmeans_density_hmm(options.states, options.components, sequences, seed, init)
            : random_density_hmm(options.states, options.components, sequences, seed, init);
    DensityBaumWelchResult candidate = density_baum_welch(start, sequences, options.baum_welch);
    const double loglik = candidate.loglik_history.back();
    if (!result) {
      result = DensityTrainingResult{std::move(candidate), 0, {}};
    } else if (loglik > result->best.loglik_history.back()) {
      result->best = std::move(candidate);
      result->best_restart = r;
    }
    result->restart_logliks.push_back(loglik);
    if (options.on_restart) options.on_restart(r, loglik);
  }
  return std::move(*result);
}

int free_parameters(const DensityHmm& hmm) {
  auto row_parameters = [](const auto& row) {
    int positive = 0;
    for (Eigen::Index k = 0; k < row.size(); ++k) positive += row(k) > 0.0 ? 1 : 0;
    return positive - 1;
  };
  int count = row_parameters(hmm.pi());
  for (Eigen::Index i = 0; i < hmm.A().rows(); ++i) count += row_parameters(hmm.A().row(i));
  for (const GaussianMixture& mixture : hmm.emissions()) {
    const int weights = row_parameters(mixture.weights);
    count += weights + (weights + 1) * 2 * hmm.num_dimensions();
  }
  return count;
}

std::optional<Error> check_heavy_tails(const HeavyTails& tails) {
  if (!(tails.weight >= 0.0 && tails.weight < 1.0)) {
    return option_error("tail_weight",
                        "tail weight " + format_value(tails.weight) + " is not in [0, 1)");
  }
  if (!(tails.scale >= 1.0 && tails.scale < kInfinity)) {
    return option_error("tail_scale",
                        "tail scale " + format_value(tails.scale) + " is not finite and >= 1");
  }
  return std::nullopt;
}

DensityHmm with_heavy_tails(const DensityHmm& hmm, const HeavyTails& tails) {
  if (auto error = check_heavy_tails(tails)) throw *error;
  if (tails.weight == 0.0 || tails.scale == 1.0) return hmm;
  const Eigen::Index components = hmm.num_components();
  const Eigen::Index dimensions = hmm.num_dimensions();
  const double variance_factor = tails.scale * tails.scale;
  std::vector<GaussianMixture> emissions;
  emissions.reserve(hmm.emissions().size());
  for (const GaussianMixture& mixture : hmm.emissions()) {
    GaussianMixture heavy{Eigen::VectorXd(2 * components),
                          Eigen::MatrixXd(2 * components, dimensions),
                          Eigen::MatrixXd(2 * components, dimensions)};
    heavy.weights << (1.0 - tails.weight) * mixture.weights, tails.weight * mixture.weights;
    heavy.means << mixture.means, mixture.means;
    heavy.variances << mixture.variances, variance_factor * mixture.variances;
    if (!heavy.variances.allFinite()) {
      throw option_error("tail_scale",
                         "tail scale " + format_value(tails.scale) + " makes a variance overflow");
    }
    emissions.push_back(std::move(heavy));
  }
  return DensityHmm(hmm.pi(), hmm.A(), std::move(emissions));
}

DensitySelectionResult select_density_model(const std::vector<FeatureSequence>& sequences,
                                            const DensitySelectionOptions& options) {
  if (options.min_states < 1 || options.max_states < options.min_states) {
    throw option_error("states", "states " + std::to_string(options.min_states) + ":" +
                                     std::to_string(options.max_states) +
                                     " is not a range of sizes >= 1 (MIN:MAX with MIN <= MAX)");
  }
  if (options.min_components < 1 || options.max_components < options.min_components) {
    throw option_error("components", "components " + std::to_string(options.min_components) + ":" +
                                         std::to_string(options.max_components) +
                                         " is not a range of sizes >= 1 (MIN:MAX with MIN <= MAX)");
  }
  const bool heldout = options.criterion == SelectionCriterion::heldout;
  if (heldout && options.heldout_every < 2) {
    throw option_error("heldout_every", "heldout_every = " + std::to_string(options.heldout_every) +
                                            ", expected >= 2");
  }
  const std::vector<double>& weights = options.training.baum_welch.weights;
  const int dimensions = first_width(sequences);
  if (auto error =
          check_options(options.training.baum_welch, sequences.size(), std::max(dimensions, 1))) {
    throw *error;
  }
  // Here, so that a message names the sequence by its index in `sequences`, not in the split.
  for (std::size_t s = 0; s < sequences.size(); ++s) {
    check_features(dimensions, sequences[s], "sequence " + std::to_string(s) + ": ");
  }
  std::vector<std::size_t> heldout_indices;
  std::vector<FeatureSequence> training, scoring;
  std::vector<double> training_weights;
  for (std::size_t s = 0; s < sequences.size(); ++s) {
    const bool held =
        heldout && static_cast<int>(s % static_cast<std::size_t>(options.heldout_every)) ==
                       options.heldout_every - 1;
    if (held) {
      heldout_indices.push_back(s);
      scoring.push_back(sequences[s]);
    } else {
      training.push_back(sequences[s]);
      if (!weights.empty()) training_weights.push_back(weights[s]);
    }
  }
  if (heldout && (scoring.empty() || training.empty())) {
    throw option_error("heldout_every",
                       "held-out selection needs sequences both to train on and to score; " +
                           std::to_string(sequences.size()) + " sequences give " +
                           std::to_string(training.size()) + " and " +
                           std::to_string(scoring.size()));
  }
  double observations = 0.0;
  for (const FeatureSequence& sequence : training)
    observations += static_cast<double>(sequence.rows());
  DensityTrainingOptions per_size = options.training;
  if (heldout) per_size.baum_welch.weights = training_weights;
  std::vector<DensitySelectionCandidate> candidates;
  std::optional<DensityTrainingResult> best;
  int best_states = 0;
  int best_components = 0;
  double best_score = 0.0;
  for (int n = options.min_states; n <= options.max_states; ++n) {
    for (int k = options.min_components; k <= options.max_components; ++k) {
      per_size.states = n;
      per_size.components = k;
      DensityTrainingResult trained = train_density(training, per_size);
      DensitySelectionCandidate candidate;
      candidate.states = n;
      candidate.components = k;
      candidate.parameters = free_parameters(trained.best.model);
      candidate.loglik = trained.best.loglik_history.back();
      candidate.bic =
          -2.0 * candidate.loglik + candidate.parameters * std::log(std::max(observations, 1.0));
      double score = -candidate.bic;
      if (heldout) {
        candidate.heldout_loglik = 0.0;
        for (double value :
             log_likelihoods(trained.best.model, scoring, per_size.baum_welch.threads)) {
          candidate.heldout_loglik += value;
        }
        score = candidate.heldout_loglik;
      }
      candidates.push_back(candidate);
      if (!best || score > best_score) {  // strict: ties keep the earlier candidate
        best_score = score;
        best = std::move(trained);
        best_states = n;
        best_components = k;
      }
    }
  }
  return DensitySelectionResult{std::move(*best), best_states, best_components,
                                std::move(candidates), std::move(heldout_indices)};
}

}  // namespace augur
