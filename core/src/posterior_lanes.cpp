// posterior_lanes.cpp: Baum-Welch's E-step for 16 sequences at once (see posterior_lanes.hpp),
// built once per instruction set at its own vector width and chosen at run time.
#include "posterior_lanes.hpp"

// Every build gives the same bits (element-wise IEEE operations in the same order), and the
// forward pass the bits of the scalar filter: no a*b+c fused into one FMA (core/CMakeLists.txt
// builds core with -ffp-contract=off).

#include <algorithm>
#include <array>
#include <cstddef>
#include <limits>
#include <utility>
#include <vector>

#include "fixed_lanes.hpp"
#include "lane_simd.hpp"

namespace augur::detail {
namespace {

constexpr int kLanes = lane_simd::kLanes;
static_assert(kLanes == kForwardLanes, "one block of lanes");

/// acc[a][b] += Σ_{t < steps} alpha_t(i0 + a) · w_t(j0 + b) for the lanes of group g: a tile of
/// Σ_t α̂_t(i) w_t(j), with its kRows · kColumns accumulators in registers. Each step's α̂ and w
/// are state-major slabs `slab` doubles apart (one offset steps every row of the tile).
template <int kWidth, int kRows, int kColumns>
__attribute__((always_inline)) inline void add_outer_products(
    const double* alpha, const double* w, std::size_t slab, std::size_t steps, int i0, int j0,
    int g, typename lane_simd::Simd<kWidth>::Doubles (&acc)[kRows][kColumns]) {
  using Doubles = typename lane_simd::Simd<kWidth>::Doubles;
  const std::size_t lane_offset = static_cast<std::size_t>(g) * kWidth;
  const double* alpha_rows[kRows];
  const double* w_rows[kColumns];
  for (int a = 0; a < kRows; ++a) {
    alpha_rows[a] = alpha + static_cast<std::size_t>(i0 + a) * kLanes + lane_offset;
  }
  for (int b = 0; b < kColumns; ++b) {
    w_rows[b] = w + static_cast<std::size_t>(j0 + b) * kLanes + lane_offset;
  }
  const std::size_t end = steps * slab;
  for (std::size_t at = 0; at < end; at += slab) {
    Doubles x[kRows], y[kColumns];
    for (int a = 0; a < kRows; ++a) x[a] = lane_simd::in_memory<kWidth>(alpha_rows[a] + at);
    for (int b = 0; b < kColumns; ++b) y[b] = lane_simd::in_memory<kWidth>(w_rows[b] + at);
    for (int a = 0; a < kRows; ++a) {
      for (int b = 0; b < kColumns; ++b) acc[a][b] += x[a] * y[b];
    }
  }
}

/// Which lanes' counts are used: B_numerator sums over them only, with their weights.
struct LaneUse {
  double weight[kLanes];              // weights[l] for a usable lane, 0 otherwise
  std::size_t counted_until[kLanes];  // the length of a usable lane, 0 otherwise
};

/// A lane is usable when it is neither flagged, impossible, empty nor of weight 0.
inline LaneUse lane_use(const LaneCounts& counts, const SymbolSpan* lanes, int used,
                        const double* weights) {
  LaneUse use;
  for (int l = 0; l < kLanes; ++l) {
    const bool usable = l < used && !counts.out_of_range[l] && lanes[l].length > 0 &&
                        counts.log_p[l] != -std::numeric_limits<double>::infinity() &&
                        weights[l] != 0.0;
    use.weight[l] = usable ? weights[l] : 0.0;
    use.counted_until[l] = usable ? lanes[l].length : 0;
  }
  return use;
}

/// What the fixed backward pass reads and where it leaves B_numerator: the forward pass's record
/// (α̂_t, b(O_t) in w, 1 / c_t) for `longest` steps, each lane's length as a double (0 for an
/// unused lane), and B_numerator with rows padded to P (m · P doubles, zeroed by the caller).
struct FixedPassStorage {
  lane_simd::ForwardRecord record;
  std::size_t longest;
  const double* length;
  double* B_numerator_padded;
};

/// The backward pass for N = kStates at width kWidth, with γ and the γ/B counts: the arithmetic
/// of the general pass below in the same order for every lane, with β̂, the γ sums and the lengths
/// and weights in local vectors, a_ij read pre-broadcast (ForwardTables::A_broadcast), and each
/// group's weighted γ turned lane-major by a transpose in registers for the B scatter.
template <int kWidth, int kStates>
__attribute__((always_inline)) inline void run_fixed_backward(const ForwardTables& tables,
                                                              const SymbolSpan* lanes,
                                                              const LaneUse& use,
                                                              const FixedPassStorage& storage,
                                                              LaneCounts& counts) {
  using Doubles = typename lane_simd::Simd<kWidth>::Doubles;
  using Mask = typename lane_simd::Simd<kWidth>::Mask;
  constexpr int kGroups = kLanes / kWidth;
  // The states of the B scatter, in whole transposes (the padding states' γ is 0).
  constexpr int kScatterStates = (kStates + kWidth - 1) / kWidth * kWidth;
  const double* a = tables.A_broadcast.data();  // a_ij at a[(i*N + j) * kBroadcastWidth]
  const int padded_states = tables.padded_states;
  const std::size_t slab = storage.record.slab;
  const std::size_t longest = storage.longest;
  const double* inverses = storage.record.inverses;
  const Doubles zero = {};
  const Doubles one = zero + 1.0;

  Doubles length[kGroups], weight[kGroups];
  for (int g = 0; g < kGroups; ++g) {
    length[g] = lane_simd::in_memory<kWidth>(storage.length + g * kWidth);
    weight[g] = lane_simd::in_memory<kWidth>(use.weight + g * kWidth);
  }
  // Group g's β̂_{t+1} until it becomes β̂_t; Σ_t γ_t (B_denominator) and Σ_{t<T-1} γ_t
  // (A_denominator), both from 0.0 (0.0 + γ is γ: γ >= 0). Group-major, so that one group's
  // values are one base address and constant offsets.
  Doubles beta[kGroups][kStates], gamma_sum[kGroups][kStates], gamma_before_end[kGroups][kStates];
  for (int g = 0; g < kGroups; ++g) {
    for (int i = 0; i < kStates; ++i) {
      beta[g][i] = zero;
      gamma_sum[g][i] = zero;
      gamma_before_end[g][i] = zero;
    }
  }
  for (std::size_t t = longest; t-- > 0;) {
    const double* alpha_t = storage.record.alpha + t * slab;
    const Doubles step = zero + static_cast<double>(t);
    Doubles weighted_gamma[kGroups][kScatterStates];
    for (int g = 0; g < kGroups; ++g) {
      // β̂_t's sums Σ_j a_ij w_t(j), over j ascending, with w_t(j) = b_j(O_{t+1}) β̂_{t+1}(j) /
      // c_{t+1} (kept in place of b_j(O_{t+1}) for the ξ tiles); none at the last step.
      Doubles sum[kStates];
      if (t + 1 < longest) {
        double* w_t = storage.record.emissions + t * slab + g * kWidth;
        const Doubles inverse_next =
            lane_simd::in_memory<kWidth>(inverses + (t + 1) * kLanes + g * kWidth);
        Doubles w[kStates];
        for (int j = 0; j < kStates; ++j) {
          double* cell = w_t + static_cast<std::size_t>(j) * kLanes;
          w[j] = lane_simd::in_memory<kWidth>(cell) * beta[g][j] * inverse_next;
          lane_simd::in_memory<kWidth>(cell) = w[j];
        }
        for (int i = 0; i < kStates; ++i) {
          sum[i] = w[0] * lane_simd::in_memory<kWidth>(a + i * kStates * kBroadcastWidth);
        }
        for (int j = 1; j < kStates; ++j) {
          for (int i = 0; i < kStates; ++i) {
            sum[i] += w[j] * lane_simd::in_memory<kWidth>(a + (i * kStates + j) * kBroadcastWidth);
          }
        }
      } else {
        for (int i = 0; i < kStates; ++i) sum[i] = zero;
      }
      const Mask has_next = step + 1.0 < length[g];
      const Mask last = (step < length[g]) & ~has_next;
      for (int i = 0; i < kStates; ++i) {
        const Doubles alpha_value = lane_simd::in_memory<kWidth>(
            alpha_t + static_cast<std::size_t>(i) * kLanes + g * kWidth);
        const Doubles next_sum = has_next ? sum[i] : zero;
        beta[g][i] = alpha_value > zero ? (last ? one : next_sum) : zero;
        const Doubles gamma = alpha_value * beta[g][i];
        weighted_gamma[g][i] = gamma * weight[g];
        gamma_sum[g][i] += gamma;
        gamma_before_end[g][i] += has_next ? gamma : zero;
      }
      for (int i = kStates; i < kScatterStates; ++i) weighted_gamma[g][i] = zero;
    }
    // Σ_l weight_l Σ_{t: O_t = k} γ_t(i): lanes in ascending order, kWidth states at a time.
    for (int g = 0; g < kGroups; ++g) {
      for (int i0 = 0; i0 < kScatterStates; i0 += kWidth) {
        Doubles rows[kWidth], lane_gamma[kWidth];  // lane_gamma[w]: γ_t(i0..) of lane g·kWidth + w
        for (int r = 0; r < kWidth; ++r) rows[r] = weighted_gamma[g][i0 + r];
        lane_simd::transposed<kWidth>(rows, lane_gamma);
        for (int w = 0; w < kWidth; ++w) {
          const int l = g * kWidth + w;
          if (t >= use.counted_until[l]) continue;
          double* into = storage.B_numerator_padded +
                         static_cast<std::size_t>(lanes[l].symbols[t]) * padded_states + i0;
          lane_simd::in_memory<kWidth>(into) += lane_gamma[w];
        }
      }
    }
  }
  // γ_1(i) = α̂_1(i) β̂_1(i) (the product of the last step back, again), and the sums.
  for (int g = 0; g < kGroups; ++g) {
    for (int i = 0; i < kStates; ++i) {
      const std::size_t at = static_cast<std::size_t>(i) * kLanes + g * kWidth;
      const Doubles alpha_value = lane_simd::in_memory<kWidth>(storage.record.alpha + at);
      lane_simd::in_memory<kWidth>(counts.pi.data() + at) = alpha_value * beta[g][i];
      lane_simd::in_memory<kWidth>(counts.B_denominator.data() + at) = gamma_sum[g][i];
      lane_simd::in_memory<kWidth>(counts.A_denominator.data() + at) = gamma_before_end[g][i];
    }
  }
}

/// The E-step's forward pass (fixed_lanes.hpp) and backward pass for one N, everything but the ξ
/// tiles; one instantiation per N up to kMaxFixedStates in the AVX2 build.
using FixedPasses = void (*)(const ForwardTables&, const SymbolSpan*, int, const double*,
                             const FixedPassStorage&, LaneCounts&);

template <int kStates>
__attribute__((target("avx2"))) void fixed_passes_avx2(const ForwardTables& tables,
                                                       const SymbolSpan* lanes, int used,
                                                       const double* weights,
                                                       const FixedPassStorage& storage,
                                                       LaneCounts& counts) {
  lane_simd::run_fixed_lanes<4, kStates>(tables, lanes, used, counts.log_p, counts.out_of_range,
                                         &storage.record);
  const LaneUse use = lane_use(counts, lanes, used, weights);
  run_fixed_backward<4, kStates>(tables, lanes, use, storage, counts);
}

/// The forward pass alone for one N, for the baseline build, which runs the general backward
/// pass (the baseline is for CPUs without AVX2: a backward pass per N there too would add a
/// third to this file's compile time for little use).
using FixedForwardPass = void (*)(const ForwardTables&, const SymbolSpan*, int, double*, bool*,
                                  const lane_simd::ForwardRecord*);

template <int kStates>
void fixed_forward_baseline(const ForwardTables& tables, const SymbolSpan* lanes, int used,
                            double* log_p, bool* out_of_range,
                            const lane_simd::ForwardRecord* record) {
  lane_simd::run_fixed_lanes<2, kStates>(tables, lanes, used, log_p, out_of_range, record);
}

template <int... kStates>
constexpr std::array<FixedPasses, sizeof...(kStates)> fixed_avx2_passes(
    std::integer_sequence<int, kStates...>) {
  return {fixed_passes_avx2<kStates + 1>...};
}
template <int... kStates>
constexpr std::array<FixedForwardPass, sizeof...(kStates)> fixed_baseline_forward_passes(
    std::integer_sequence<int, kStates...>) {
  return {fixed_forward_baseline<kStates + 1>...};
}
constexpr auto kFixedAvx2Passes =
    fixed_avx2_passes(std::make_integer_sequence<int, lane_simd::kMaxFixedStates>{});
constexpr auto kFixedBaselineForwardPasses =
    fixed_baseline_forward_passes(std::make_integer_sequence<int, lane_simd::kMaxFixedStates>{});

/// The fixed passes of the build at width kWidth for N = n, or null (the baseline and AVX-512
/// builds, and N above kMaxFixedStates, run general_passes).
template <int kWidth>
FixedPasses fixed_passes(int n) {
  if constexpr (kWidth == 4) {
    return n <= lane_simd::kMaxFixedStates ? kFixedAvx2Passes[n - 1] : nullptr;
  } else {
    return nullptr;
  }
}

/// The fixed forward pass general_passes runs in the build at width kWidth for N = n, or null
/// (lane_simd::ForwardLanes: the AVX-512 build, and N above kMaxFixedStates).
template <int kWidth>
FixedForwardPass fixed_forward_pass(int n) {
  if constexpr (kWidth == 2) {
    return n <= lane_simd::kMaxFixedStates ? kFixedBaselineForwardPasses[n - 1] : nullptr;
  } else {
    return nullptr;
  }
}

/// Σ_{t0 <= t < t0 + steps} α̂_t(i) w_t(j) for the kRows × kColumns cells from (i0, j0) of
/// group g, added to the sums in xi (or from 0.0 where `first`).
template <int kWidth, int kRows, int kColumns>
__attribute__((always_inline)) inline void transition_tile(const double* alpha, const double* w,
                                                           std::size_t slab, std::size_t steps,
                                                           int n, int i0, int j0, int g, bool first,
                                                           double* xi) {
  using Doubles = typename lane_simd::Simd<kWidth>::Doubles;
  Doubles acc[kRows][kColumns];
  for (int r = 0; r < kRows; ++r) {
    for (int c = 0; c < kColumns; ++c) {
      const std::size_t cell = static_cast<std::size_t>((i0 + r) * n + j0 + c) * kLanes;
      // (An if, not `?:`: a conditional between the Stored lvalue and a Doubles loses
      // aligned(8), and the load then assumes 32-byte alignment.)
      if (first) {
        acc[r][c] = Doubles{};
      } else {
        acc[r][c] = lane_simd::in_memory<kWidth>(xi + cell + g * kWidth);
      }
    }
  }
  add_outer_products<kWidth, kRows, kColumns>(alpha, w, slab, steps, i0, j0, g, acc);
  for (int r = 0; r < kRows; ++r) {
    for (int c = 0; c < kColumns; ++c) {
      const std::size_t cell = static_cast<std::size_t>((i0 + r) * n + j0 + c) * kLanes;
      lane_simd::in_memory<kWidth>(xi + cell + g * kWidth) = acc[r][c];
    }
  }
}

/// The tiles of rows i0..i0 + kRows: two columns at a time, then the last one if N is odd.
template <int kWidth, int kRows>
__attribute__((always_inline)) inline void transition_row_tiles(const double* alpha,
                                                                const double* w, std::size_t slab,
                                                                std::size_t steps, int n, int i0,
                                                                int g, bool first, double* xi) {
  int j0 = 0;
  for (; j0 + 2 <= n; j0 += 2) {
    transition_tile<kWidth, kRows, 2>(alpha, w, slab, steps, n, i0, j0, g, first, xi);
  }
  if (j0 < n) transition_tile<kWidth, kRows, 1>(alpha, w, slab, steps, n, i0, j0, g, first, xi);
}

/// Σ_t ξ_t(i, j) = a_ij Σ_{t < T-1} α̂_t(i) w_t(j) for every cell, over t ascending, in tiles of
/// 4 × 2 cells and smaller ones at the edges (no padding cell is computed), kStepsPerPass steps
/// at a time so that the α̂ and w the tiles read stay in the L1 cache; the sums wait in xi
/// between passes.
template <int kWidth>
__attribute__((always_inline)) inline void transition_counts(const ForwardTables& tables,
                                                             const double* alpha, const double* w,
                                                             std::size_t slab, std::size_t longest,
                                                             double* xi) {
  using Doubles = typename lane_simd::Simd<kWidth>::Doubles;
  constexpr int kGroups = kLanes / kWidth;
  constexpr std::size_t kStepsPerPass = 16;
  const int n = tables.num_states;
  const std::size_t steps = longest - 1;
  if (steps == 0) std::fill(xi, xi + static_cast<std::size_t>(n) * n * kLanes, 0.0);
  for (std::size_t t0 = 0; t0 < steps; t0 += kStepsPerPass) {
    const std::size_t pass_steps = std::min(kStepsPerPass, steps - t0);
    const double* alpha_pass = alpha + t0 * slab;
    const double* w_pass = w + t0 * slab;
    const bool first = t0 == 0;
    for (int g = 0; g < kGroups; ++g) {
      int i0 = 0;
      for (; i0 + 4 <= n; i0 += 4) {
        transition_row_tiles<kWidth, 4>(alpha_pass, w_pass, slab, pass_steps, n, i0, g, first, xi);
      }
      switch (n - i0) {
        case 3:
          transition_row_tiles<kWidth, 3>(alpha_pass, w_pass, slab, pass_steps, n, i0, g, first,
                                          xi);
          break;
        case 2:
          transition_row_tiles<kWidth, 2>(alpha_pass, w_pass, slab, pass_steps, n, i0, g, first,
                                          xi);
          break;
        case 1:
          transition_row_tiles<kWidth, 1>(alpha_pass, w_pass, slab, pass_steps, n, i0, g, first,
                                          xi);
          break;
        default:
          break;
      }
    }
  }
  for (int ij = 0; ij < n * n; ++ij) {
    const double a_ij = tables.A[ij];
    for (int g = 0; g < kGroups; ++g) {
      double* cell = xi + static_cast<std::size_t>(ij) * kLanes + g * kWidth;
      const Doubles sum = lane_simd::in_memory<kWidth>(cell);
      lane_simd::in_memory<kWidth>(cell) = sum * a_ij;
    }
  }
}

/// The E-step's forward and backward passes for any N (the baseline and AVX-512 builds, and N
/// above kMaxFixedStates), in the storage of run_posterior_lanes; the forward pass is
/// `fixed_forward` where that is not null.
template <int kWidth>
__attribute__((always_inline)) inline void general_passes(
    const ForwardTables& tables, const SymbolSpan* lanes, int used, const double* weights,
    lane_simd::ForwardLanes<kWidth>& pass, double* alpha, double* w, double* inverses,
    double* closed, double* beta_next, double* beta_now, double* gamma,
    FixedForwardPass fixed_forward, LaneCounts& counts) {
  using Doubles = typename lane_simd::Simd<kWidth>::Doubles;
  using Mask = typename lane_simd::Simd<kWidth>::Mask;
  constexpr int kGroups = kLanes / kWidth;
  const int n = tables.num_states;
  const int stride = tables.padded_states;
  const std::size_t slab = static_cast<std::size_t>(stride) * kLanes;
  const std::size_t longest = pass.longest;
  const Doubles zero = {};
  const Doubles one = zero + 1.0;
  if (fixed_forward != nullptr) {  // N up to 16 in the baseline build: fixed_lanes.hpp
    const lane_simd::ForwardRecord record{alpha, w, inverses, slab};
    fixed_forward(tables, lanes, used, counts.log_p, counts.out_of_range, &record);
  } else {
    pass.start(closed);
    for (std::size_t t = 0; t < longest; ++t) {
      double* alpha_t = alpha + t * slab;
      double* inverse_t = inverses + t * kLanes;
      // b_j(O_t) waits in w_{t-1}, where the backward pass needs it.
      pass.step(tables, lanes, used, t, t == 0 ? alpha_t : alpha_t - slab, alpha_t, inverse_t,
                t == 0 ? nullptr : w + (t - 1) * slab);
      // A lane past its end gets α̂ = 0 and c = 1: nothing of it reaches the backward pass.
      const Doubles step = zero + static_cast<double>(t);
      for (int g = 0; g < kGroups; ++g) {
        const Mask live = step < lane_simd::in_memory<kWidth>(pass.length + g * kWidth);
        if (!lane_simd::any<kWidth>(~live)) continue;
        // (Not `auto&`: it drops the Stored type's aligned(8), and the stores then assume 32.)
        for (int j = 0; j < n; ++j) {
          double* cell = alpha_t + static_cast<std::size_t>(j) * kLanes + g * kWidth;
          const Doubles value = lane_simd::in_memory<kWidth>(cell);
          lane_simd::in_memory<kWidth>(cell) = live ? value : zero;
        }
        const Doubles inverse = lane_simd::in_memory<kWidth>(inverse_t + g * kWidth);
        lane_simd::in_memory<kWidth>(inverse_t + g * kWidth) = live ? inverse : one;
      }
    }
    pass.finish(tables, lanes, used, counts.log_p, counts.out_of_range);
  }
  const LaneUse use = lane_use(counts, lanes, used, weights);
  // The counts' storage, named once: a store through a may_alias vector could otherwise be
  // taken to move it, and its address reloaded at every step.
  double* pi_counts = counts.pi.data();
  double* A_denominator = counts.A_denominator.data();
  double* B_denominator = counts.B_denominator.data();
  double* B_numerator = counts.B_numerator.data();
  // Backward: w_t(j) = b_j(O_{t+1}) β̂_{t+1}(j) / c_{t+1}, β̂_t(i) = Σ_j a_ij w_t(j) (set to 1 at
  // a lane's last step, to 0 where α̂_t(i) = 0), γ_t(i) = α̂_t(i) β̂_t(i).
  const double* a = tables.A_padded.data();  // row i of A is contiguous: a[i*P + j]
  for (std::size_t t = longest; t-- > 0;) {
    const double* alpha_t = alpha + t * slab;
    if (t + 1 < longest) {
      double* w_t = w + t * slab;  // b_j(O_{t+1}) from the forward pass, then w_t(j)
      const double* inverse_next = inverses + (t + 1) * kLanes;
      for (int j = 0; j < n; ++j) {
        const std::size_t cell = static_cast<std::size_t>(j) * kLanes;
        for (int g = 0; g < kGroups; ++g) {
          const Doubles b = lane_simd::in_memory<kWidth>(w_t + cell + g * kWidth);
          lane_simd::in_memory<kWidth>(w_t + cell + g * kWidth) =
              b * lane_simd::in_memory<kWidth>(beta_next + cell + g * kWidth) *
              lane_simd::in_memory<kWidth>(inverse_next + g * kWidth);
        }
      }
      int i = 0;
      for (; i + 2 <= n; i += 2) {
        Doubles sum[2][kGroups];
        lane_simd::matrix_sums<kWidth, 2>(w_t, a, stride, n, i, sum);
        for (int s = 0; s < 2; ++s) {
          for (int g = 0; g < kGroups; ++g) {
            lane_simd::in_memory<kWidth>(beta_now + (i + s) * kLanes + g * kWidth) = sum[s][g];
          }
        }
      }
      if (i < n) {
        Doubles sum[1][kGroups];
        lane_simd::matrix_sums<kWidth, 1>(w_t, a, stride, n, i, sum);
        for (int g = 0; g < kGroups; ++g) {
          lane_simd::in_memory<kWidth>(beta_now + i * kLanes + g * kWidth) = sum[0][g];
        }
      }
    }
    const Doubles step = zero + static_cast<double>(t);
    for (int g = 0; g < kGroups; ++g) {
      const Doubles next_step_length = lane_simd::in_memory<kWidth>(pass.length + g * kWidth);
      const Doubles lane_weight = lane_simd::in_memory<kWidth>(use.weight + g * kWidth);
      const Mask has_next = step + 1.0 < next_step_length;
      // (Not `step + 1.0 == length`: GCC 12 fails on that vector == in the AVX-512 build.)
      const Mask last = (step < next_step_length) & ~has_next;
      for (int i = 0; i < n; ++i) {
        const std::size_t at = static_cast<std::size_t>(i) * kLanes + g * kWidth;
        const Doubles alpha_value = lane_simd::in_memory<kWidth>(alpha_t + at);
        const Doubles unmasked = lane_simd::in_memory<kWidth>(beta_now + at);
        const Doubles sum = has_next ? unmasked : zero;
        const Doubles beta = alpha_value > zero ? (last ? one : sum) : zero;
        lane_simd::in_memory<kWidth>(beta_now + at) = beta;
        const Doubles gamma_value = alpha_value * beta;
        lane_simd::in_memory<kWidth>(gamma + at) = gamma_value * lane_weight;  // for B_numerator
        if (t + 1 == longest) {  // the first step back writes the sums
          lane_simd::in_memory<kWidth>(B_denominator + at) = gamma_value;
          lane_simd::in_memory<kWidth>(A_denominator + at) = zero;
        } else {
          lane_simd::in_memory<kWidth>(B_denominator + at) += gamma_value;
          lane_simd::in_memory<kWidth>(A_denominator + at) += has_next ? gamma_value : zero;
        }
        if (t == 0) lane_simd::in_memory<kWidth>(pi_counts + at) = gamma_value;
      }
    }
    // Σ_l weight_l Σ_{t: O_t = k} γ_t(i) over the usable lanes (each has its own symbol), lane by
    // lane in ascending order, each lane's γ_t read kWidth states at a time by a transpose of its
    // group's rows (where the width has one), and added kWidth states at a time: every element
    // gets the same additions in the same order either way.
    if constexpr (lane_simd::kHasTranspose<kWidth>) {
      for (int g = 0; g < kGroups; ++g) {
        for (int i0 = 0; i0 < n; i0 += kWidth) {
          const double* rows[kWidth];
          for (int s = 0; s < kWidth; ++s) {
            rows[s] = gamma + static_cast<std::size_t>(i0 + s) * kLanes + g * kWidth;
          }
          Doubles lane_gamma[kWidth];  // lane_gamma[w]: γ_t(i0..) of lane g·kWidth + w
          lane_simd::transposed_rows<kWidth>(rows, 0, lane_gamma);
          for (int w = 0; w < kWidth; ++w) {
            const int l = g * kWidth + w;
            if (t >= use.counted_until[l]) continue;
            double* into = B_numerator + static_cast<std::size_t>(lanes[l].symbols[t]) * n;
            if (i0 + kWidth <= n) {
              lane_simd::in_memory<kWidth>(into + i0) += lane_gamma[w];
            } else {
              for (int s = 0; i0 + s < n; ++s) into[i0 + s] += lane_gamma[w][s];
            }
          }
        }
      }
    } else {
      for (int l = 0; l < used; ++l) {
        if (t >= use.counted_until[l]) continue;
        double* into = B_numerator + static_cast<std::size_t>(lanes[l].symbols[t]) * n;
        for (int i = 0; i < n; ++i) into[i] += gamma[static_cast<std::size_t>(i) * kLanes + l];
      }
    }
    std::swap(beta_now, beta_next);
  }
}

/// The kernel at width kWidth. α̂_t and w_t are kept for every t in slabs of P · kLanes doubles
/// (P = padded_states; the padding rows are never read), state-major.
template <int kWidth>
__attribute__((always_inline)) inline void run_posterior_lanes(const ForwardTables& tables,
                                                               const SymbolSpan* lanes, int used,
                                                               const double* weights,
                                                               LaneWork& work, LaneCounts& counts) {
  const int n = tables.num_states;
  const int m = tables.num_symbols;
  const int stride = tables.padded_states;
  const std::size_t cells = static_cast<std::size_t>(n) * kLanes;
  // Every count is written before it is summed into (no zeroing but B_numerator's).
  counts.pi.resize(cells);
  counts.A_numerator.resize(cells * n);
  counts.A_denominator.resize(cells);
  counts.B_denominator.resize(cells);
  counts.B_numerator.assign(static_cast<std::size_t>(m) * n, 0.0);
  lane_simd::ForwardLanes<kWidth> pass;
  pass.measure(lanes, used);
  const std::size_t longest = pass.longest;
  if (longest == 0) {
    pass.start(nullptr);
    pass.finish(tables, lanes, used, counts.log_p, counts.out_of_range);
    return;
  }
  const std::size_t slab = static_cast<std::size_t>(stride) * kLanes;
  work.storage.resize(2 * slab * longest + 2 * kLanes * longest + 3 * slab +
                      static_cast<std::size_t>(m) * stride);
  double* alpha = work.storage.data();    // α̂_t at alpha[t * slab], 0 past a lane's end
  double* w = alpha + slab * longest;     // b_j(O_{t+1}), then w_t, at w[t * slab] (t < T - 1)
  double* inverses = w + slab * longest;  // 1 / c_t at inverses[t * kLanes], 1 past the end
  double* closed = inverses + kLanes * longest;
  double* beta_next = closed + kLanes * longest;  // β̂_{t+1}
  double* beta_now = beta_next + slab;            // β̂_t
  double* gamma = beta_now + slab;                // weight · γ_t
  double* B_numerator_padded = gamma + slab;      // B_numerator with rows of P (fixed passes)

  const FixedPasses fixed = fixed_passes<kWidth>(n);
  if (fixed != nullptr) {  // N up to 16 in the AVX2 build
    std::fill(B_numerator_padded, B_numerator_padded + static_cast<std::size_t>(m) * stride, 0.0);
    const FixedPassStorage storage{
        {alpha, w, inverses, slab}, longest, pass.length, B_numerator_padded};
    fixed(tables, lanes, used, weights, storage, counts);
    for (int k = 0; k < m; ++k) {
      std::copy(B_numerator_padded + static_cast<std::size_t>(k) * stride,
                B_numerator_padded + static_cast<std::size_t>(k) * stride + n,
                counts.B_numerator.data() + static_cast<std::size_t>(k) * n);
    }
  } else {
    general_passes<kWidth>(tables, lanes, used, weights, pass, alpha, w, inverses, closed,
                           beta_next, beta_now, gamma, fixed_forward_pass<kWidth>(n), counts);
  }
  transition_counts<kWidth>(tables, alpha, w, slab, longest, counts.A_numerator.data());
}

// One build per instruction set, each at its register width, chosen once at run time.
__attribute__((target("avx512f"))) void posterior_lanes_avx512(const ForwardTables& tables,
                                                               const SymbolSpan* lanes, int used,
                                                               const double* weights,
                                                               LaneWork& work, LaneCounts& counts) {
  run_posterior_lanes<8>(tables, lanes, used, weights, work, counts);
}

__attribute__((target("avx2"))) void posterior_lanes_avx2(const ForwardTables& tables,
                                                          const SymbolSpan* lanes, int used,
                                                          const double* weights, LaneWork& work,
                                                          LaneCounts& counts) {
  run_posterior_lanes<4>(tables, lanes, used, weights, work, counts);
}

void posterior_lanes_baseline(const ForwardTables& tables, const SymbolSpan* lanes, int used,
                              const double* weights, LaneWork& work, LaneCounts& counts) {
  run_posterior_lanes<2>(tables, lanes, used, weights, work, counts);
}

}  // namespace

PosteriorLaneKernel posterior_lanes_build(LaneBuild build) {
  switch (build) {
    case LaneBuild::avx512:
      return posterior_lanes_avx512;
    case LaneBuild::avx2:
      return posterior_lanes_avx2;
    default:
      return posterior_lanes_baseline;
  }
}

void posterior_lanes(const ForwardTables& tables, const SymbolSpan* lanes, int used,
                     const double* weights, LaneWork& work, LaneCounts& counts) {
  static const PosteriorLaneKernel kernel = posterior_lanes_build(best_lane_build());
  kernel(tables, lanes, used, weights, work, counts);
}

}  // namespace augur::detail
