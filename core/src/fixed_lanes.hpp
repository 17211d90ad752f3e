// fixed_lanes.hpp (private): the discrete forward lane kernel for one N known at compile time
// (forward_lanes.cpp for batch scoring; posterior_lanes.cpp for Baum-Welch's forward pass, which
// also keeps α̂_t, the emissions and 1 / c_t of every step). Include only from a file built with
// -ffp-contract=off, as lane_simd.hpp.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

#include "lane_simd.hpp"

namespace augur::detail::lane_simd {

/// The largest N with a kernel of its own (run_fixed_lanes); larger models run run_lanes.
inline constexpr int kMaxFixedStates = kMaxBroadcastStates;

/// The symbol a lane with no symbols reads (an empty or unused lane: harmless, never counted).
inline constexpr int kNoSymbols[1] = {0};

/// ScaleAccumulator's logarithms for every lane, taken out of the step: a lane's closed products
/// wait here (kClosedCapacity of them, one per kLogEvery steps as a rule) and their logarithms are
/// added to its log sum when the buffer is full and at the end, in the order the products closed:
/// log_sum += log(product) in the same order as ScaleAccumulator::add, so the same bits.
struct LaneLogs {
  static constexpr int kClosedCapacity = 8;
  double closed[kLanes][kClosedCapacity];
  int closed_count[kLanes];
  double log_sum[kLanes];

  void start() {
    for (int l = 0; l < kLanes; ++l) {
      closed_count[l] = 0;
      log_sum[l] = 0.0;
    }
  }
  /// Lane l closed `product` (ScaleAccumulator::add, when the product is full or near the edge).
  void close(int l, double product) {
    if (closed_count[l] == kClosedCapacity) take_logs(l);
    closed[l][closed_count[l]++] = product;
  }
  /// ScaleAccumulator::total of lane l, whose open product is `product`.
  double total(int l, double product) {
    take_logs(l);
    return log_sum[l] + std::log(product);
  }
  __attribute__((noinline, cold)) void take_logs(int l) {
    for (int c = 0; c < closed_count[l]; ++c) log_sum[l] += std::log(closed[l][c]);
    closed_count[l] = 0;
  }
};

/// Where run_fixed_lanes also writes what Baum-Welch's backward pass reads (posterior_lanes.cpp),
/// in slabs of `slab` doubles (P · kLanes, state-major) per step: α̂_t at alpha[t * slab] (0 past a
/// lane's end), b_j(O_t) at emissions[(t - 1) * slab] for t >= 1, and 1 / c_t at
/// inverses[t * kLanes] (1 past a lane's end, or where c_t = 0): what ForwardLanes::step and the
/// lane E-step's masking wrote, bit for bit, for every lane up to its end.
struct ForwardRecord {
  double* alpha;
  double* emissions;
  double* inverses;
  std::size_t slab;
};

/// The kernel at width kWidth for N = kStates: the arithmetic of run_lanes (per lane that of
/// forward_first / forward_next and ScaleAccumulator, in the same order), with α̂ and the
/// bookkeeping in local vectors (the compiler sees that nothing else writes them), each group's
/// emissions taken by one transpose of the lanes' padded columns, and the sums of kChunk states
/// in registers. The kLanes / kWidth groups are independent chains: the processor overlaps one
/// group's normalisation (a serial sum and a division) with the next group's products.
template <int kWidth, int kStates>
__attribute__((always_inline)) inline void run_fixed_lanes(const ForwardTables& tables,
                                                           const SymbolSpan* lanes, int used,
                                                           double* results, bool* out_of_range,
                                                           const ForwardRecord* record) {
  using Doubles = typename lane_simd::Simd<kWidth>::Doubles;
  using Mask = typename lane_simd::Simd<kWidth>::Mask;
  constexpr int kGroups = kLanes / kWidth;
  static_assert(kWidth <= kBroadcastWidth && kStates <= kMaxBroadcastStates, "A_broadcast");
  // States whose sums are held in registers at once (with α̂(i) and a product beside them).
  constexpr int kChunk = 8;
  // a_ij in kWidth lanes at a[(i*N + j) * kBroadcastWidth].
  const double* a = tables.A_broadcast.data();
  // ForwardTables::padded_states, the stride of the padded emission columns.
  constexpr int kPaddedStates = (kStates + kBlock - 1) / kBlock * kBlock;
  const double* emissions = tables.BT_padded.data();

  const int* symbols[kLanes];  // kNoSymbols for an empty or unused lane
  std::size_t length[kLanes];
  std::size_t last[kLanes];                     // the last step read (0 for kNoSymbols)
  alignas(64) double length_as_double[kLanes];  // for the vector comparisons with t
  std::size_t longest = 0;
  for (int l = 0; l < kLanes; ++l) {
    length[l] = l < used ? lanes[l].length : 0;
    symbols[l] = length[l] > 0 ? lanes[l].symbols : kNoSymbols;
    last[l] = length[l] > 0 ? length[l] - 1 : 0;
    length_as_double[l] = static_cast<double>(length[l]);
    longest = std::max(longest, length[l]);
  }
  std::size_t shortest_last = last[0];
  for (int l = 1; l < kLanes; ++l) shortest_last = std::min(shortest_last, last[l]);

  const Doubles zero = {};
  const Doubles one = zero + 1.0;
  const Doubles least_product = zero + 2.0 * kSafeProduct;
  const Doubles infinity = zero + std::numeric_limits<double>::infinity();
  const Doubles flush_below = zero + ScaleAccumulator::kFlushBelow;
  const Doubles log_every = zero + static_cast<double>(ScaleAccumulator::kLogEvery);

  Doubles alpha[kStates][kGroups];
  Doubles product[kGroups], count[kGroups];
  Mask impossible[kGroups], needs_log_space[kGroups];
  for (int g = 0; g < kGroups; ++g) {
    product[g] = one;
    count[g] = zero;
    impossible[g] = Mask{};
    needs_log_space[g] = Mask{};
  }
  LaneLogs logs;
  logs.start();

  for (std::size_t t = 0; t < longest; ++t) {
    // Each lane's emission column (past its end a lane rereads its last symbol: harmless). Up to
    // the shortest lane's last step (an unused lane's is 0) no lane needs the clamp.
    const double* column[kLanes];
    if (t <= shortest_last) {
      for (int l = 0; l < kLanes; ++l) column[l] = emissions + symbols[l][t] * kPaddedStates;
    } else {
      for (int l = 0; l < kLanes; ++l) {
        column[l] = emissions + symbols[l][std::min(t, last[l])] * kPaddedStates;
      }
    }
    const Doubles step = zero + static_cast<double>(t);
    // Three passes over the groups: first every group's products, then every group's scale and
    // its inverse, then every group's normalisation, so that the groups' serial sums and
    // divisions run side by side, and while the next group's products are issued, not in front
    // of them (one pass per group is a quarter slower: the chain of one group is all latency).
    Doubles value[kStates][kGroups];
    Doubles scale[kGroups], inverse[kGroups];
    for (int g = 0; g < kGroups; ++g) {
      const double* const* group_columns = column + g * kWidth;
      for (int j0 = 0; j0 < kStates; j0 += kChunk) {
        const int j1 = std::min(j0 + kChunk, kStates);
        // Eq. 20's bracket Σ_i α̂(i) a_ij over i ascending (0.0 + x is x for x >= +0, so the first
        // term starts the sum), or eq. 19's π_j at t = 0.
        Doubles sum[kChunk];
        if (t == 0) {
          for (int j = j0; j < j1; ++j) sum[j - j0] = zero + tables.pi[j];
        } else {
          for (int j = j0; j < j1; ++j) {
            sum[j - j0] = alpha[0][g] * lane_simd::in_memory<kWidth>(a + j * kBroadcastWidth);
          }
          for (int i = 1; i < kStates; ++i) {
            const Doubles from = alpha[i][g];
            for (int j = j0; j < j1; ++j) {
              sum[j - j0] +=
                  from * lane_simd::in_memory<kWidth>(a + (i * kStates + j) * kBroadcastWidth);
            }
          }
        }
        // × b_j(O_t), the lanes' columns transposed kWidth states at a time.
        for (int block = j0; block < j1; block += kWidth) {
          Doubles emission[kWidth];
          lane_simd::transposed_rows<kWidth>(group_columns, block, emission);
          for (int s = 0; s < kWidth && block + s < j1; ++s) {
            value[block + s][g] = sum[block + s - j0] * emission[s];  // (π_j b: × commutes)
          }
          if (record != nullptr && t > 0) {
            double* to = record->emissions + (t - 1) * record->slab + g * kWidth;
            for (int s = 0; s < kWidth && block + s < j1; ++s) {
              lane_simd::in_memory<kWidth>(to + static_cast<std::size_t>(block + s) * kLanes) =
                  emission[s];
            }
          }
        }
      }
    }
    for (int g = 0; g < kGroups; ++g) {
      // normalize(): the scale over j ascending and its inverse, ...
      scale[g] = value[0][g];
      for (int j = 1; j < kStates; ++j) scale[g] += value[j][g];
      inverse[g] = scale[g] > zero ? one / scale[g] : one;
    }
    for (int g = 0; g < kGroups; ++g) {
      // ... α̂ times the inverse, and the range check.
      const Doubles least = least_product * inverse[g];
      Mask below = Mask{};
      Mask suspect = Mask{};  // lanes whose smallest α̂(j) is below the bound (zeros included)
      if (tables.floors_apply) {
        for (int j = 0; j < kStates; ++j) {
          alpha[j][g] = value[j][g] * inverse[g];
          const Doubles floor = zero + tables.state_floor[j];
          const Doubles bound = floor > least ? floor : least;
          below |= (alpha[j][g] > zero) & (alpha[j][g] < bound);
        }
      } else {
        // The smallest α̂(j), zeros included, is not below the bound in almost every step; only
        // where it is does the check look for the smallest positive one (the same decision,
        // below, in the rare branch it shares with the closing of products).
        Doubles smallest = infinity;
        for (int j = 0; j < kStates; ++j) {
          alpha[j][g] = value[j][g] * inverse[g];
          smallest = alpha[j][g] < smallest ? alpha[j][g] : smallest;
        }
        suspect = smallest < least;
      }
      // The bookkeeping of ForwardLanes::step, lane by lane the same decisions.
      const Doubles lane_length = lane_simd::in_memory<kWidth>(length_as_double + g * kWidth);
      if (record != nullptr) {  // α̂_t and 1 / c_t for the backward pass, 0 and 1 past the end
        const Mask in_sequence = step < lane_length;
        double* to = record->alpha + t * record->slab + g * kWidth;
        for (int j = 0; j < kStates; ++j) {
          lane_simd::in_memory<kWidth>(to + static_cast<std::size_t>(j) * kLanes) =
              in_sequence ? alpha[j][g] : zero;
        }
        lane_simd::in_memory<kWidth>(record->inverses + t * kLanes + g * kWidth) =
            in_sequence ? inverse[g] : one;
      }
      const Mask live = (step < lane_length) & ~impossible[g];
      const Mask scaled = live & (scale[g] > zero);
      impossible[g] |= live & ~scaled;
      const Mask close = scaled & ((count[g] == log_every) | (product[g] < flush_below) |
                                   (scale[g] < flush_below));
      // One test of both rare cases per group and step (every kLogEvery steps, or near the edge
      // of the range), then each on its own.
      if (lane_simd::any<kWidth>(suspect | close)) {
        if (lane_simd::any<kWidth>(suspect)) {
          Doubles smallest_positive = infinity;
          for (int j = 0; j < kStates; ++j) {
            const Doubles positive = alpha[j][g] > zero ? alpha[j][g] : infinity;
            smallest_positive = positive < smallest_positive ? positive : smallest_positive;
          }
          below = smallest_positive < least;
        }
        if (lane_simd::any<kWidth>(close)) {
          for (int w = 0; w < kWidth; ++w) {
            if (close[w]) logs.close(g * kWidth + w, product[g][w]);
          }
          product[g] = close ? one : product[g];
          count[g] = close ? zero : count[g];
        }
      }
      needs_log_space[g] |= scaled & (below | (scale[g] < least_product));
      product[g] = scaled ? product[g] * scale[g] : product[g];
      count[g] = scaled ? count[g] + 1.0 : count[g];
    }
  }

  for (int l = 0; l < used; ++l) {
    const int g = l / kWidth;
    const int w = l % kWidth;
    out_of_range[l] =
        length[l] > 0 && (!tables.first_step_linear[symbols[l][0]] || needs_log_space[g][w]);
    if (length[l] == 0) {
      results[l] = 0.0;
    } else if (impossible[g][w]) {
      results[l] = -std::numeric_limits<double>::infinity();
    } else {
      results[l] = logs.total(l, product[g][w]);
    }
  }
}

}  // namespace augur::detail::lane_simd
