// baum_welch.cpp: Baum-Welch re-estimation, seeded restarts and random initial models.
#include "augur/core/baum_welch.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <random>
#include <thread>

#include "forward_step.hpp"

namespace augur {
namespace {

// Sequences are accumulated in fixed chunks and the chunk totals summed in chunk order, so the
// result is the same whatever the number of threads.
constexpr std::size_t kChunkSize = 32;

// Expected counts of one E-step (Rabiner 1989, eqs. 37-40 summed over sequences, eq. 109).
struct ExpectedCounts {
  explicit ExpectedCounts(int n = 0, int m = 0)
      : pi(n, 0.0), A_numerator(n * n, 0.0), A_denominator(n, 0.0), B_numerator(n * m, 0.0),
        B_denominator(n, 0.0) {}

  void add(const ExpectedCounts& other) {
    auto add_vector = [](std::vector<double>& into, const std::vector<double>& from) {
      for (std::size_t k = 0; k < into.size(); ++k) into[k] += from[k];
    };
    add_vector(pi, other.pi);
    add_vector(A_numerator, other.A_numerator);
    add_vector(A_denominator, other.A_denominator);
    add_vector(B_numerator, other.B_numerator);
    add_vector(B_denominator, other.B_denominator);
    log_likelihood += other.log_likelihood;
    sequences_used += other.sequences_used;
    impossible.insert(impossible.end(), other.impossible.begin(), other.impossible.end());
  }

  std::vector<double> pi;             // Σ γ_1(i)
  std::vector<double> A_numerator;    // Σ_t<T ξ_t(i, j)
  std::vector<double> A_denominator;  // Σ_t<T γ_t(i)
  std::vector<double> B_numerator;    // Σ_{t: O_t = k} γ_t(j), at [j * M + k]
  std::vector<double> B_denominator;  // Σ_t γ_t(j)
  double log_likelihood = 0.0;
  std::size_t sequences_used = 0;
  std::vector<std::size_t> impossible;
};

struct Workspace {
  std::vector<double> alpha, beta, scale;
};

__attribute__((target_clones("avx2", "default"))) void accumulate_sequence(
    const detail::ForwardTables& tables, const Sequence& sequence,
                         std::size_t index, Workspace& work, ExpectedCounts& counts) {
  const int n = tables.num_states;
  const int m = tables.num_symbols;
  if (!detail::forward_backward(tables, sequence, work.alpha, work.beta, work.scale)) {
    counts.impossible.push_back(index);
    return;
  }
  const std::size_t length = sequence.size();
  detail::ScaleAccumulator log_scale;
  for (std::size_t t = 0; t < length; ++t) log_scale.add(work.scale[t]);
  counts.log_likelihood += log_scale.total();
  ++counts.sequences_used;
  const double* a = tables.A.data();
  for (std::size_t t = 0; t < length; ++t) {
    const double* alpha = work.alpha.data() + t * n;
    const double* beta = work.beta.data() + t * n;
    const int symbol = sequence[t];
    for (int i = 0; i < n; ++i) {
      const double gamma = alpha[i] * beta[i];  // γ_t(i) = α̂_t(i) β̂_t(i)
      if (t == 0) counts.pi[i] += gamma;
      counts.B_numerator[i * m + symbol] += gamma;
      counts.B_denominator[i] += gamma;
      if (t + 1 < length) counts.A_denominator[i] += gamma;
    }
    if (t + 1 == length) break;
    // ξ_t(i, j) = α̂_t(i) a_ij b_j(O_{t+1}) β̂_{t+1}(j) / c_{t+1}
    const double* b = tables.emission(sequence[t + 1]);
    const double* beta_next = work.beta.data() + (t + 1) * n;
    const double inverse_scale = 1.0 / work.scale[t + 1];
    for (int i = 0; i < n; ++i) {
      const double alpha_i = alpha[i] * inverse_scale;
      for (int j = 0; j < n; ++j) {
        counts.A_numerator[i * n + j] += alpha_i * a[i * n + j] * b[j] * beta_next[j];
      }
    }
  }
}

ExpectedCounts expectation(const Hmm& hmm, const std::vector<Sequence>& sequences,
                           const std::vector<std::size_t>& used, int threads) {
  const detail::ForwardTables& tables = *hmm.tables();
  const std::size_t chunks = (used.size() + kChunkSize - 1) / kChunkSize;
  std::vector<ExpectedCounts> chunk_counts(chunks,
                                           ExpectedCounts(tables.num_states, tables.num_symbols));
  std::atomic<std::size_t> next_chunk{0};
  auto worker = [&] {
    Workspace work;
    for (std::size_t c = next_chunk++; c < chunks; c = next_chunk++) {
      const std::size_t end = std::min(used.size(), (c + 1) * kChunkSize);
      for (std::size_t k = c * kChunkSize; k < end; ++k) {
        accumulate_sequence(tables, sequences[used[k]], used[k], work, chunk_counts[c]);
      }
    }
  };
  const int workers = std::max(1, std::min<int>(threads, static_cast<int>(chunks)));
  std::vector<std::thread> pool;
  for (int w = 1; w < workers; ++w) pool.emplace_back(worker);
  worker();
  for (auto& thread : pool) thread.join();
  ExpectedCounts total(tables.num_states, tables.num_symbols);
  for (const auto& counts : chunk_counts) total.add(counts);
  std::sort(total.impossible.begin(), total.impossible.end());
  return total;
}

// Re-estimates one probability row: numerator + pseudocount where the initial parameter is not
// a structural zero, divided by the row total. A row with a zero total is left unchanged.
void reestimate_row(const double* numerator, double denominator, const double* initial,
                    const double* current, int size, double pseudocount, double* out) {
  double total = denominator;
  if (pseudocount > 0.0) {
    for (int k = 0; k < size; ++k) total += initial[k] > 0.0 ? pseudocount : 0.0;
  }
  if (!(total > 0.0)) {
    std::copy(current, current + size, out);
    return;
  }
  for (int k = 0; k < size; ++k) {
    if (initial[k] == 0.0) {
      out[k] = 0.0;
      continue;
    }
    const double extra = pseudocount > 0.0 ? pseudocount : 0.0;
    out[k] = (numerator[k] + extra) / total;
  }
}

Hmm maximization(const Hmm& initial, const Hmm& current, const ExpectedCounts& counts,
                 double pseudocount) {
  const int n = current.num_states();
  const int m = current.num_symbols();
  // Row-major copies, so rows are contiguous.
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  const RowMajor initial_A = initial.A(), initial_B = initial.B();
  const RowMajor current_A = current.A(), current_B = current.B();
  RowMajor A(n, n), B(n, m);
  Eigen::VectorXd pi(n);
  reestimate_row(counts.pi.data(), static_cast<double>(counts.sequences_used), initial.pi().data(),
                 current.pi().data(), n, pseudocount, pi.data());
  for (int i = 0; i < n; ++i) {
    reestimate_row(counts.A_numerator.data() + i * n, counts.A_denominator[i],
                   initial_A.row(i).data(), current_A.row(i).data(), n, pseudocount,
                   A.row(i).data());
    reestimate_row(counts.B_numerator.data() + i * m, counts.B_denominator[i],
                   initial_B.row(i).data(), current_B.row(i).data(), m, pseudocount,
                   B.row(i).data());
  }
  return Hmm(pi, A, B);
}

}  // namespace

BaumWelchResult baum_welch(const Hmm& initial, const std::vector<Sequence>& sequences,
                           const BaumWelchOptions& options) {
  detail::check_sequences(sequences, initial.num_symbols());
  std::vector<std::size_t> used;
  std::vector<std::size_t> skipped;
  for (std::size_t s = 0; s < sequences.size(); ++s) {
    (sequences[s].empty() ? skipped : used).push_back(s);
  }
  BaumWelchResult result{initial, {}, {}, 0, false};
  for (int k = 0;; ++k) {
    if (k == options.max_iterations) {
      // L_n only needs the forward pass.
      double total = 0.0;
      std::vector<Sequence> kept;
      kept.reserve(used.size());
      for (std::size_t s : used) kept.push_back(sequences[s]);
      for (double value : log_likelihoods(result.model, kept)) total += value;
      result.loglik_history.push_back(total);
      break;
    }
    ExpectedCounts counts = expectation(result.model, sequences, used, options.threads);
    if (!counts.impossible.empty()) {
      // Sequences impossible under the current model carry no information: drop them for good.
      skipped.insert(skipped.end(), counts.impossible.begin(), counts.impossible.end());
      std::vector<std::size_t> still_used;
      std::set_difference(used.begin(), used.end(), counts.impossible.begin(),
                          counts.impossible.end(), std::back_inserter(still_used));
      used.swap(still_used);
    }
    if (used.empty()) {
      throw Error("augur.train.301", "<training data>", "",
                  "no usable sequence: all " + std::to_string(sequences.size()) +
                      " are empty or impossible under the initial model");
    }
    result.loglik_history.push_back(counts.log_likelihood);
    if (options.on_iteration) options.on_iteration(k, counts.log_likelihood);
    if (k > 0 && options.tolerance > 0.0) {
      const double previous = result.loglik_history[k - 1];
      const double improvement = (counts.log_likelihood - previous) / std::abs(previous);
      if (improvement < options.tolerance) {
        result.converged = true;
        break;
      }
    }
    result.model = maximization(initial, result.model, counts, options.pseudocount);
    ++result.iterations;
  }
  std::sort(skipped.begin(), skipped.end());
  result.skipped_sequences = skipped;
  return result;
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

}  // namespace augur
