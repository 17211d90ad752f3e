// forward_step.hpp (private): the one scaled forward step shared by online and batch scoring.
//
// Online filtering, batch scoring of one sequence and batch scoring of sixteen interleaved
// sequences all run exactly the arithmetic below, in the same order, so their results are
// bit-identical (no FMA contraction, no reassociation: the build never uses -ffast-math).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <new>
#include <vector>

#include "augur/core/forward_filter.hpp"
#include "augur/core/hmm.hpp"
#include "symbol_checks.hpp"

namespace augur::detail {

/// Four doubles as one vector (one ymm with AVX2, two xmm otherwise); element-wise IEEE ops only,
/// so each element sees exactly the scalar arithmetic. Loaded and stored unaligned (aligned(8)).
typedef double Block __attribute__((vector_size(4 * sizeof(double)), aligned(8), may_alias));
inline constexpr int kBlock = 4;

/// The widest lane vector that reads ForwardTables::A_broadcast (four doubles: AVX2), and the
/// largest N for which the table is made.
inline constexpr int kBroadcastWidth = 4;
inline constexpr int kMaxBroadcastStates = 16;

/// The block of four doubles at p (p need not be 32-byte aligned).
inline const Block& block_at(const double* p) {
  return *reinterpret_cast<const Block*>(p);
}
inline Block& block_at(double* p) {
  return *reinterpret_cast<Block*>(p);
}

/// Allocates on 64-byte boundaries. Lane storage is laid out in whole vectors from its start,
/// so in a LaneBuffer every vector of every width is aligned to its own size: a build in which
/// the compiler picks aligned moves anyway (GCC 12 does where an alias loses Stored's
/// aligned(8): see posterior_lanes.cpp) still finds its data aligned.
template <class T>
struct VectorAlignedAllocator {
  using value_type = T;
  static constexpr std::align_val_t kAlignment{64};
  VectorAlignedAllocator() = default;
  template <class U>
  VectorAlignedAllocator(const VectorAlignedAllocator<U>&) {}
  T* allocate(std::size_t count) {
    return static_cast<T*>(::operator new(count * sizeof(T), kAlignment));
  }
  void deallocate(T* p, std::size_t) { ::operator delete(p, kAlignment); }
  template <class U>
  bool operator==(const VectorAlignedAllocator<U>&) const {
    return true;
  }
  template <class U>
  bool operator!=(const VectorAlignedAllocator<U>&) const {
    return false;
  }
};
/// The linear steps' range (docs/model-format.md, "Probabilities"). A linear step (forward_first,
/// forward_next) is used only where its result is exact to rounding, as if no value had left the
/// normal range of doubles (DBL_MIN is 2.2e-308). Two conditions make it so:
///
///  (a) the step starts from an α̂ in which every positive α̂(i) >= state_floor[i], so every
///      positive term α̂(i)·a_ij·b_j(o) is at least kPositiveTerm: no term that is positive in exact
///      arithmetic is computed as 0 (a term in the subnormal range rounds by at most 2^-1075,
///      a 32nd of it), so a zero scale or state is a real zero;
///  (b) the step's scale c >= 2·kSafeProduct and every positive α̂'(j) it gives is at least
///      2·kSafeProduct / c (a check on the result), so every positive unnormalised α'(j) =
///      [Σ_i α̂(i) a_ij] b_j(o) is at least kSafeProduct.
///
/// Under (a) and (b), a term that fell into the subnormal range (a transition of 1e-300, say)
/// errs by at most 2^-1075 absolute, and N of them err by N·2^-1075 / kSafeProduct ≈ N·2.5e-44
/// relative to the sum α'(j) they go into: far below the rounding of the step itself (1.1e-16);
/// every other operation is in the normal range. So the results are those of the exact-range
/// (log-space) step to rounding, and every positive α̂ a linear step gives is at least
/// 2·kSafeProduct (c <= 1): what posteriors() needs to bound β̂. The floors are per state (row i of
/// A with the emissions of the states it reaches), so one tiny transition only matters where it
/// carries the probability: the global minima (kSafeProduct / (min a · min b)) made any model with
/// min a · min b below about 1e-277 run every step in log space.
///
/// Every implementation of the step takes the same decision: a step is linear when it starts from
/// a linear step's α̂ (or, in the filter, from a log-space α̂ that meets (a) with margin) and its
/// result passes normalize()'s check of (b), and of (a) for the step after it; the first step when
/// first_step_linear[O_1] (every positive π_j b_j(O_1) at least 4·kSafeProduct, so (b) holds) and
/// its result passes too. The check costs a comparison or two per state, like the global floor's.
inline constexpr double kSafeProduct = 1e-280;
/// 16 · 2^-1074: the smallest a positive term of a linear step may be (the margin covers the
/// rounding of the floors themselves, computed through log and exp).
inline constexpr double kPositiveTerm = 0x1p-1070;

/// The HMM in the layouts the kernels read: A row-major (A[i*N + j] = a_ij) and B transposed so
/// that the emission column of one symbol is contiguous (BT[o*N + j] = b_j(o)); the same in log
/// space for the exact-range steps; and the range limits of the linear steps.
struct ForwardTables {
  explicit ForwardTables(const Hmm& hmm);
  int num_states;
  int num_symbols;
  std::vector<double> pi;
  std::vector<double> A;
  /// N rounded up to a multiple of kBlock: the row stride of A_padded and AT_padded.
  int padded_states;
  /// A with rows padded by zeros to padded_states: A_padded[i*P + j] = a_ij.
  std::vector<double> A_padded;
  /// A transposed, rows padded by zeros: AT_padded[j*P + i] = a_ij.
  std::vector<double> AT_padded;
  /// Each a_ij repeated kBroadcastWidth times, for the lane kernels of N up to
  /// kMaxBroadcastStates (empty for larger N): A_broadcast[(i*N + j) * kBroadcastWidth + k] = a_ij,
  /// so that a kernel multiplies by a_ij from memory without a broadcast instruction. On 64-byte
  /// boundaries.
  std::vector<double, VectorAlignedAllocator<double>> A_broadcast;
  std::vector<double> BT;
  /// BT with columns padded by zeros to padded_states: BT_padded[o*P + j] = b_j(o), so that a
  /// lane kernel loads a column in whole blocks (lane_simd::transposed_rows).
  std::vector<double> BT_padded;
  std::vector<double> log_pi;
  std::vector<double> log_A;
  std::vector<double> log_BT;
  /// Condition (a) above: state_floor[i] = kPositiveTerm / min over j with a_ij > 0 of
  /// (a_ij · min positive b_j(o)). Above 1 (never met) where a transition is so small that
  /// α̂(i)·a_ij·b_j(o) may round to 0 whatever α̂(i).
  std::vector<double> state_floor;
  std::vector<double> log_state_floor;
  /// Whether some state_floor[i] exceeds kSafeProduct. Where none does (almost every model),
  /// (b)'s bound 2·kSafeProduct / c >= kSafeProduct·(2 − ε) is the larger for every state, and the
  /// check is that of the smallest positive α̂(j) alone: the same decision, one comparison fewer.
  bool floors_apply;
  /// Whether the first step on symbol o may be linear: every positive π_j b_j(o) >= 4·kSafeProduct.
  std::vector<char> first_step_linear;
  const double* emission(int symbol) const { return BT.data() + symbol * num_states; }
  const double* padded_emission(int symbol) const {
    return BT_padded.data() + symbol * padded_states;
  }
  const double* log_emission(int symbol) const { return log_BT.data() + symbol * num_states; }
};

/// log Σ_j exp(x_j), exact in range (the largest term factored out); -inf when all are -inf.
inline double log_sum_exp(const double* x, int n) {
  double largest = -std::numeric_limits<double>::infinity();
  for (int j = 0; j < n; ++j) largest = std::max(largest, x[j]);
  if (largest == -std::numeric_limits<double>::infinity()) return largest;
  double sum = 0.0;
  for (int j = 0; j < n; ++j) sum += std::exp(x[j] - largest);
  return largest + std::log(sum);
}

/// Log-space normalisation: subtracts log Σ_j exp(x_j) from every x_j and returns it (-inf, with
/// x left as it is, when every x_j is -inf).
inline double log_normalize(double* log_alpha, int n) {
  const double log_scale = log_sum_exp(log_alpha, n);
  if (log_scale == -std::numeric_limits<double>::infinity()) return log_scale;
  for (int j = 0; j < n; ++j) log_alpha[j] -= log_scale;
  return log_scale;
}

/// log α_1(j) = log π_j + log b_j(O_1), normalised; returns log c_1. Exact whatever the range.
inline double log_forward_first(const ForwardTables& tables, int symbol, double* log_alpha_out) {
  const int n = tables.num_states;
  const double* log_b = tables.log_emission(symbol);
  for (int j = 0; j < n; ++j) log_alpha_out[j] = tables.log_pi[j] + log_b[j];
  return log_normalize(log_alpha_out, n);
}

/// log α_{t+1}(j) = log Σ_i exp(log α̂_t(i) + log a_ij) + log b_j(O_{t+1}), normalised; returns
/// log c_{t+1}. `terms` is scratch of N doubles.
inline double log_forward_next(const ForwardTables& tables, const double* log_alpha, int symbol,
                               double* log_alpha_out, double* terms) {
  const int n = tables.num_states;
  const double* log_b = tables.log_emission(symbol);
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) terms[i] = log_alpha[i] + tables.log_A[i * n + j];
    log_alpha_out[j] = log_sum_exp(terms, n) + log_b[j];
  }
  return log_normalize(log_alpha_out, n);
}

/// Divides α by its sum c (Rabiner eq. 91) and returns c; leaves an all-zero α as it is.
/// The sum runs over j in ascending order (the density step's, which its lanes and exported
/// plugins reproduce bit for bit). Sets `smallest` to the smallest positive normalised α(j)
/// (+inf when none), for the density step's range check of the next step.
inline double normalize(double* alpha, int n, double& smallest) {
  double scale = 0.0;
  for (int j = 0; j < n; ++j) scale += alpha[j];
  smallest = std::numeric_limits<double>::infinity();
  if (scale > 0.0) {
    const double inverse = 1.0 / scale;
    for (int j = 0; j < n; ++j) {
      alpha[j] *= inverse;
      const double positive = alpha[j] > 0.0 ? alpha[j] : std::numeric_limits<double>::infinity();
      smallest = positive < smallest ? positive : smallest;
    }
  }
  return scale;
}

/// Divides α by its sum c (Rabiner eq. 91) and returns c; leaves an all-zero α as it is.
/// The sum runs over j in ascending order: the order of the lane kernel and of exported
/// plugins (plugins/export), which reproduce these results bit for bit. Sets `in_range` to
/// whether the result passes the linear range's check, condition (b) with (a) for the next step:
/// c == 0 (a real zero, given (a)), or c >= 2·kSafeProduct and every positive α̂(j) at least
/// max(floor[j], 2·kSafeProduct / c) (2·kSafeProduct / c alone unless floors_apply). α is left
/// unnormalised when c is in (0, 2·kSafeProduct).
inline double normalize(double* alpha, int n, const double* floor, bool floors_apply,
                        bool& in_range) {
  double scale = 0.0;
  for (int j = 0; j < n; ++j) scale += alpha[j];
  if (!(scale >= 2.0 * kSafeProduct)) {
    in_range = scale == 0.0;
    return scale;
  }
  const double inverse = 1.0 / scale;
  const double least = 2.0 * kSafeProduct * inverse;
  if (floors_apply) {
    bool below = false;
    for (int j = 0; j < n; ++j) {
      alpha[j] *= inverse;
      const double bound = floor[j] > least ? floor[j] : least;
      below = below | (alpha[j] > 0.0 && alpha[j] < bound);
    }
    in_range = !below;
    return scale;
  }
  double smallest = std::numeric_limits<double>::infinity();
  for (int j = 0; j < n; ++j) {
    alpha[j] *= inverse;
    const double positive = alpha[j] > 0.0 ? alpha[j] : std::numeric_limits<double>::infinity();
    smallest = positive < smallest ? positive : smallest;
  }
  in_range = smallest >= least;
  return scale;
}

/// α_1(j) = π_j b_j(O_1) (Rabiner eq. 19), normalised in place; returns the scale c_1 = Σ_j α_1(j)
/// and sets `in_range` as normalize() does (call only where first_step_linear[symbol]).
/// When c_1 == 0 the output is left all zero.
inline double forward_first(const ForwardTables& tables, int symbol, double* alpha_out,
                            bool& in_range) {
  const int n = tables.num_states;
  const double* b = tables.emission(symbol);
  for (int j = 0; j < n; ++j) alpha_out[j] = tables.pi[j] * b[j];
  return normalize(alpha_out, n, tables.state_floor.data(), tables.floors_apply, in_range);
}

/// α_{t+1}(j) = [Σ_i α̂_t(i) a_ij] b_j(O_{t+1}) (Rabiner eq. 20), normalised; returns the scale
/// and sets `in_range` as normalize() does. Every sum runs over i in ascending order from 0.0
/// (the order of the lane kernel and of exported plugins), for four j at a time held in one
/// register block.
inline double forward_next(const ForwardTables& tables, const double* alpha, int symbol,
                           double* alpha_out, bool& in_range) {
  const int n = tables.num_states;
  const int stride = tables.padded_states;
  const double* a = tables.A_padded.data();
  const double* b = tables.emission(symbol);
  for (int block = 0; block < n; block += kBlock) {
    Block sum = {0.0, 0.0, 0.0, 0.0};
    for (int i = 0; i < n; ++i) sum += alpha[i] * block_at(a + i * stride + block);
    for (int k = 0; k < kBlock && block + k < n; ++k) alpha_out[block + k] = sum[k] * b[block + k];
  }
  return normalize(alpha_out, n, tables.state_floor.data(), tables.floors_apply, in_range);
}

/// forward_next for N = kStates (up to kMaxBroadcastStates), bit for bit: the same sums over i in
/// ascending order from 0.0 (0.0 + x is x for x >= +0, so the first term starts each), four j
/// per block, the same products by b_j and by the inverse, the scale over j ascending and the
/// same range check (the smallest positive α̂(j) is a minimum, whatever order it is taken in), with
/// every value in registers instead of the output array between the passes. The online step's
/// chain from one α̂ to the next is all latency (two serial sums of N, a division): what is
/// saved is the stores and reloads between them. Writes alpha_out[0..N) only.
template <int kStates>
__attribute__((always_inline)) inline double forward_next_fixed(const ForwardTables& tables,
                                                                const double* alpha, int symbol,
                                                                double* alpha_out, bool& in_range) {
  typedef double Doubles __attribute__((vector_size(kBlock * sizeof(double))));
  constexpr int kBlocks = (kStates + kBlock - 1) / kBlock;
  constexpr int kPadded = kBlocks * kBlock;  // ForwardTables::padded_states
  const double* a = tables.A_padded.data();
  const double* b = tables.BT_padded.data() + symbol * kPadded;
  Doubles value[kBlocks];
  for (int block = 0; block < kBlocks; ++block) {
    Doubles sum = alpha[0] * Doubles(block_at(a + block * kBlock));
    for (int i = 1; i < kStates; ++i)
      sum += alpha[i] * Doubles(block_at(a + i * kPadded + block * kBlock));
    value[block] = sum * Doubles(block_at(b + block * kBlock));
  }
  double scale = value[0][0];
  for (int j = 1; j < kStates; ++j) scale += value[j / kBlock][j % kBlock];
  if (!(scale >= 2.0 * kSafeProduct)) {
    in_range = scale == 0.0;
    return scale;
  }
  const double inverse = 1.0 / scale;
  const double least = 2.0 * kSafeProduct * inverse;
  const Doubles zero = {};
  const Doubles infinity = zero + std::numeric_limits<double>::infinity();
  Doubles normalized[kBlocks];
  for (int block = 0; block < kBlocks; ++block) normalized[block] = value[block] * inverse;
  for (int j = 0; j < kStates; ++j) alpha_out[j] = normalized[j / kBlock][j % kBlock];
  if (tables.floors_apply) {
    bool below = false;
    for (int j = 0; j < kStates; ++j) {
      const double floor = tables.state_floor[j];
      const double bound = floor > least ? floor : least;
      below = below | (alpha_out[j] > 0.0 && alpha_out[j] < bound);
    }
    in_range = !below;
    return scale;
  }
  // The padding lanes are 0 (b is padded by zeros), so they count as +inf, as no state does.
  Doubles smallest = infinity;
  for (int block = 0; block < kBlocks; ++block) {
    const Doubles positive = normalized[block] > zero ? normalized[block] : infinity;
    smallest = positive < smallest ? positive : smallest;
  }
  double least_positive = smallest[0];
  for (int k = 1; k < kBlock; ++k) least_positive = std::min(least_positive, smallest[k]);
  in_range = least_positive >= least;
  return scale;
}

}  // namespace augur::detail
