// lane_simd.hpp (private): what the discrete lane kernels share (forward_lanes.cpp for batch
// scoring, posterior_lanes.cpp for Baum-Welch's E-step): SIMD vectors of one instruction set's
// width, and the scaled forward step of 16 sequences at once, state-major (state j's 16 lanes
// side by side), with ScaleAccumulator's bookkeeping per lane.
//
// Include only from a file built with -ffp-contract=off (as core is, core/CMakeLists.txt): per
// lane, the step performs exactly the operations of forward_first / forward_next and
// ScaleAccumulator, in the same order. Every helper is always_inline with vectors passed by
// reference: a vector passed or returned by value across a real call changes ABI with the target
// (-Wpsabi).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <new>
#include <vector>

#include "augur/core/forward_filter.hpp"
#include "forward_step.hpp"

namespace augur::detail::lane_simd {

/// Sequences run together by one lane kernel.
inline constexpr int kLanes = 16;

/// kWidth doubles in one register of the instruction set a kernel is built for (GCC/Clang
/// vector extension), the masks its comparisons give, and the same doubles in memory of any
/// 8-byte alignment (may_alias: they live in arrays of double). Element-wise arithmetic only, so
/// each lane sees scalar IEEE operations whatever the width. A width the target has no register
/// for is lowered through memory (the 8-wide vectors of the AVX2 build were, once), hence one
/// width per build.
template <int kWidth>
struct Simd;
template <>
struct Simd<2> {
  typedef double Doubles __attribute__((vector_size(2 * sizeof(double))));
  typedef std::int64_t Mask __attribute__((vector_size(2 * sizeof(std::int64_t))));
  typedef double Stored __attribute__((vector_size(2 * sizeof(double)), aligned(8), may_alias));
};
template <>
struct Simd<4> {
  typedef double Doubles __attribute__((vector_size(4 * sizeof(double))));
  typedef std::int64_t Mask __attribute__((vector_size(4 * sizeof(std::int64_t))));
  typedef double Stored __attribute__((vector_size(4 * sizeof(double)), aligned(8), may_alias));
};
template <>
struct Simd<8> {
  typedef double Doubles __attribute__((vector_size(8 * sizeof(double))));
  typedef std::int64_t Mask __attribute__((vector_size(8 * sizeof(std::int64_t))));
  typedef double Stored __attribute__((vector_size(8 * sizeof(double)), aligned(8), may_alias));
};

/// Lane storage on 64-byte boundaries (forward_step.hpp).
using detail::VectorAlignedAllocator;
using LaneBuffer = std::vector<double, VectorAlignedAllocator<double>>;

template <int kWidth>
__attribute__((always_inline)) inline typename Simd<kWidth>::Stored& in_memory(double* p) {
  return *reinterpret_cast<typename Simd<kWidth>::Stored*>(p);
}
template <int kWidth>
__attribute__((always_inline)) inline const typename Simd<kWidth>::Stored& in_memory(
    const double* p) {
  return *reinterpret_cast<const typename Simd<kWidth>::Stored*>(p);
}
template <int kWidth>
__attribute__((always_inline)) inline bool any(const typename Simd<kWidth>::Mask& mask) {
  std::int64_t bits = 0;
  for (int w = 0; w < kWidth; ++w) bits |= mask[w];
  return bits != 0;
}

/// out = {columns[0][j], ..., columns[kWidth-1][j]}: state j's emission in kWidth lanes.
/// (GCC 12 warns that `out` "may be used uninitialized" when this is inlined into an array
/// element: a false positive, since the assignment writes every element. Clang has no such
/// warning, and -Werror rejects an unknown one: the pragma is GCC's only.)
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
template <int kWidth>
__attribute__((always_inline)) inline void gather(const double* const* columns, int j,
                                                  typename Simd<kWidth>::Doubles& out) {
  if constexpr (kWidth == 2) {
    out = typename Simd<2>::Doubles{columns[0][j], columns[1][j]};
  } else if constexpr (kWidth == 4) {
    out = typename Simd<4>::Doubles{columns[0][j], columns[1][j], columns[2][j], columns[3][j]};
  } else {
    out = typename Simd<8>::Doubles{columns[0][j], columns[1][j], columns[2][j], columns[3][j],
                                    columns[4][j], columns[5][j], columns[6][j], columns[7][j]};
  }
}
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

/// Whether transposed_rows() has a transpose at width kWidth (the AVX-512 build gathers).
template <int kWidth>
inline constexpr bool kHasTranspose = kWidth == 2 || kWidth == 4;

/// out[s][r] = in[r][s]: a kWidth × kWidth transpose of values already in registers (two
/// shuffles per vector).
template <int kWidth>
__attribute__((always_inline)) inline void transposed(
    const typename Simd<kWidth>::Doubles (&in)[kWidth],
    typename Simd<kWidth>::Doubles (&out)[kWidth]) {
  using Doubles = typename Simd<kWidth>::Doubles;
  static_assert(kHasTranspose<kWidth>, "a transpose of this width");
  if constexpr (kWidth == 2) {
    out[0] = __builtin_shufflevector(in[0], in[1], 0, 2);
    out[1] = __builtin_shufflevector(in[0], in[1], 1, 3);
  } else {
    const Doubles even01 = __builtin_shufflevector(in[0], in[1], 0, 4, 2, 6);
    const Doubles odd01 = __builtin_shufflevector(in[0], in[1], 1, 5, 3, 7);
    const Doubles even23 = __builtin_shufflevector(in[2], in[3], 0, 4, 2, 6);
    const Doubles odd23 = __builtin_shufflevector(in[2], in[3], 1, 5, 3, 7);
    out[0] = __builtin_shufflevector(even01, even23, 0, 1, 4, 5);
    out[1] = __builtin_shufflevector(odd01, odd23, 0, 1, 4, 5);
    out[2] = __builtin_shufflevector(even01, even23, 2, 3, 6, 7);
    out[3] = __builtin_shufflevector(odd01, odd23, 2, 3, 6, 7);
  }
}

/// out[s] = {rows[0][j0 + s], ..., rows[kWidth-1][j0 + s]} for s in [0, kWidth): a kWidth × kWidth
/// transpose of whole blocks (two shuffles per vector, not kWidth scalar loads). With the lanes'
/// emission columns as rows (ForwardTables::padded_emission), states j0.. of kWidth lanes,
/// state-major; with kWidth states' rows of state-major lane storage, kWidth states of each lane.
/// Every row must hold at least j0 + kWidth doubles.
template <int kWidth>
__attribute__((always_inline)) inline void transposed_rows(
    const double* const* rows, int j0, typename Simd<kWidth>::Doubles (&out)[kWidth]) {
  using Doubles = typename Simd<kWidth>::Doubles;
  static_assert(kHasTranspose<kWidth>, "a transpose of this width");
  Doubles loaded[kWidth];
  for (int r = 0; r < kWidth; ++r) loaded[r] = in_memory<kWidth>(rows[r] + j0);
  transposed<kWidth>(loaded, out);
}

/// sum[s] = Σ_i in(i) · matrix[(j0 + s) * stride + i] for kStates consecutive outputs j0.., all
/// lanes, the sum over i ascending from 0.0. `in` is state-major (kLanes doubles per state).
/// With AT_padded this is eq. 20's bracket Σ_i α̂(i) a_ij; with A_padded, the backward sum
/// Σ_j a_ij w(j). kStates · kLanes / kWidth independent chains are in flight.
template <int kWidth, int kStates>
__attribute__((always_inline)) inline void matrix_sums(
    const double* in, const double* matrix, int stride, int n, int j0,
    typename Simd<kWidth>::Doubles (&sum)[kStates][kLanes / kWidth]) {
  using Doubles = typename Simd<kWidth>::Doubles;
  constexpr int kGroups = kLanes / kWidth;
  for (int s = 0; s < kStates; ++s) {
    for (int g = 0; g < kGroups; ++g) sum[s][g] = Doubles{};
  }
  for (int i = 0; i < n; ++i) {
    const double* from = in + static_cast<std::size_t>(i) * kLanes;
    for (int s = 0; s < kStates; ++s) {
      const double a = matrix[(j0 + s) * stride + i];
      for (int g = 0; g < kGroups; ++g) sum[s][g] += in_memory<kWidth>(from + g * kWidth) * a;
    }
  }
}

/// Eq. 20 for kStates consecutive states j0.. of all lanes: next[j] = [Σ_i α̂(i) a_ij] b_j, the
/// sum over i ascending from 0.0, and scale += next[j] for j ascending. α̂, b and next are
/// state-major; the emission is gathered from each lane's column of B (and kept in `emissions`,
/// state-major, unless it is null).
template <int kWidth, int kStates>
__attribute__((always_inline)) inline void next_states(
    const double* alpha, const double* at, int stride, int n, int j0, const double* const* columns,
    double* next, double* emissions, typename Simd<kWidth>::Doubles (&scale)[kLanes / kWidth]) {
  using Doubles = typename Simd<kWidth>::Doubles;
  constexpr int kGroups = kLanes / kWidth;
  Doubles sum[kStates][kGroups];
  matrix_sums<kWidth, kStates>(alpha, at, stride, n, j0, sum);
  for (int s = 0; s < kStates; ++s) {
    const std::size_t cell = static_cast<std::size_t>(j0 + s) * kLanes;
    for (int g = 0; g < kGroups; ++g) {
      Doubles b;
      gather<kWidth>(columns + g * kWidth, j0 + s, b);
      if (emissions != nullptr) in_memory<kWidth>(emissions + cell + g * kWidth) = b;
      const Doubles value = sum[s][g] * b;
      scale[g] += value;
      in_memory<kWidth>(next + cell + g * kWidth) = value;
    }
  }
}

/// The scaled forward pass of kLanes sequences (lanes[0..used)) at width kWidth: kLanes / kWidth
/// groups of kWidth lanes, every step one pass over the groups, which are independent chains in
/// flight together. Per lane, the operations and their order are those of forward_first /
/// forward_next (the sum over i ascending from 0.0, the scale over j ascending, α̂ multiplied by
/// its inverse) and of ScaleAccumulator, whose logarithms are taken in finish(), in the same
/// order: each log P has the bits of scoring that sequence alone.
template <int kWidth>
struct ForwardLanes {
  using Doubles = typename Simd<kWidth>::Doubles;
  using Mask = typename Simd<kWidth>::Mask;
  static constexpr int kGroups = kLanes / kWidth;
  static_assert(kGroups * kWidth == kLanes, "lanes come in whole registers");

  /// Per lane: its length, as doubles for the vector comparisons with t.
  double length[kLanes];
  std::size_t longest;
  /// Lane l's closed products (at most one per step) at closed[l * longest ..].
  double* closed;
  std::size_t closed_count[kLanes];
  /// ScaleAccumulator per lane: the running product, the scales in it, and the flags of the
  /// scalar loop.
  Doubles product[kGroups], count[kGroups];
  Mask impossible[kGroups], needs_log_space[kGroups];

  /// The lengths of lanes[0..used) (unused lanes have length 0); sets `longest`.
  __attribute__((always_inline)) inline void measure(const SymbolSpan* lanes, int used) {
    longest = 0;
    for (int l = 0; l < kLanes; ++l) {
      length[l] = l < used ? static_cast<double>(lanes[l].length) : 0.0;
      if (l < used) longest = std::max(longest, lanes[l].length);
    }
  }

  /// Starts the pass; closed_storage holds kLanes * longest doubles (call measure() first).
  __attribute__((always_inline)) inline void start(double* closed_storage) {
    closed = closed_storage;
    const Doubles zero = {};
    for (int l = 0; l < kLanes; ++l) closed_count[l] = 0;
    for (int g = 0; g < kGroups; ++g) {
      product[g] = zero + 1.0;
      count[g] = zero;
      impossible[g] = Mask{};
      needs_log_space[g] = Mask{};
    }
  }

  /// Step t: α̂_t into `next` (state-major, N · kLanes doubles) from α̂_{t-1} in `alpha` (unread
  /// at t = 0). A lane past its end (or unused) reads symbol 0, harmlessly. When `inverses` is
  /// not null, it receives each lane's 1 / c_t (1 where c_t = 0); when `emissions` is not null,
  /// b_j(O_t) of each lane, state-major.
  __attribute__((always_inline)) inline void step(const ForwardTables& tables,
                                                  const SymbolSpan* lanes, int used, std::size_t t,
                                                  const double* alpha, double* next,
                                                  double* inverses, double* emissions) {
    const int n = tables.num_states;
    const Doubles zero = {};
    const Doubles one = zero + 1.0;
    const Doubles least_product = zero + 2.0 * kSafeProduct;
    const Doubles infinity = zero + std::numeric_limits<double>::infinity();
    const Doubles flush_below = zero + ScaleAccumulator::kFlushBelow;
    const Doubles log_every = zero + static_cast<double>(ScaleAccumulator::kLogEvery);
    // b_j(O_t) of each lane, transposed to state-major.
    const double* column[kLanes];
    for (int l = 0; l < kLanes; ++l) {
      column[l] = tables.emission(l < used && t < lanes[l].length ? lanes[l].symbols[t] : 0);
    }
    Doubles scale[kGroups];
    for (int g = 0; g < kGroups; ++g) scale[g] = zero;
    if (t == 0) {
      for (int j = 0; j < n; ++j) {  // eq. 19
        const std::size_t cell = static_cast<std::size_t>(j) * kLanes;
        for (int g = 0; g < kGroups; ++g) {
          Doubles b;
          gather<kWidth>(column + g * kWidth, j, b);
          if (emissions != nullptr) in_memory<kWidth>(emissions + cell + g * kWidth) = b;
          const Doubles value = tables.pi[j] * b;
          scale[g] += value;
          in_memory<kWidth>(next + cell + g * kWidth) = value;
        }
      }
    } else {  // two states at a time (twice the chains in flight), then the last if N is odd
      const double* at = tables.AT_padded.data();  // column j of A is contiguous: at[j*P + i]
      const int stride = tables.padded_states;
      int j = 0;
      for (; j + 2 <= n; j += 2) {
        next_states<kWidth, 2>(alpha, at, stride, n, j, column, next, emissions, scale);
      }
      if (j < n) next_states<kWidth, 1>(alpha, at, stride, n, j, column, next, emissions, scale);
    }
    const Doubles step = zero + static_cast<double>(t);
    for (int g = 0; g < kGroups; ++g) {
      const Doubles inverse = scale[g] > zero ? one / scale[g] : one;
      if (inverses != nullptr) in_memory<kWidth>(inverses + g * kWidth) = inverse;
      // normalize()'s range check: every positive α̂_t(j) at least max(state floor, 2K / c).
      // (Without floors_apply, the smallest positive α̂_t(j) against 2K / c: the same decision.)
      const Doubles least = least_product * inverse;
      Mask below = Mask{};
      if (tables.floors_apply) {
        for (int j = 0; j < n; ++j) {
          double* to = next + static_cast<std::size_t>(j) * kLanes + g * kWidth;
          const Doubles value = in_memory<kWidth>(to) * inverse;
          in_memory<kWidth>(to) = value;
          const Doubles floor = zero + tables.state_floor[j];
          const Doubles bound = floor > least ? floor : least;
          below |= (value > zero) & (value < bound);
        }
      } else {
        Doubles smallest = infinity;
        for (int j = 0; j < n; ++j) {
          double* to = next + static_cast<std::size_t>(j) * kLanes + g * kWidth;
          const Doubles value = in_memory<kWidth>(to) * inverse;
          in_memory<kWidth>(to) = value;
          const Doubles positive = value > zero ? value : infinity;
          smallest = positive < smallest ? positive : smallest;
        }
        below = smallest < least;
      }
      const Doubles lane_length = in_memory<kWidth>(length + g * kWidth);
      const Mask live = (step < lane_length) & ~impossible[g];
      const Mask scaled = live & (scale[g] > zero);
      impossible[g] |= live & ~scaled;
      // The step is linear only where its result is in range (as in ForwardFilter::add).
      needs_log_space[g] |= scaled & (below | (scale[g] < least_product));
      // ScaleAccumulator::add: the product is closed first when it is full or would leave the
      // range (rare: every kLogEvery steps, or near the edge of the range).
      const Mask close = scaled & ((count[g] == log_every) | (product[g] < flush_below) |
                                   (scale[g] < flush_below));
      if (any<kWidth>(close)) {
        for (int w = 0; w < kWidth; ++w) {
          const int l = g * kWidth + w;
          if (close[w]) closed[l * longest + closed_count[l]++] = product[g][w];
        }
        product[g] = close ? one : product[g];
        count[g] = close ? zero : count[g];
      }
      product[g] = scaled ? product[g] * scale[g] : product[g];
      count[g] = scaled ? count[g] + 1.0 : count[g];
    }
  }

  /// log P of each lane into results[0..used) (−inf impossible, 0 empty), and whether it left
  /// the linear range (then its results are not to be used).
  __attribute__((always_inline)) inline void finish(const ForwardTables& tables,
                                                    const SymbolSpan* lanes, int used,
                                                    double* results, bool* out_of_range) {
    for (int l = 0; l < used; ++l) {
      const int g = l / kWidth;
      const int w = l % kWidth;
      out_of_range[l] = lanes[l].length > 0 &&
                        (!tables.first_step_linear[lanes[l].symbols[0]] || needs_log_space[g][w]);
      if (lanes[l].length == 0) {
        results[l] = 0.0;
      } else if (impossible[g][w]) {
        results[l] = -std::numeric_limits<double>::infinity();
      } else {  // ScaleAccumulator::total: the closed products' logs summed in order, then the last
        double log_sum = 0.0;
        for (std::size_t c = 0; c < closed_count[l]; ++c) {
          log_sum += std::log(closed[l * longest + c]);
        }
        results[l] = log_sum + std::log(product[g][w]);
      }
    }
  }
};

}  // namespace augur::detail::lane_simd
