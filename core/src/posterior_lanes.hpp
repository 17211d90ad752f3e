// posterior_lanes.hpp (private): Baum-Welch's E-step (forward-backward, γ and ξ counts) for 16
// independent sequences at once, one per SIMD lane.
#pragma once

#include <vector>

#include "forward_lanes.hpp"
#include "forward_step.hpp"
#include "lane_simd.hpp"

namespace augur::detail {

/// One block's expected counts. Lane by lane, unweighted, state-major with the kForwardLanes
/// lanes of one cell side by side (cell c of lane l at [c * kForwardLanes + l]), for the caller to
/// weight and sum over the lanes it keeps (64-byte aligned, like all lane storage):
struct LaneCounts {
  lane_simd::LaneBuffer pi;             // γ_1(i), cell i
  lane_simd::LaneBuffer A_numerator;    // Σ_{t<T} ξ_t(i, j), cell i*N + j
  lane_simd::LaneBuffer A_denominator;  // Σ_{t<T} γ_t(i), cell i
  lane_simd::LaneBuffer B_denominator;  // Σ_t γ_t(i), cell i
  /// Already summed over the usable lanes (neither flagged, impossible, empty nor of weight 0),
  /// weighted: Σ_l weight_l Σ_{t: O_t = k} γ_t(i) at [k * N + i].
  lane_simd::LaneBuffer B_numerator;
  double log_p[kForwardLanes];       // log P(O | λ): −inf impossible, 0 empty
  bool out_of_range[kForwardLanes];  // the lane left the linear range: its counts are unusable
};

/// Scratch space of posterior_lanes(), reused across blocks.
struct LaneWork {
  lane_simd::LaneBuffer storage;
};

/// Forward-backward over up to kForwardLanes sequences (`lanes[0..used)`, of any lengths, with
/// weights[0..used) for B_numerator) in SIMD lanes (Rabiner 1989, eqs. 18-27 and 37, scaled as in
/// section V.A), with the rules of posteriors(): the forward pass is that of forward_lanes() (so
/// log_p[l] has the bits of log_likelihood()), β̂_t(i) is set to 0 where α̂_t(i) = 0, and a lane
/// whose α̂ leaves the linear range (or any lane, when the model's first step is not safe) is
/// flagged in out_of_range: the caller then runs posteriors() on it, which works in log space.
/// The counts of an impossible or flagged lane are unspecified. With
/// w_t(j) = b_j(O_{t+1}) β̂_{t+1}(j) / c_{t+1}, the backward pass is β̂_t(i) = Σ_j a_ij w_t(j) and
/// Σ_t ξ_t(i, j) = a_ij Σ_t α̂_t(i) w_t(j): the counts agree with posteriors()' to rounding (about
/// 1e-15 relative), not bit for bit.
/// @pre every symbol is in [0, M), used ≤ kForwardLanes. The build for the best instruction set
/// this CPU has (chosen once).
void posterior_lanes(const ForwardTables& tables, const SymbolSpan* lanes, int used,
                     const double* weights, LaneWork& work, LaneCounts& counts);

/// One build of the kernel, for tests and benchmarks (run it only where cpu_runs(build)). Every
/// build gives the same bits.
using PosteriorLaneKernel = void (*)(const ForwardTables&, const SymbolSpan*, int, const double*,
                                     LaneWork&, LaneCounts&);
PosteriorLaneKernel posterior_lanes_build(LaneBuild build);

}  // namespace augur::detail
