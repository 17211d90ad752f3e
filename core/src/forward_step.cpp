// forward_step.cpp: the kernel tables (ForwardTables) and the floors of the linear range.
#include "forward_step.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace augur::detail {

namespace {
double log_or_minus_infinity(double p) {
  return p > 0.0 ? std::log(p) : -std::numeric_limits<double>::infinity();
}
}  // namespace

ForwardTables::ForwardTables(const Hmm& hmm)
    : num_states(hmm.num_states()),
      num_symbols(hmm.num_symbols()),
      pi(hmm.pi().data(), hmm.pi().data() + hmm.num_states()),
      A(static_cast<std::size_t>(num_states) * num_states),
      padded_states((num_states + kBlock - 1) / kBlock * kBlock),
      A_padded(static_cast<std::size_t>(num_states) * padded_states, 0.0),
      AT_padded(static_cast<std::size_t>(num_states) * padded_states, 0.0),
      BT(static_cast<std::size_t>(num_symbols) * num_states),
      BT_padded(static_cast<std::size_t>(num_symbols) * padded_states, 0.0) {
  for (int i = 0; i < num_states; ++i) {
    for (int j = 0; j < num_states; ++j) {
      A[i * num_states + j] = hmm.A()(i, j);
      A_padded[i * padded_states + j] = hmm.A()(i, j);
      AT_padded[j * padded_states + i] = hmm.A()(i, j);
    }
    for (int o = 0; o < num_symbols; ++o) {
      BT[o * num_states + i] = hmm.B()(i, o);
      BT_padded[o * padded_states + i] = hmm.B()(i, o);
    }
  }
  if (num_states <= kMaxBroadcastStates) {
    A_broadcast.resize(static_cast<std::size_t>(num_states) * num_states * kBroadcastWidth);
    for (std::size_t ij = 0; ij < A.size(); ++ij) {
      for (int k = 0; k < kBroadcastWidth; ++k) A_broadcast[ij * kBroadcastWidth + k] = A[ij];
    }
  }
  auto logs = [](const std::vector<double>& values) {
    std::vector<double> result(values.size());
    for (std::size_t k = 0; k < values.size(); ++k) result[k] = log_or_minus_infinity(values[k]);
    return result;
  };
  log_pi = logs(pi);
  log_A = logs(A);
  log_BT = logs(BT);
  // Computed in log space: the product of two tiny probabilities may itself underflow.
  const double minus_infinity = -std::numeric_limits<double>::infinity();
  std::vector<double> log_smallest_b(num_states, std::numeric_limits<double>::infinity());
  for (int j = 0; j < num_states; ++j) {
    for (int o = 0; o < num_symbols; ++o) {
      const double log_b = log_BT[o * num_states + j];
      if (log_b > minus_infinity) log_smallest_b[j] = std::min(log_smallest_b[j], log_b);
    }
  }
  state_floor.resize(num_states);
  log_state_floor.resize(num_states);
  for (int i = 0; i < num_states; ++i) {
    double log_smallest_term = std::numeric_limits<double>::infinity();
    for (int j = 0; j < num_states; ++j) {
      const double log_a = log_A[i * num_states + j];
      if (log_a > minus_infinity) {
        log_smallest_term = std::min(log_smallest_term, log_a + log_smallest_b[j]);
      }
    }
    log_state_floor[i] = std::log(kPositiveTerm) - log_smallest_term;
    state_floor[i] = std::exp(log_state_floor[i]);
  }
  floors_apply = false;
  for (int i = 0; i < num_states; ++i) floors_apply = floors_apply || state_floor[i] > kSafeProduct;
  first_step_linear.resize(num_symbols);
  const double log_least_first = std::log(4.0 * kSafeProduct);
  for (int o = 0; o < num_symbols; ++o) {
    bool linear = true;
    for (int j = 0; j < num_states; ++j) {
      const double log_term = log_pi[j] + log_BT[o * num_states + j];
      if (log_term > minus_infinity && log_term < log_least_first) linear = false;
    }
    first_step_linear[o] = linear;
  }
}

}  // namespace augur::detail
