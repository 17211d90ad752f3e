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
/// are state-major slabs `slab` doubles apart.
template <int kWidth, int kRows, int kColumns>
__attribute__((always_inline)) inline void add_outer_products(
    const double* alpha, const double* w, std::size_t slab, std::size_t steps, int i0, int j0,
    int g, typename lane_simd::Simd<kWidth>::Doubles (&acc)[kRows][kColumns]) {
  using Doubles = typename lane_simd::Simd<kWidth>::Doubles;
  const std::size_t lane_offset = static_cast<std::size_t>(g) * kWidth;
  for (std::size_t t = 0; t < steps; ++t) {
    const double* alpha_t = alpha + t * slab + lane_offset;
    const double* w_t = w + t * slab + lane_offset;
    Doubles x[kRows], y[kColumns];
    for (int a = 0; a < kRows; ++a) {
      x[a] = lane_simd::in_memory<kWidth>(alpha_t + static_cast<std::size_t>(i0 + a) * kLanes);
    }
    for (int b = 0; b < kColumns; ++b) {
      y[b] = lane_simd::in_memory<kWidth>(w_t + static_cast<std::size_t>(j0 + b) * kLanes);
    }
    for (int a = 0; a < kRows; ++a) {
      for (int b = 0; b < kColumns; ++b) acc[a][b] += x[a] * y[b];
    }
  }
}

/// The forward pass for one N (fixed_lanes.hpp), keeping what the backward pass reads; one
/// instantiation per N up to kMaxFixedStates in the AVX2 and baseline builds.
using FixedForwardPass = void (*)(const ForwardTables&, const SymbolSpan*, int, double*, bool*,
                                  const lane_simd::ForwardRecord*);

template <int kStates>
__attribute__((target("avx2"))) void fixed_pass_avx2(const ForwardTables& tables,
                                                     const SymbolSpan* lanes, int used,
                                                     double* log_p, bool* out_of_range,
                                                     const lane_simd::ForwardRecord* record) {
  lane_simd::run_fixed_lanes<4, kStates>(tables, lanes, used, log_p, out_of_range, record);
}

template <int kStates>
void fixed_pass_baseline(const ForwardTables& tables, const SymbolSpan* lanes, int used,
                         double* log_p, bool* out_of_range,
                         const lane_simd::ForwardRecord* record) {
  lane_simd::run_fixed_lanes<2, kStates>(tables, lanes, used, log_p, out_of_range, record);
}

template <int... kStates>
constexpr std::array<FixedForwardPass, sizeof...(kStates)> fixed_avx2_passes(
    std::integer_sequence<int, kStates...>) {
  return {fixed_pass_avx2<kStates + 1>...};
}
template <int... kStates>
constexpr std::array<FixedForwardPass, sizeof...(kStates)> fixed_baseline_passes(
    std::integer_sequence<int, kStates...>) {
  return {fixed_pass_baseline<kStates + 1>...};
}
constexpr auto kFixedAvx2Passes =
    fixed_avx2_passes(std::make_integer_sequence<int, lane_simd::kMaxFixedStates>{});
constexpr auto kFixedBaselinePasses =
    fixed_baseline_passes(std::make_integer_sequence<int, lane_simd::kMaxFixedStates>{});

/// The fixed forward pass of the build at width kWidth for N = n, or null (the AVX-512 build, and
/// N above kMaxFixedStates, run lane_simd::ForwardLanes).
template <int kWidth>
FixedForwardPass fixed_forward_pass(int n) {
  if (n > lane_simd::kMaxFixedStates) return nullptr;
  if constexpr (kWidth == 4) {
    return kFixedAvx2Passes[n - 1];
  } else if constexpr (kWidth == 2) {
    return kFixedBaselinePasses[n - 1];
  } else {
    return nullptr;
  }
}

/// The kernel at width kWidth. α̂_t and w_t are kept for every t in slabs of P · kLanes doubles
/// (P = padded_states, the padding rows zero), state-major.
template <int kWidth>
__attribute__((always_inline)) inline void run_posterior_lanes(const ForwardTables& tables,
                                                               const SymbolSpan* lanes, int used,
                                                               const double* weights,
                                                               LaneWork& work, LaneCounts& counts) {
  using Doubles = typename lane_simd::Simd<kWidth>::Doubles;
  using Mask = typename lane_simd::Simd<kWidth>::Mask;
  constexpr int kGroups = kLanes / kWidth;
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
  work.storage.resize(2 * slab * longest + 2 * kLanes * longest + 3 * slab);
  double* alpha = work.storage.data();    // α̂_t at alpha[t * slab], 0 past a lane's end
  double* w = alpha + slab * longest;     // b_j(O_{t+1}), then w_t, at w[t * slab] (t < T - 1)
  double* inverses = w + slab * longest;  // 1 / c_t at inverses[t * kLanes], 1 past the end
  double* closed = inverses + kLanes * longest;
  double* beta_next = closed + kLanes * longest;  // β̂_{t+1}
  double* beta_now = beta_next + slab;            // β̂_t
  double* gamma = beta_now + slab;                // weight · γ_t
  const Doubles zero = {};
  const Doubles one = zero + 1.0;

  const FixedForwardPass fixed_pass = fixed_forward_pass<kWidth>(n);
  if (fixed_pass != nullptr) {  // N up to 16 in the AVX2 and baseline builds: fixed_lanes.hpp
    const lane_simd::ForwardRecord record{alpha, w, inverses, slab};
    fixed_pass(tables, lanes, used, counts.log_p, counts.out_of_range, &record);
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
  // The lanes whose counts are used, with their weights: B_numerator sums over them only.
  bool usable[kLanes];
  double lane_weights[kLanes] = {};  // 0 for a lane that is not usable
  for (int l = 0; l < used; ++l) {
    usable[l] = !counts.out_of_range[l] && lanes[l].length > 0 &&
                counts.log_p[l] != -std::numeric_limits<double>::infinity() && weights[l] != 0.0;
    lane_weights[l] = usable[l] ? weights[l] : 0.0;
  }
  // The counts' storage, named once: a store through a may_alias vector could otherwise be
  // taken to move it, and its address reloaded at every step.
  double* pi_counts = counts.pi.data();
  double* A_denominator = counts.A_denominator.data();
  double* B_denominator = counts.B_denominator.data();
  double* B_numerator = counts.B_numerator.data();
  // The padding rows of α̂ and w are read by the ξ tiles: they must be 0 (the rest is written).
  for (std::size_t t = 0; t < longest; ++t) {
    std::fill(alpha + t * slab + cells, alpha + (t + 1) * slab, 0.0);
    std::fill(w + t * slab + cells, w + (t + 1) * slab, 0.0);
  }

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
      const Doubles lane_weight = lane_simd::in_memory<kWidth>(lane_weights + g * kWidth);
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
            if (l >= used || !usable[l] || t >= lanes[l].length) continue;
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
        if (!usable[l] || t >= lanes[l].length) continue;
        double* into = B_numerator + static_cast<std::size_t>(lanes[l].symbols[t]) * n;
        for (int i = 0; i < n; ++i) into[i] += gamma[static_cast<std::size_t>(i) * kLanes + l];
      }
    }
    std::swap(beta_now, beta_next);
  }

  // Σ_t ξ_t(i, j) = a_ij Σ_{t < T-1} α̂_t(i) w_t(j), in tiles of 4 × 2 (P is a multiple of 4;
  // the padding rows are zero), kStepsPerPass steps at a time so that the α̂ and w the tiles read
  // stay in the L1 cache; the sums wait in A_numerator between passes.
  constexpr int kRows = 4;
  constexpr int kColumns = 2;
  constexpr std::size_t kStepsPerPass = 8;
  double* xi = counts.A_numerator.data();
  const std::size_t steps = longest - 1;
  if (steps == 0) std::fill(counts.A_numerator.begin(), counts.A_numerator.end(), 0.0);
  for (std::size_t t0 = 0; t0 < steps; t0 += kStepsPerPass) {
    const std::size_t pass_steps = std::min(kStepsPerPass, steps - t0);
    for (int g = 0; g < kGroups; ++g) {
      for (int i0 = 0; i0 < n; i0 += kRows) {
        for (int j0 = 0; j0 < n; j0 += kColumns) {
          Doubles acc[kRows][kColumns];
          for (int r = 0; r < kRows; ++r) {
            for (int c = 0; c < kColumns; ++c) {
              const std::size_t cell = static_cast<std::size_t>((i0 + r) * n + j0 + c) * kLanes;
              // (An if, not `?:`: a conditional between the Stored lvalue and a Doubles loses
              // aligned(8), and the load then assumes 32-byte alignment.)
              if (t0 > 0 && i0 + r < n && j0 + c < n) {
                acc[r][c] = lane_simd::in_memory<kWidth>(xi + cell + g * kWidth);
              } else {
                acc[r][c] = zero;
              }
            }
          }
          add_outer_products<kWidth, kRows, kColumns>(alpha + t0 * slab, w + t0 * slab, slab,
                                                      pass_steps, i0, j0, g, acc);
          for (int r = 0; r < kRows && i0 + r < n; ++r) {
            for (int c = 0; c < kColumns && j0 + c < n; ++c) {
              const std::size_t cell = static_cast<std::size_t>((i0 + r) * n + j0 + c) * kLanes;
              lane_simd::in_memory<kWidth>(xi + cell + g * kWidth) = acc[r][c];
            }
          }
        }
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
