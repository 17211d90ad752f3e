// forward_filter.cpp: the online scaled forward filter.
#include "augur/core/forward_filter.hpp"

#include <limits>

#include "forward_step.hpp"

namespace augur {

ForwardFilter::ForwardFilter(const Hmm& hmm)
    : tables_(hmm.tables()), alpha_(hmm.num_states()), scratch_(hmm.num_states()) {
  reset();
}

void ForwardFilter::reset() {
  for (int i = 0; i < tables_->num_states; ++i) alpha_(i) = tables_->pi[i];
  length_ = 0;
  impossible_ = false;
  log_scale_ = detail::ScaleAccumulator();
}

double ForwardFilter::observe(int symbol) {
  detail::check_symbol(symbol, tables_->num_symbols);
  ++length_;
  if (impossible_) return log_likelihood();
  const double scale = length_ == 1
                           ? detail::forward_first(*tables_, symbol, scratch_.data())
                           : detail::forward_next(*tables_, alpha_.data(), symbol, scratch_.data());
  alpha_.swap(scratch_);
  if (scale > 0.0) {
    log_scale_.add(scale);
  } else {
    impossible_ = true;
    alpha_.setZero();
  }
  return log_likelihood();
}

double ForwardFilter::log_likelihood() const {
  if (impossible_) return -std::numeric_limits<double>::infinity();
  return length_ == 0 ? 0.0 : log_scale_.total();
}

Eigen::VectorXd ForwardFilter::predict_next_symbol() const {
  const int n = tables_->num_states;
  const int m = tables_->num_symbols;
  Eigen::VectorXd next_symbol = Eigen::VectorXd::Zero(m);
  if (impossible_) return next_symbol;
  // P(q_{t+1} = j | O_1..t) = Σ_i α̂_t(i) a_ij; before any observation it is π.
  Eigen::VectorXd next_state(n);
  for (int j = 0; j < n; ++j) {
    if (length_ == 0) {
      next_state(j) = alpha_(j);
      continue;
    }
    double sum = 0.0;
    for (int i = 0; i < n; ++i) sum += alpha_(i) * tables_->A[i * n + j];
    next_state(j) = sum;
  }
  for (int o = 0; o < m; ++o) {
    const double* b = tables_->emission(o);
    double sum = 0.0;
    for (int j = 0; j < n; ++j) sum += next_state(j) * b[j];
    next_symbol(o) = sum;
  }
  return next_symbol;
}

}  // namespace augur
