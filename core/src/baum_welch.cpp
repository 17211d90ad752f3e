// baum_welch.cpp: Baum-Welch re-estimation, seeded restarts and random initial models.
#include "augur/core/baum_welch.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>

#include "batch_work.hpp"
#include "baum_welch_e_step.hpp"
#include "forward_step.hpp"
#include "posterior_lanes.hpp"
#include "posteriors.hpp"
#include "reestimation.hpp"

namespace augur {
namespace {

// Sequences are accumulated in fixed chunks (of whole lane blocks) and the chunk totals summed in
// chunk order, so the result is the same whatever the number of threads.
constexpr std::size_t kLanes = detail::kForwardLanes;
constexpr std::size_t kChunkSize = 2 * kLanes;

// Expected counts of one E-step: the chain's, and the symbols' (Rabiner 1989, eq. 40c).
struct ExpectedCounts : detail::ChainCounts {
  explicit ExpectedCounts(int n = 0, int m = 0)
      : ChainCounts(static_cast<std::size_t>(n)),
        B_numerator(static_cast<std::size_t>(n) * static_cast<std::size_t>(m), 0.0),
        B_denominator(static_cast<std::size_t>(n), 0.0) {}

  void add(const ExpectedCounts& other) {
    add_chain(other);
    detail::add_to(B_numerator, other.B_numerator);
    detail::add_to(B_denominator, other.B_denominator);
  }

  std::vector<double> B_numerator;    // Σ_{t: O_t = k} γ_t(j), at [j * M + k]
  std::vector<double> B_denominator;  // Σ_t γ_t(j)
};

struct Workspace {
  detail::PosteriorWork posterior;
  std::vector<double> gamma;
  detail::LaneWork lane_work;
  detail::LaneCounts lane_counts;
};

void accumulate_sequence(const detail::ForwardTables& tables, const Sequence& sequence,
                         std::size_t index, double weight, Workspace& work,
                         ExpectedCounts& counts) {
  const int n = tables.num_states;
  const int m = tables.num_symbols;
  const double log_p = detail::posteriors(tables, sequence, work.posterior, work.gamma,
                                          counts.A_numerator.data(), weight);
  if (log_p == -std::numeric_limits<double>::infinity()) {
    counts.impossible.push_back(index);
    return;
  }
  counts.log_likelihood += weight * log_p;
  counts.weight_used += weight;
  const std::size_t length = sequence.size();
  for (std::size_t t = 0; t < length; ++t) {
    const double* gamma = work.gamma.data() + t * n;
    const int symbol = sequence[t];
    for (int i = 0; i < n; ++i) {
      const double weighted = weight * gamma[i];  // w γ_t(i)
      if (t == 0) counts.pi[i] += weighted;
      counts.B_numerator[i * m + symbol] += weighted;
      counts.B_denominator[i] += weighted;
      if (t + 1 < length) counts.A_denominator[i] += weighted;
    }
  }
}

// Up to kLanes sequences (sequences[indices[0..used)]) through the lane E-step; their weighted
// counts are added lane by lane, in order. A lane that left the linear range is redone by
// accumulate_sequence (posteriors(), which falls back to log space).
void accumulate_block(const detail::ForwardTables& tables, const std::vector<Sequence>& sequences,
                      const std::size_t* indices, int used, const std::vector<double>& weights,
                      Workspace& work, ExpectedCounts& counts) {
  const std::size_t n = static_cast<std::size_t>(tables.num_states);
  const std::size_t m = static_cast<std::size_t>(tables.num_symbols);
  detail::SymbolSpan spans[kLanes];
  for (int l = 0; l < used; ++l) {
    const Sequence& sequence = sequences[indices[l]];
    spans[l] = {sequence.data(), sequence.size()};
  }
  double lane_weights[kLanes];
  for (int l = 0; l < used; ++l) lane_weights[l] = weights.empty() ? 1.0 : weights[indices[l]];
  detail::posterior_lanes(tables, spans, used, lane_weights, work.lane_work, work.lane_counts);
  const detail::LaneCounts& lane = work.lane_counts;
  for (int l = 0; l < used; ++l) {
    const std::size_t index = indices[l];
    const double weight = lane_weights[l];
    if (lane.out_of_range[l]) {
      accumulate_sequence(tables, sequences[index], index, weight, work, counts);
      continue;
    }
    if (lane.log_p[l] == -std::numeric_limits<double>::infinity()) {
      counts.impossible.push_back(index);
      continue;
    }
    counts.log_likelihood += weight * lane.log_p[l];
    counts.weight_used += weight;
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t cell = i * kLanes + static_cast<std::size_t>(l);
      counts.pi[i] += weight * lane.pi[cell];
      counts.A_denominator[i] += weight * lane.A_denominator[cell];
      counts.B_denominator[i] += weight * lane.B_denominator[cell];
    }
    for (std::size_t ij = 0; ij < n * n; ++ij) {
      counts.A_numerator[ij] +=
          weight * lane.A_numerator[ij * kLanes + static_cast<std::size_t>(l)];
    }
  }
  // The block's B counts, already weighted and summed over its usable lanes.
  for (std::size_t k = 0; k < m; ++k) {
    for (std::size_t i = 0; i < n; ++i)
      counts.B_numerator[i * m + k] += lane.B_numerator[k * n + i];
  }
}

// The order in which the E-step takes the used sequences: the lane path takes them longest first,
// so the lanes of one block have similar lengths and little idle work. Fixed whatever the number
// of threads, and made once per training run (again when sequences are dropped), not per
// iteration.
std::vector<std::size_t> e_step_order(const std::vector<Sequence>& sequences,
                                      const std::vector<std::size_t>& used,
                                      detail::EStepKernel kernel) {
  if (kernel != detail::EStepKernel::lanes) return used;
  const std::vector<std::size_t> by_length =
      detail::longest_first(used.size(), [&](std::size_t k) { return sequences[used[k]].size(); });
  std::vector<std::size_t> order(used.size());
  for (std::size_t k = 0; k < used.size(); ++k) order[k] = used[by_length[k]];
  return order;
}

ExpectedCounts expectation(const Hmm& hmm, const std::vector<Sequence>& sequences,
                           const std::vector<double>& weights,
                           const std::vector<std::size_t>& order, int threads, ThreadPool* pool,
                           detail::EStepKernel kernel) {
  const detail::ForwardTables& tables = *hmm.tables();
  const std::size_t chunks = (order.size() + kChunkSize - 1) / kChunkSize;
  std::vector<ExpectedCounts> chunk_counts(chunks,
                                           ExpectedCounts(tables.num_states, tables.num_symbols));
  std::atomic<std::size_t> next_chunk{0};
  auto worker = [&] {
    Workspace work;
    for (std::size_t c = next_chunk++; c < chunks; c = next_chunk++) {
      const std::size_t end = std::min(order.size(), (c + 1) * kChunkSize);
      for (std::size_t k = c * kChunkSize; k < end;) {
        if (kernel == detail::EStepKernel::lanes) {
          const std::size_t block = std::min(kLanes, end - k);
          accumulate_block(tables, sequences, order.data() + k, static_cast<int>(block), weights,
                           work, chunk_counts[c]);
          k += block;
        } else {
          const double weight = weights.empty() ? 1.0 : weights[order[k]];
          accumulate_sequence(tables, sequences[order[k]], order[k], weight, work, chunk_counts[c]);
          ++k;
        }
      }
    }
  };
  detail::run_workers(pool, threads, chunks, worker);
  ExpectedCounts total(tables.num_states, tables.num_symbols);
  for (const auto& counts : chunk_counts) total.add(counts);
  std::sort(total.impossible.begin(), total.impossible.end());
  return total;
}

Hmm maximization(const Hmm& initial, const Hmm& current, const ExpectedCounts& counts,
                 const BaumWelchOptions& options) {
  const int n = current.num_states();
  const int m = current.num_symbols();
  // Row-major copies, so rows are contiguous.
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  const RowMajor initial_A = initial.A(), initial_B = initial.B();
  const RowMajor current_A = current.A(), current_B = current.B();
  RowMajor A = current_A, B = current_B;
  Eigen::VectorXd pi = current.pi();
  if (!options.freeze_pi) {
    detail::reestimate_row(counts.pi.data(), counts.weight_used, initial.pi().data(),
                           current.pi().data(), n,
                           options.pi_pseudocount.value_or(options.pseudocount), pi.data());
  }
  for (int i = 0; i < n; ++i) {
    if (!options.freeze_A) {
      detail::reestimate_row(counts.A_numerator.data() + i * n, counts.A_denominator[i],
                             initial_A.row(i).data(), current_A.row(i).data(), n,
                             options.A_pseudocount.value_or(options.pseudocount), A.row(i).data());
    }
    if (!options.freeze_B) {
      detail::reestimate_row(counts.B_numerator.data() + i * m, counts.B_denominator[i],
                             initial_B.row(i).data(), current_B.row(i).data(), m,
                             options.B_pseudocount.value_or(options.pseudocount), B.row(i).data());
    }
  }
  return Hmm(pi, A, B);
}

Error option_error(const std::string& option, const std::string& rule) {
  return Error("augur.train.302", "<training options>", option, rule);
}

std::string format_value(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

}  // namespace

std::optional<Error> check_options(const BaumWelchOptions& options, std::size_t sequence_count) {
  if (options.max_iterations < 0) {
    return option_error("max_iterations",
                        "max_iterations = " + std::to_string(options.max_iterations) +
                            " is negative, expected >= 0");
  }
  if (!(options.tolerance >= 0.0) || !std::isfinite(options.tolerance)) {
    return option_error("tolerance", "tolerance = " + format_value(options.tolerance) +
                                         ", expected a finite number >= 0");
  }
  const std::pair<const char*, double> pseudocounts[] = {
      {"pseudocount", options.pseudocount},
      {"pi_pseudocount", options.pi_pseudocount.value_or(0.0)},
      {"A_pseudocount", options.A_pseudocount.value_or(0.0)},
      {"B_pseudocount", options.B_pseudocount.value_or(0.0)}};
  for (const auto& [name, value] : pseudocounts) {
    if (!(value >= 0.0) || !std::isfinite(value)) {
      return option_error(name, std::string(name) + " = " + format_value(value) +
                                    ", expected a finite number >= 0");
    }
  }
  if (options.threads < 1) {
    return option_error("threads",
                        "threads = " + std::to_string(options.threads) + ", expected >= 1");
  }
  if (!options.weights.empty() && options.weights.size() != sequence_count) {
    return option_error("weights", std::to_string(options.weights.size()) + " weights for " +
                                       std::to_string(sequence_count) +
                                       " sequences, expected one per sequence");
  }
  for (std::size_t s = 0; s < options.weights.size(); ++s) {
    const double weight = options.weights[s];
    if (!(weight >= 0.0) || !std::isfinite(weight)) {
      return option_error("weights/" + std::to_string(s),
                          "weight of sequence " + std::to_string(s) + " = " + format_value(weight) +
                              ", expected a finite number >= 0");
    }
  }
  return std::nullopt;
}

namespace detail {

BaumWelchResult baum_welch_using(EStepKernel kernel, const Hmm& initial,
                                 const std::vector<Sequence>& sequences,
                                 const BaumWelchOptions& options) {
  if (auto error = check_options(options, sequences.size())) throw *error;
  detail::check_sequences(sequences, initial.num_symbols());
  std::vector<std::size_t> used;
  std::vector<std::size_t> skipped;
  for (std::size_t s = 0; s < sequences.size(); ++s) {
    const bool weightless = !options.weights.empty() && options.weights[s] == 0.0;
    (sequences[s].empty() || weightless ? skipped : used).push_back(s);
  }
  std::vector<std::size_t> order = e_step_order(sequences, used, kernel);
  BaumWelchResult result{initial, {}, {}, 0, false};
  for (int k = 0;; ++k) {
    if (k == options.max_iterations) {
      // L_n only needs the forward pass.
      std::vector<Sequence> kept;
      kept.reserve(used.size());
      for (std::size_t s : used) kept.push_back(sequences[s]);
      const std::vector<double> final_log_p =
          options.pool != nullptr ? log_likelihoods(result.model, kept, *options.pool)
                                  : log_likelihoods(result.model, kept, options.threads);
      double total = 0.0;
      for (std::size_t u = 0; u < used.size(); ++u) {
        total += (options.weights.empty() ? 1.0 : options.weights[used[u]]) * final_log_p[u];
      }
      result.loglik_history.push_back(total);
      break;
    }
    ExpectedCounts counts = expectation(result.model, sequences, options.weights, order,
                                        options.threads, options.pool, kernel);
    if (!counts.impossible.empty()) {
      // Sequences impossible under the current model carry no information: drop them for good.
      skipped.insert(skipped.end(), counts.impossible.begin(), counts.impossible.end());
      std::vector<std::size_t> still_used;
      std::set_difference(used.begin(), used.end(), counts.impossible.begin(),
                          counts.impossible.end(), std::back_inserter(still_used));
      used.swap(still_used);
      order = e_step_order(sequences, used, kernel);
    }
    if (used.empty()) {
      throw Error("augur.train.301", "<training data>", "",
                  "no usable sequence: all " + std::to_string(sequences.size()) +
                      " are empty, of weight 0 or impossible under the initial model");
    }
    result.loglik_history.push_back(counts.log_likelihood);
    if (options.on_iteration) options.on_iteration(k, counts.log_likelihood);
    if (k > 0 && options.tolerance > 0.0) {
      const double previous = result.loglik_history[k - 1];
      const double improvement = counts.log_likelihood - previous;
      if (improvement < options.tolerance * std::max(std::abs(previous), 1.0)) {
        result.converged = true;
        break;
      }
    }
    result.model = maximization(initial, result.model, counts, options);
    ++result.iterations;
  }
  std::sort(skipped.begin(), skipped.end());
  result.skipped_sequences = skipped;
  return result;
}

}  // namespace detail

BaumWelchResult baum_welch(const Hmm& initial, const std::vector<Sequence>& sequences,
                           const BaumWelchOptions& options) {
  return detail::baum_welch_using(detail::EStepKernel::lanes, initial, sequences, options);
}

Hmm random_hmm(int num_states, int num_symbols, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  auto random_row = [&](int size) {
    Eigen::VectorXd row(size);
    for (int k = 0; k < size; ++k) {
      row(k) = 0.2 + static_cast<double>(rng() >> 11) * 0x1.0p-53;  // bounded away from 0
    }
    return Eigen::VectorXd(row / row.sum());
  };
  Eigen::VectorXd pi = random_row(num_states);
  Eigen::MatrixXd A(num_states, num_states), B(num_states, num_symbols);
  for (int i = 0; i < num_states; ++i) {
    A.row(i) = random_row(num_states).transpose();
    B.row(i) = random_row(num_symbols).transpose();
  }
  return Hmm(pi, A, B);
}

TrainingResult train(int num_symbols, const std::vector<Sequence>& sequences,
                     const TrainingOptions& options) {
  if (options.states < 1) {
    throw option_error("states", "states = " + std::to_string(options.states) + ", expected >= 1");
  }
  if (options.restarts < 1) {
    throw option_error("restarts",
                       "restarts = " + std::to_string(options.restarts) + ", expected >= 1");
  }
  TrainingResult result{baum_welch(random_hmm(options.states, num_symbols, options.seed), sequences,
                                   options.baum_welch),
                        0,
                        {}};
  result.restart_logliks.push_back(result.best.loglik_history.back());
  if (options.on_restart) options.on_restart(0, result.restart_logliks.back());
  for (int r = 1; r < options.restarts; ++r) {
    // Well-separated seeds per restart (golden-ratio increment, as in splitmix64).
    const std::uint64_t seed = options.seed + static_cast<std::uint64_t>(r) * 0x9E3779B97F4A7C15ull;
    BaumWelchResult candidate =
        baum_welch(random_hmm(options.states, num_symbols, seed), sequences, options.baum_welch);
    result.restart_logliks.push_back(candidate.loglik_history.back());
    if (options.on_restart) options.on_restart(r, result.restart_logliks.back());
    if (candidate.loglik_history.back() > result.best.loglik_history.back()) {
      result.best = std::move(candidate);
      result.best_restart = r;
    }
  }
  return result;
}

int free_parameters(const Hmm& hmm) {
  auto row_parameters = [](const auto& row) {
    int positive = 0;
    for (Eigen::Index k = 0; k < row.size(); ++k) positive += row(k) > 0.0 ? 1 : 0;
    return positive - 1;
  };
  int count = row_parameters(hmm.pi());
  for (Eigen::Index i = 0; i < hmm.A().rows(); ++i) {
    count += row_parameters(hmm.A().row(i)) + row_parameters(hmm.B().row(i));
  }
  return count;
}

SelectionResult select_model(int num_symbols, const std::vector<Sequence>& sequences,
                             const SelectionOptions& options) {
  if (options.min_states < 1 || options.max_states < options.min_states) {
    throw option_error("states", "states " + std::to_string(options.min_states) + ":" +
                                     std::to_string(options.max_states) +
                                     " is not a range of sizes >= 1 (MIN:MAX with MIN <= MAX)");
  }
  const bool heldout = options.criterion == SelectionCriterion::heldout;
  if (heldout && options.heldout_every < 2) {
    throw option_error("heldout_every", "heldout_every = " + std::to_string(options.heldout_every) +
                                            ", expected >= 2");
  }
  std::vector<std::size_t> heldout_indices;
  std::vector<SelectionCandidate> candidates;
  std::optional<TrainingResult> best;
  int best_states = 0;
  std::vector<Sequence> training, scoring;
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
      if (!options.training.baum_welch.weights.empty()) {
        training_weights.push_back(options.training.baum_welch.weights.at(s));
      }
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
  for (const Sequence& sequence : training) observations += static_cast<double>(sequence.size());
  TrainingOptions per_size = options.training;
  if (heldout) per_size.baum_welch.weights = training_weights;
  double best_score = 0.0;
  for (int n = options.min_states; n <= options.max_states; ++n) {
    per_size.states = n;
    TrainingResult trained = train(num_symbols, training, per_size);
    SelectionCandidate candidate;
    candidate.states = n;
    candidate.parameters = free_parameters(trained.best.model);
    candidate.loglik = trained.best.loglik_history.back();
    candidate.bic =
        -2.0 * candidate.loglik + candidate.parameters * std::log(std::max(observations, 1.0));
    double score = -candidate.bic;
    if (heldout) {
      candidate.heldout_loglik = 0.0;
      for (double value : log_likelihoods(trained.best.model, scoring))
        candidate.heldout_loglik += value;
      score = candidate.heldout_loglik;
    }
    candidates.push_back(candidate);
    if (!best || score > best_score) {  // strict: ties keep the smaller size
      best_score = score;
      best = std::move(trained);
      best_states = n;
    }
  }
  return SelectionResult{std::move(*best), best_states, std::move(candidates),
                         std::move(heldout_indices)};
}

}  // namespace augur
