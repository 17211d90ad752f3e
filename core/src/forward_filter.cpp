// forward_filter.cpp: the online scaled forward filter, with log-space steps where the range needs
// them.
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
  length_ = 0;
  impossible_ = false;
  log_steps_ = false;
  log_space_steps_ = 0;
  log_scale_ = detail::ScaleAccumulator();
}

// Cloned for AVX2 where the CPU has it (FMA stays off, so every clone gives the same bits).
AUGUR_AVX2_CLONES void ForwardFilter::add(int symbol) {
  if (symbol < 0 || symbol >= tables_->num_symbols)
    detail::check_symbol(symbol, tables_->num_symbols);  // throws std::out_of_range
  ++length_;
  if (impossible_) return;
  const int n = tables_->num_states;
  if (!log_steps_) {
    // The linear step, kept when its result is in the linear range (forward_step.hpp).
    bool in_range = false;
    double scale = 0.0;
    if (length_ > 1) {
      scale = linear_step_(*tables_, alpha_.data(), symbol, scratch_.data(), in_range);
    } else if (tables_->first_step_linear[symbol]) {
      scale = detail::forward_first(*tables_, symbol, scratch_.data(), in_range);
    }
    if (in_range) {
      alpha_.swap(scratch_);
      if (!(scale > 0.0)) {  // in the linear range a zero scale is a real zero
        impossible_ = true;
        alpha_.setZero();
        return;
      }
      log_scale_.add(scale);
      return;
    }
    // Not in range: this step runs in log space, from α̂_{t-1} (normal numbers, so their logs are
    // exact to rounding: it came from a step in range, from exp of a log-space α̂ clearly in
    // range, or is π). Most filters never get here, so the log-space buffers are made now.
    if (log_alpha_.size() != n) {
      log_alpha_.resize(n);
      log_terms_.resize(n);
    }
    if (length_ > 1) {
      for (int i = 0; i < n; ++i) {
        log_alpha_(i) =
            alpha_(i) > 0.0 ? std::log(alpha_(i)) : -std::numeric_limits<double>::infinity();
      }
    }
    log_steps_ = true;
  }
  ++log_space_steps_;
  const double log_scale = length_ == 1
                               ? detail::log_forward_first(*tables_, symbol, scratch_.data())
                               : detail::log_forward_next(*tables_, log_alpha_.data(), symbol,
                                                          scratch_.data(), log_terms_.data());
  if (log_scale == -std::numeric_limits<double>::infinity()) {
    impossible_ = true;
    alpha_.setZero();
    return;
  }
  log_alpha_.swap(scratch_);
  log_scale_.add_log(log_scale);
  // Back to linear steps once α̂ meets the state floors (condition (a)) and every positive α̂(i)
  // is clearly above the linear range's bound, both with a margin of e (the next step's check
  // still decides; the margin only keeps the filter from trying every step).
  constexpr double kReturnMargin = 1.0;
  const double log_least = std::log(2.0 * detail::kSafeProduct) + kReturnMargin;
  bool linear_next = true;
  for (int i = 0; i < n; ++i) {
    alpha_(i) = std::exp(log_alpha_(i));
    if (log_alpha_(i) > -std::numeric_limits<double>::infinity() &&
        (log_alpha_(i) < log_least ||
         log_alpha_(i) < tables_->log_state_floor[i] + kReturnMargin)) {
      linear_next = false;
    }
  }
  if (linear_next) log_steps_ = false;
}

// Defined after add(): clang refuses a call before a target_clones definition.
double ForwardFilter::observe(int symbol) {
  add(symbol);
  return log_likelihood();
}

double ForwardFilter::log_likelihood() const {
  if (impossible_) return -std::numeric_limits<double>::infinity();
  return length_ == 0 ? 0.0 : log_scale_.total();
}

double ForwardFilter::next_state_probability(int j) const {
  const int n = tables_->num_states;
  if (length_ == 0) return alpha_(j);  // α̂_0 = π
  double sum = 0.0;
  for (int i = 0; i < n; ++i) sum += alpha_(i) * tables_->A[i * n + j];
  return sum;
}

Eigen::VectorXd ForwardFilter::predict_next_symbol() const {
  Eigen::VectorXd next_symbol(tables_->num_symbols);
  predict_next_symbol(next_symbol.data());
  return next_symbol;
}

void ForwardFilter::predict_next_symbol(double* next_symbol) const {
  const int n = tables_->num_states;
  const int m = tables_->num_symbols;
  std::fill(next_symbol, next_symbol + m, 0.0);
  if (impossible_) return;
  // P(O_{t+1} = o) = Σ_j P(q_{t+1} = j) b_j(o), each sum taken in order of j (as predict_symbol
  // does), so that every P(q_{t+1} = j) is formed once.
  for (int j = 0; j < n; ++j) {
    const double next_state = next_state_probability(j);
    for (int o = 0; o < m; ++o) next_symbol[o] += next_state * tables_->emission(o)[j];
  }
}

double ForwardFilter::predict_symbol(int symbol) const {
  if (symbol < 0 || symbol >= tables_->num_symbols)
    detail::check_symbol(symbol, tables_->num_symbols);  // throws std::out_of_range
  if (impossible_) return 0.0;
  const double* b = tables_->emission(symbol);
  double sum = 0.0;
  for (int j = 0; j < tables_->num_states; ++j) sum += next_state_probability(j) * b[j];
  return sum;
}

}  // namespace augur
