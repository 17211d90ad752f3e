// algorithms.cpp: batch likelihood (scalar and 16-lane interleaved), Viterbi, posteriors, sampling.
#include "augur/core/algorithms.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

#include "augur/core/forward_filter.hpp"
#include "batch_work.hpp"
#include "forward_lanes.hpp"
#include "forward_step.hpp"
#include "posteriors.hpp"
#include "random_draws.hpp"

namespace augur {
namespace {

constexpr double kNegativeInfinity = -std::numeric_limits<double>::infinity();

// One sequence through the online filter's steps, so batch and online scoring agree bit for bit.
double score_one(const Hmm& hmm, const int* symbols, std::size_t length) {
  ForwardFilter filter(hmm);
  for (std::size_t t = 0; t < length; ++t) {
    filter.add(symbols[t]);
    if (filter.impossible()) return kNegativeInfinity;
  }
  return filter.log_likelihood();
}

// log P of every sequence, sixteen at a time on the lane kernel: the one implementation behind
// every form of batch (std::vector per sequence, flat buffer with offsets). span_of(s) gives
// sequence s as a SymbolSpan: no copy of the batch's spans is made.
template <class SpanOf>
std::vector<double> score_spans(const Hmm& hmm, std::size_t count, const SpanOf& span_of,
                                int threads, ThreadPool* pool) {
  if (pool == nullptr && threads < 1) {
    throw std::invalid_argument("threads = " + std::to_string(threads) + ", expected >= 1");
  }
  const int num_symbols = hmm.num_symbols();
  // Longest first, so the lanes of one block have similar lengths and little idle work.
  const std::vector<std::size_t> order =
      detail::longest_first(count, [&](std::size_t s) { return span_of(s).length; });
  std::vector<double> results(count);
  constexpr int kLanes = detail::kForwardLanes;
  const std::size_t blocks = (order.size() + kLanes - 1) / kLanes;
  // Blocks of kLanes sequences are taken in turn by the workers, which check their symbols and
  // score them; each is scored the same way whoever takes it. A block with a symbol out of range
  // is not scored: check_sequences then throws, naming the first such symbol, as before.
  std::atomic<std::size_t> next_block{0};
  std::atomic<bool> symbol_out_of_range{false};
  const detail::ForwardTables& tables = *hmm.tables();
  auto worker = [&] {
    detail::SymbolSpan lanes[kLanes];
    double lane_results[kLanes];
    bool lane_out_of_range[kLanes];
    for (std::size_t block = next_block++; block < blocks; block = next_block++) {
      const std::size_t start = block * kLanes;
      const int used = static_cast<int>(std::min<std::size_t>(kLanes, order.size() - start));
      bool in_range = true;
      for (int l = 0; l < used; ++l) {
        lanes[l] = span_of(order[start + l]);
        in_range =
            in_range & detail::symbols_in_range(lanes[l].symbols, lanes[l].length, num_symbols);
      }
      if (!in_range) {
        symbol_out_of_range = true;
        continue;
      }
      detail::forward_lanes(tables, lanes, used, lane_results, lane_out_of_range);
      for (int l = 0; l < used; ++l) {
        // A lane whose α̂ left the linear range is scored again with the filter's log-space steps.
        results[order[start + l]] = lane_out_of_range[l]
                                        ? score_one(hmm, lanes[l].symbols, lanes[l].length)
                                        : lane_results[l];
      }
    }
  };
  detail::run_workers(pool, threads, blocks, worker);
  if (symbol_out_of_range) {  // throws
    std::vector<detail::SymbolSpan> spans(count);
    for (std::size_t s = 0; s < count; ++s) spans[s] = span_of(s);
    detail::check_sequences(spans, num_symbols);
  }
  return results;
}

}  // namespace

double log_likelihood(const Hmm& hmm, const Sequence& sequence) {
  detail::check_sequence(sequence, hmm.num_symbols());
  return score_one(hmm, sequence.data(), sequence.size());
}

std::vector<double> log_likelihoods(const Hmm& hmm, const std::vector<Sequence>& sequences) {
  return log_likelihoods(hmm, sequences, 1);
}

namespace {
/// Sequence s of a std::vector batch as a span.
auto spans_of(const std::vector<Sequence>& sequences) {
  return [&sequences](std::size_t s) {
    return detail::SymbolSpan{sequences[s].data(), sequences[s].size()};
  };
}

/// Sequence s of a flat batch as a span, once its offsets are checked.
auto spans_of(const SequenceBatch& sequences) {
  for (std::size_t s = 0; s < sequences.size(); ++s) {
    if (sequences.offset(s + 1) < sequences.offset(s)) {
      throw std::invalid_argument("batch offsets: sequence " + std::to_string(s) + " ends at " +
                                  std::to_string(sequences.offset(s + 1)) + ", before it starts (" +
                                  std::to_string(sequences.offset(s)) + ")");
    }
  }
  return [&sequences](std::size_t s) {
    return detail::SymbolSpan{sequences.symbols(s), sequences.length(s)};
  };
}
}  // namespace

std::vector<double> log_likelihoods(const Hmm& hmm, const std::vector<Sequence>& sequences,
                                    int threads) {
  return score_spans(hmm, sequences.size(), spans_of(sequences), threads, nullptr);
}

std::vector<double> log_likelihoods(const Hmm& hmm, const std::vector<Sequence>& sequences,
                                    ThreadPool& pool) {
  return score_spans(hmm, sequences.size(), spans_of(sequences), 1, &pool);
}

std::vector<double> log_likelihoods(const Hmm& hmm, const SequenceBatch& sequences, int threads) {
  return score_spans(hmm, sequences.size(), spans_of(sequences), threads, nullptr);
}

std::vector<double> log_likelihoods(const Hmm& hmm, const SequenceBatch& sequences,
                                    ThreadPool& pool) {
  return score_spans(hmm, sequences.size(), spans_of(sequences), 1, &pool);
}

ViterbiResult viterbi(const Hmm& hmm, const Sequence& sequence) {
  detail::check_sequence(sequence, hmm.num_symbols());
  const int n = hmm.num_states();
  const std::size_t length = sequence.size();
  if (length == 0) return {{}, 0.0};
  // The log tables of the forward filter's log-space steps (libm's log, -inf for 0).
  const detail::ForwardTables& tables = *hmm.tables();
  const double* log_pi = tables.log_pi.data();
  const double* log_A = tables.log_A.data();  // log a_ij at [i*N + j]
  // δ_t(j) = max_i [δ_{t-1}(i) + log a_ij] + log b_j(O_t); ψ_t(j) = the argmax (Rabiner eqs.
  // 32-35).
  std::vector<double> delta(n), next(n);
  std::vector<int> backpointer(length * n, 0);
  const double* log_b = tables.log_emission(sequence[0]);
  for (int j = 0; j < n; ++j) delta[j] = log_pi[j] + log_b[j];
  for (std::size_t t = 1; t < length; ++t) {
    log_b = tables.log_emission(sequence[t]);
    for (int j = 0; j < n; ++j) {
      double best = kNegativeInfinity;
      int best_state = 0;
      for (int i = 0; i < n; ++i) {
        const double candidate = delta[i] + log_A[i * n + j];
        if (candidate > best) {  // strict: ties keep the lowest state index
          best = candidate;
          best_state = i;
        }
      }
      next[j] = best + log_b[j];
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
  const auto length = static_cast<Eigen::Index>(sequence.size());
  Eigen::MatrixXd gamma = Eigen::MatrixXd::Zero(length, n);
  detail::PosteriorWork work;
  std::vector<double> values;
  if (detail::posteriors(*hmm.tables(), sequence, work, values, nullptr, 1.0) ==
      kNegativeInfinity) {
    return gamma;
  }
  for (Eigen::Index t = 0; t < length; ++t) {
    for (int i = 0; i < n; ++i) gamma(t, i) = values[static_cast<std::size_t>(t) * n + i];
  }
  return gamma;
}

std::vector<int> posterior_decode(const Eigen::MatrixXd& gamma) {
  std::vector<int> states(static_cast<std::size_t>(gamma.rows()), -1);
  for (Eigen::Index t = 0; t < gamma.rows(); ++t) {
    double best = 0.0;
    for (Eigen::Index i = 0; i < gamma.cols(); ++i) {
      if (gamma(t, i) > best) {  // strict: ties keep the lowest state index
        best = gamma(t, i);
        states[static_cast<std::size_t>(t)] = static_cast<int>(i);
      }
    }
  }
  return states;
}

Eigen::MatrixXd predict_symbols(const Hmm& hmm, const Sequence& sequence, int steps) {
  if (steps < 0) {
    throw std::invalid_argument("steps = " + std::to_string(steps) + " is negative, expected >= 0");
  }
  detail::check_sequence(sequence, hmm.num_symbols());
  ForwardFilter filter(hmm);
  for (int symbol : sequence) filter.add(symbol);
  Eigen::MatrixXd result = Eigen::MatrixXd::Zero(steps, hmm.num_symbols());
  if (filter.impossible()) return result;
  // P(q_{t+k} | O_1..t) = α̂_t Aᵏ (π when t = 0 and k = 1); P(O_{t+k} = o | O_1..t) = Σ_j of it
  // times b_j(o).
  Eigen::RowVectorXd state = filter.state_probabilities().transpose();
  for (int k = 0; k < steps; ++k) {
    if (k > 0 || !sequence.empty()) state = state * hmm.A();
    result.row(k) = state * hmm.B();
  }
  return result;
}

std::vector<SampledSequence> sample(const Hmm& hmm, int count, int length, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<SampledSequence> result(static_cast<std::size_t>(std::max(count, 0)));
  for (auto& sampled : result) {
    sampled.states.reserve(static_cast<std::size_t>(std::max(length, 0)));
    sampled.symbols.reserve(static_cast<std::size_t>(std::max(length, 0)));
    int state = -1;
    for (int t = 0; t < length; ++t) {
      state = t == 0 ? detail::draw(hmm.pi(), hmm.num_states(), rng)
                     : detail::draw(hmm.A().row(state), hmm.num_states(), rng);
      sampled.states.push_back(state);
      sampled.symbols.push_back(detail::draw(hmm.B().row(state), hmm.num_symbols(), rng));
    }
  }
  return result;
}

}  // namespace augur
