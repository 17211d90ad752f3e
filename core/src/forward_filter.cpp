// forward_filter.cpp: the online scaled forward filter, alone or many in a bank, with log-space
// steps where the range needs them.
#include "augur/core/forward_filter.hpp"

#include <algorithm>
#include <array>
#include <limits>
#include <utility>

#include "cpu_clones.hpp"
#include "forward_step.hpp"
#include "lane_builds.hpp"

namespace augur {

namespace {
/// The linear step for N = 1..kMaxBroadcastStates, one template each (forward_next_fixed), and
/// forward_next for larger N: the same bits. Built for AVX2 and the baseline (no FMA either way).
template <int kStates>
__attribute__((target("avx2"))) double fixed_linear_step_avx2(const detail::ForwardTables& tables,
                                                              const double* alpha, int symbol,
                                                              double* alpha_out, bool& in_range) {
  return detail::forward_next_fixed<kStates>(tables, alpha, symbol, alpha_out, in_range);
}
template <int kStates>
double fixed_linear_step_baseline(const detail::ForwardTables& tables, const double* alpha,
                                  int symbol, double* alpha_out, bool& in_range) {
  return detail::forward_next_fixed<kStates>(tables, alpha, symbol, alpha_out, in_range);
}
__attribute__((target("avx2"))) double general_linear_step_avx2(const detail::ForwardTables& tables,
                                                                const double* alpha, int symbol,
                                                                double* alpha_out, bool& in_range) {
  return detail::forward_next(tables, alpha, symbol, alpha_out, in_range);
}
double general_linear_step_baseline(const detail::ForwardTables& tables, const double* alpha,
                                    int symbol, double* alpha_out, bool& in_range) {
  return detail::forward_next(tables, alpha, symbol, alpha_out, in_range);
}

template <int... kStates>
constexpr std::array<detail::LinearStep, sizeof...(kStates)> fixed_avx2_steps(
    std::integer_sequence<int, kStates...>) {
  return {fixed_linear_step_avx2<kStates + 1>...};
}
template <int... kStates>
constexpr std::array<detail::LinearStep, sizeof...(kStates)> fixed_baseline_steps(
    std::integer_sequence<int, kStates...>) {
  return {fixed_linear_step_baseline<kStates + 1>...};
}
constexpr auto kFixedAvx2Steps =
    fixed_avx2_steps(std::make_integer_sequence<int, detail::kMaxBroadcastStates>{});
constexpr auto kFixedBaselineSteps =
    fixed_baseline_steps(std::make_integer_sequence<int, detail::kMaxBroadcastStates>{});

/// The linear step for N states on this CPU, chosen once per filter.
detail::LinearStep linear_step_for(int num_states) {
  static const bool has_avx2 = detail::cpu_runs(detail::LaneBuild::avx2);
  if (num_states <= detail::kMaxBroadcastStates) {
    return has_avx2 ? kFixedAvx2Steps[num_states - 1] : kFixedBaselineSteps[num_states - 1];
  }
  return has_avx2 ? general_linear_step_avx2 : general_linear_step_baseline;
}

/// filter_add's log-space step, apart so that the linear step's path stays short: from the
/// linear α̂ when the step before was linear (its result was out of range), else from log α̂.
/// Returns false (alpha holds the new α̂).
AUGUR_AVX2_CLONES __attribute__((noinline)) bool filter_add_in_log_space(
    const detail::ForwardTables& tables, detail::FilterProgress& progress, double* alpha,
    double* scratch, Eigen::VectorXd& log_alpha, Eigen::VectorXd& log_terms, int symbol) {
  const int n = tables.num_states;
  if (!progress.log_steps) {
    // From α̂_{t-1} (normal numbers, so their logs are exact to rounding: it came from a step in
    // range, from exp of a log-space α̂ clearly in range, or is π). Most filters never get here,
    // so the log-space buffers are made now.
    if (log_alpha.size() != n) {
      log_alpha.resize(n);
      log_terms.resize(n);
    }
    if (progress.length > 1) {
      for (int i = 0; i < n; ++i) {
        log_alpha(i) =
            alpha[i] > 0.0 ? std::log(alpha[i]) : -std::numeric_limits<double>::infinity();
      }
    }
    progress.log_steps = true;
  }
  ++progress.log_space_steps;
  const double log_scale =
      progress.length == 1
          ? detail::log_forward_first(tables, symbol, scratch)
          : detail::log_forward_next(tables, log_alpha.data(), symbol, scratch, log_terms.data());
  if (log_scale == -std::numeric_limits<double>::infinity()) {
    progress.impossible = true;
    std::fill(alpha, alpha + n, 0.0);
    return false;
  }
  std::copy(scratch, scratch + n, log_alpha.data());
  progress.log_scale.add_log(log_scale);
  // Back to linear steps once α̂ meets the state floors (condition (a)) and every positive α̂(i)
  // is clearly above the linear range's bound, both with a margin of e (the next step's check
  // still decides; the margin only keeps the filter from trying every step).
  constexpr double kReturnMargin = 1.0;
  const double log_least = std::log(2.0 * detail::kSafeProduct) + kReturnMargin;
  bool linear_next = true;
  for (int i = 0; i < n; ++i) {
    alpha[i] = std::exp(log_alpha(i));
    if (log_alpha(i) > -std::numeric_limits<double>::infinity() &&
        (log_alpha(i) < log_least || log_alpha(i) < tables.log_state_floor[i] + kReturnMargin)) {
      linear_next = false;
    }
  }
  if (linear_next) progress.log_steps = false;
  return false;
}

/// One observation of one online filter (ForwardFilter::add, and each slot of a
/// ForwardFilterBank): the linear step where its result is in range, else a log-space step.
/// Returns true when the new α̂ is in `scratch` (the caller swaps or copies it into `alpha`),
/// false when `alpha` holds it already. Inlined into its callers, which are cloned for AVX2 where
/// the CPU has it (FMA stays off, so every clone gives the same bits).
__attribute__((always_inline)) inline bool filter_add(const detail::ForwardTables& tables,
                                                      detail::LinearStep linear_step,
                                                      detail::FilterProgress& progress,
                                                      double* alpha, double* scratch,
                                                      Eigen::VectorXd& log_alpha,
                                                      Eigen::VectorXd& log_terms, int symbol) {
  if (symbol < 0 || symbol >= tables.num_symbols)
    detail::check_symbol(symbol, tables.num_symbols);  // throws std::out_of_range
  ++progress.length;
  if (progress.impossible) return false;
  if (!progress.log_steps) {
    // The linear step, kept when its result is in the linear range (forward_step.hpp).
    bool in_range = false;
    double scale = 0.0;
    if (progress.length > 1) {
      scale = linear_step(tables, alpha, symbol, scratch, in_range);
    } else if (tables.first_step_linear[symbol]) {
      scale = detail::forward_first(tables, symbol, scratch, in_range);
    }
    if (in_range) {
      if (!(scale > 0.0)) {  // in the linear range a zero scale is a real zero
        progress.impossible = true;
        std::fill(alpha, alpha + tables.num_states, 0.0);
        return false;
      }
      progress.log_scale.add(scale);
      return true;
    }
  }
  // Not in range, or already stepping in log space.
  return filter_add_in_log_space(tables, progress, alpha, scratch, log_alpha, log_terms, symbol);
}

double filter_log_likelihood(const detail::FilterProgress& progress) {
  if (progress.impossible) return -std::numeric_limits<double>::infinity();
  return progress.length == 0 ? 0.0 : progress.log_scale.total();
}

/// P(q_{t+1} = j | O_1..t) = Σ_i α̂_t(i) a_ij (π before any observation), summed in order of i.
double next_state_probability(const detail::ForwardTables& tables,
                              const detail::FilterProgress& progress, const double* alpha, int j) {
  const int n = tables.num_states;
  if (progress.length == 0) return alpha[j];  // α̂_0 = π
  double sum = 0.0;
  for (int i = 0; i < n; ++i) sum += alpha[i] * tables.A[i * n + j];
  return sum;
}

void predict_next_symbol_of(const detail::ForwardTables& tables,
                            const detail::FilterProgress& progress, const double* alpha,
                            double* next_symbol) {
  const int n = tables.num_states;
  const int m = tables.num_symbols;
  std::fill(next_symbol, next_symbol + m, 0.0);
  if (progress.impossible) return;
  // P(O_{t+1} = o) = Σ_j P(q_{t+1} = j) b_j(o), each sum taken in order of j (as predict_symbol
  // does), so that every P(q_{t+1} = j) is formed once.
  for (int j = 0; j < n; ++j) {
    const double next_state = next_state_probability(tables, progress, alpha, j);
    for (int o = 0; o < m; ++o) next_symbol[o] += next_state * tables.emission(o)[j];
  }
}

double predict_symbol_of(const detail::ForwardTables& tables,
                         const detail::FilterProgress& progress, const double* alpha, int symbol) {
  if (symbol < 0 || symbol >= tables.num_symbols)
    detail::check_symbol(symbol, tables.num_symbols);  // throws std::out_of_range
  if (progress.impossible) return 0.0;
  const double* b = tables.emission(symbol);
  double sum = 0.0;
  for (int j = 0; j < tables.num_states; ++j)
    sum += next_state_probability(tables, progress, alpha, j) * b[j];
  return sum;
}
}  // namespace

ForwardFilter::ForwardFilter(const Hmm& hmm)
    : tables_(hmm.tables()),
      linear_step_(linear_step_for(hmm.num_states())),
      alpha_(hmm.num_states()),
      scratch_(hmm.num_states()) {
  reset();
}

void ForwardFilter::reset() {
  for (int i = 0; i < tables_->num_states; ++i) alpha_(i) = tables_->pi[i];
  progress_ = detail::FilterProgress();
}

AUGUR_AVX2_CLONES void ForwardFilter::add(int symbol) {
  if (filter_add(*tables_, linear_step_, progress_, alpha_.data(), scratch_.data(), log_alpha_,
                 log_terms_, symbol)) {
    alpha_.swap(scratch_);
  }
}

double ForwardFilter::observe(int symbol) {
  add(symbol);
  return log_likelihood();
}

double ForwardFilter::log_likelihood() const {
  return filter_log_likelihood(progress_);
}

Eigen::VectorXd ForwardFilter::predict_next_symbol() const {
  Eigen::VectorXd next_symbol(tables_->num_symbols);
  predict_next_symbol(next_symbol.data());
  return next_symbol;
}

void ForwardFilter::predict_next_symbol(double* next_symbol) const {
  predict_next_symbol_of(*tables_, progress_, alpha_.data(), next_symbol);
}

double ForwardFilter::predict_symbol(int symbol) const {
  return predict_symbol_of(*tables_, progress_, alpha_.data(), symbol);
}

ForwardFilterBank::ForwardFilterBank(const Hmm& hmm)
    : tables_(hmm.tables()),
      linear_step_(linear_step_for(hmm.num_states())),
      num_states_(static_cast<std::size_t>(hmm.num_states())),
      scratch_(hmm.num_states()) {}

std::size_t ForwardFilterBank::open() {
  std::size_t slot = 0;
  if (!closed_.empty()) {
    slot = closed_.back();
    closed_.pop_back();
  } else {
    slot = progress_.size();
    alpha_.resize(alpha_.size() + num_states_);
    progress_.emplace_back();
    open_.push_back(0);
    log_alpha_.emplace_back();
  }
  std::copy(tables_->pi.begin(), tables_->pi.end(), alpha_of(slot));
  progress_[slot] = detail::FilterProgress();
  open_[slot] = 1;
  ++num_open_;
  return slot;
}

void ForwardFilterBank::close(std::size_t slot) {
  if (slot >= open_.size() || open_[slot] == 0) return;
  open_[slot] = 0;
  closed_.push_back(slot);
  --num_open_;
}

AUGUR_AVX2_CLONES void ForwardFilterBank::add(std::size_t slot, int symbol) {
  double* alpha = alpha_of(slot);
  if (filter_add(*tables_, linear_step_, progress_[slot], alpha, scratch_.data(), log_alpha_[slot],
                 log_terms_, symbol)) {
    std::copy(scratch_.data(), scratch_.data() + num_states_, alpha);
  }
}

void ForwardFilterBank::add_to_all(int symbol) {
  if (symbol < 0 || symbol >= tables_->num_symbols)
    detail::check_symbol(symbol, tables_->num_symbols);  // throws std::out_of_range
  for (std::size_t slot = 0; slot < open_.size(); ++slot) {
    if (open_[slot] != 0) add(slot, symbol);
  }
}

double ForwardFilterBank::log_likelihood(std::size_t slot) const {
  return filter_log_likelihood(progress_[slot]);
}

double ForwardFilterBank::predict_symbol(std::size_t slot, int symbol) const {
  return predict_symbol_of(*tables_, progress_[slot], state_probabilities(slot), symbol);
}

void ForwardFilterBank::predict_next_symbol(std::size_t slot, double* next_symbol) const {
  predict_next_symbol_of(*tables_, progress_[slot], state_probabilities(slot), next_symbol);
}

}  // namespace augur
