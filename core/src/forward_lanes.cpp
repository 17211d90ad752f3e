// forward_lanes.cpp: the 8-lane interleaved forward kernel for batch scoring (see
// forward_lanes.hpp).
#include "forward_lanes.hpp"

// Bit-identity with the scalar kernel forbids fusing a*b+c into one FMA (the AVX-512 clone
// would otherwise be allowed to). core/CMakeLists.txt should also pass -ffp-contract=off.
#pragma GCC optimize("fp-contract=off")

#include <algorithm>
#include <array>
#include <cstddef>
#include <limits>
#include <memory>
#include <vector>

#include "augur/core/forward_filter.hpp"

namespace augur::detail {
namespace {

/// Eight doubles, one per lane (GCC/Clang vector extension: one zmm with AVX-512, two ymm with
/// AVX2, four xmm otherwise). Element-wise arithmetic only, so each lane sees scalar IEEE ops.
/// The type claims only 8-byte alignment: GCC caps a vector type's alignment at what the target
/// of each function supports (16 bytes in the SSE2 clone, 64 in the AVX-512 one), so no single
/// alignof is right for every clone; the storage is 64-byte aligned anyway, and unaligned vector
/// moves on aligned data cost nothing. may_alias: the vectors live in a std::vector<double>.
typedef double Lanes
    __attribute__((vector_size(kForwardLanes * sizeof(double)), aligned(8), may_alias));
constexpr std::size_t kLanesAlignment = 64;

/// `count` Lanes in `buffer`, 64-byte aligned.
Lanes* lanes_storage(std::vector<double>& buffer, std::size_t count) {
  buffer.assign(count * kForwardLanes + kLanesAlignment / sizeof(double), 0.0);
  void* start = buffer.data();
  std::size_t space = buffer.size() * sizeof(double);
  return static_cast<Lanes*>(std::align(kLanesAlignment, count * sizeof(Lanes), start, space));
}
static_assert(kForwardLanes == 8, "Lanes holds 8 doubles");

}  // namespace

__attribute__((target_clones("avx512f", "avx2", "default"))) void forward_lanes(
    const ForwardTables& tables, const SymbolSpan* lanes, int used, double* results,
    bool* out_of_range) {
  const int n = tables.num_states;
  // alpha, next and the emission column b_j(O_t) of each lane, N vectors each, 64-byte aligned.
  std::vector<double> buffer;
  Lanes* alpha = lanes_storage(buffer, static_cast<std::size_t>(3 * n));
  Lanes* next = alpha + n;
  Lanes* emission = next + n;

  std::array<std::size_t, kForwardLanes> length{};
  std::size_t longest = 0;
  for (int l = 0; l < used; ++l) {
    length[l] = lanes[l].length;
    longest = std::max(longest, length[l]);
  }
  std::array<ScaleAccumulator, kForwardLanes> log_scale{};
  std::array<bool, kForwardLanes> impossible{};
  for (int l = 0; l < used; ++l) out_of_range[l] = !tables.first_step_safe && length[l] > 0;
  const double* at = tables.AT_padded.data();  // column j of A is contiguous: at[j*P + i]
  const int stride = tables.padded_states;
  const Lanes zero = {};
  const Lanes one = zero + 1.0;
  const Lanes infinity = zero + std::numeric_limits<double>::infinity();

  for (std::size_t t = 0; t < longest; ++t) {
    // Gather b_j(O_t) lane by lane; a lane past its end (or unused) reads symbol 0, harmlessly.
    std::array<const double*, kForwardLanes> column{};
    for (int l = 0; l < kForwardLanes; ++l) {
      column[l] = tables.emission(l < used && t < length[l] ? lanes[l].symbols[t] : 0);
    }
    for (int j = 0; j < n; ++j) {
      emission[j] = Lanes{column[0][j], column[1][j], column[2][j], column[3][j],
                          column[4][j], column[5][j], column[6][j], column[7][j]};
    }
    if (t == 0) {
      for (int j = 0; j < n; ++j) next[j] = tables.pi[j] * emission[j];  // eq. 19
    } else {
      for (int j = 0; j < n; ++j) {  // eq. 20: [Σ_i α̂_t(i) a_ij] b_j(O_{t+1}), i in order
        Lanes sum = zero;
        const double* a_column = at + j * stride;
        for (int i = 0; i < n; ++i) sum += alpha[i] * a_column[i];
        next[j] = sum * emission[j];
      }
    }
    Lanes scale = zero;
    for (int j = 0; j < n; ++j) scale += next[j];
    const Lanes inverse = scale > zero ? one / scale : one;
    Lanes smallest = infinity;  // the smallest positive α̂_t(j) of each lane
    for (int j = 0; j < n; ++j) {
      next[j] *= inverse;
      const Lanes positive = next[j] > zero ? next[j] : infinity;
      smallest = positive < smallest ? positive : smallest;
    }
    for (int l = 0; l < used; ++l) {
      if (t >= length[l] || impossible[l]) continue;
      if (scale[l] > 0.0) {
        log_scale[l].add(scale[l]);
        // The next step needs α̂_t in the safe range (as in ForwardFilter::observe).
        if (t + 1 < length[l] && smallest[l] < tables.alpha_floor) out_of_range[l] = true;
      } else {
        impossible[l] = true;
      }
    }
    std::swap(alpha, next);
  }
  for (int l = 0; l < used; ++l) {
    if (length[l] == 0) {
      results[l] = 0.0;
    } else {
      results[l] = impossible[l] ? -std::numeric_limits<double>::infinity() : log_scale[l].total();
    }
  }
}

}  // namespace augur::detail
