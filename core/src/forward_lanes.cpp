// forward_lanes.cpp: the 16-lane interleaved forward kernel for batch scoring (see
// forward_lanes.hpp), built once per instruction set at its own vector width and chosen at run
// time.
#include "forward_lanes.hpp"

// Bit-identity with the scalar kernel forbids fusing a*b+c into one FMA (the AVX2 and AVX-512
// builds would otherwise be allowed to): core/CMakeLists.txt builds core with -ffp-contract=off.

#include <algorithm>
#include <array>
#include <cmath>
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

/// The kernel at width kWidth for any N: the forward pass of lane_simd::ForwardLanes, α̂ and the
/// next α̂ in turn (state-major: the kLanes doubles of state j at alpha[j*kLanes]), with the
/// closed products in the same allocation.
template <int kWidth>
__attribute__((always_inline)) inline void run_lanes(const ForwardTables& tables,
                                                     const SymbolSpan* lanes, int used,
                                                     double* results, bool* out_of_range) {
  lane_simd::ForwardLanes<kWidth> pass;
  pass.measure(lanes, used);
  const std::size_t cells = static_cast<std::size_t>(tables.num_states) * kLanes;
  lane_simd::LaneBuffer storage(2 * cells + kLanes * pass.longest, 0.0);
  double* alpha = storage.data();
  double* next = alpha + cells;
  pass.start(next + cells);
  for (std::size_t t = 0; t < pass.longest; ++t) {
    pass.step(tables, lanes, used, t, alpha, next, nullptr, nullptr);
    std::swap(alpha, next);
  }
  pass.finish(tables, lanes, used, results, out_of_range);
}

// One build per instruction set, each at its register width, chosen once at run time (every
// build gives the same bits: element-wise IEEE operations in the same order). The AVX2 and
// baseline builds have a kernel per N up to lane_simd::kMaxFixedStates (kFixedAvx2[N - 1], ...);
// the AVX-512 build keeps run_lanes for every N.
template <int kStates>
__attribute__((target("avx2"))) void fixed_lanes_avx2(const ForwardTables& tables,
                                                      const SymbolSpan* lanes, int used,
                                                      double* results, bool* out_of_range) {
  lane_simd::run_fixed_lanes<4, kStates>(tables, lanes, used, results, out_of_range, nullptr);
}

template <int kStates>
void fixed_lanes_baseline(const ForwardTables& tables, const SymbolSpan* lanes, int used,
                          double* results, bool* out_of_range) {
  lane_simd::run_fixed_lanes<2, kStates>(tables, lanes, used, results, out_of_range, nullptr);
}

template <int... kStates>
constexpr std::array<LaneKernel, sizeof...(kStates)> fixed_avx2_kernels(
    std::integer_sequence<int, kStates...>) {
  return {fixed_lanes_avx2<kStates + 1>...};
}
template <int... kStates>
constexpr std::array<LaneKernel, sizeof...(kStates)> fixed_baseline_kernels(
    std::integer_sequence<int, kStates...>) {
  return {fixed_lanes_baseline<kStates + 1>...};
}
constexpr auto kFixedAvx2 =
    fixed_avx2_kernels(std::make_integer_sequence<int, lane_simd::kMaxFixedStates>{});
constexpr auto kFixedBaseline =
    fixed_baseline_kernels(std::make_integer_sequence<int, lane_simd::kMaxFixedStates>{});

__attribute__((target("avx512f"))) void forward_lanes_avx512(const ForwardTables& tables,
                                                             const SymbolSpan* lanes, int used,
                                                             double* results, bool* out_of_range) {
  run_lanes<8>(tables, lanes, used, results, out_of_range);
}

__attribute__((target("avx2"))) void forward_lanes_avx2(const ForwardTables& tables,
                                                        const SymbolSpan* lanes, int used,
                                                        double* results, bool* out_of_range) {
  if (tables.num_states <= lane_simd::kMaxFixedStates) {
    kFixedAvx2[tables.num_states - 1](tables, lanes, used, results, out_of_range);
    return;
  }
  run_lanes<4>(tables, lanes, used, results, out_of_range);
}

void forward_lanes_baseline(const ForwardTables& tables, const SymbolSpan* lanes, int used,
                            double* results, bool* out_of_range) {
  if (tables.num_states <= lane_simd::kMaxFixedStates) {
    kFixedBaseline[tables.num_states - 1](tables, lanes, used, results, out_of_range);
    return;
  }
  run_lanes<2>(tables, lanes, used, results, out_of_range);
}

}  // namespace

LaneKernel forward_lanes_build(LaneBuild build) {
  switch (build) {
    case LaneBuild::avx512:
      return forward_lanes_avx512;
    case LaneBuild::avx2:
      return forward_lanes_avx2;
    default:
      return forward_lanes_baseline;
  }
}

void forward_lanes(const ForwardTables& tables, const SymbolSpan* lanes, int used, double* results,
                   bool* out_of_range) {
  static const LaneKernel kernel = forward_lanes_build(best_lane_build());
  kernel(tables, lanes, used, results, out_of_range);
}

}  // namespace augur::detail
