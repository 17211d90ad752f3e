// forward_lanes.hpp (private): forward scoring of 16 independent sequences at once, one per SIMD
// lane.
#pragma once

#include "forward_step.hpp"
#include "lane_builds.hpp"

namespace augur::detail {

/// Sequences scored together by forward_lanes().
inline constexpr int kForwardLanes = 16;

/// log P(O | λ) of up to kForwardLanes sequences (`lanes[0..used)`, each a span of symbols
/// wherever they are stored), written to results[0..used).
///
/// Lane l holds sequence l; α is stored state-major with the 16 lanes of one state side by side,
/// so every operation of the recursion (Rabiner 1989, eqs. 19-20, scaled as in section V.A) is a
/// few vector operations for all 16 sequences: two registers of 8 with AVX-512, four of 4 with
/// AVX2, eight of 2 otherwise (independent chains in flight together). The AVX2 and baseline
/// builds have a kernel of their own for each N up to kMaxBroadcastStates (16), with α̂ in local
/// vectors, the emissions transposed from padded columns and a_ij read pre-broadcast; larger N, and
/// the AVX-512 build, run the general one (lane_simd::ForwardLanes). Per lane it performs
/// exactly the operations of forward_first / forward_next and ScaleAccumulator, in the same order
/// (no FMA, no reassociation), so each result is bit-identical to scoring that sequence alone. −inf
/// for an impossible sequence, 0 for an empty one. out_of_range[l] is set when lane l needed a step
/// outside the linear range (its α̂ failed normalize()'s check of the state floors, or the model's
/// first step is not safe); its result is then not to be used, and the caller scores that sequence
/// with the filter's steps instead.
/// @pre every symbol is in [0, M) (callers check with check_sequences), used ≤ kForwardLanes.
/// The build for the best instruction set this CPU has (chosen once).
void forward_lanes(const ForwardTables& tables, const SymbolSpan* lanes, int used, double* results,
                   bool* out_of_range);

/// One build of the kernel, for tests and benchmarks (run it only where cpu_runs(build)). Every
/// build gives the same bits.
using LaneKernel = void (*)(const ForwardTables&, const SymbolSpan*, int, double*, bool*);
LaneKernel forward_lanes_build(LaneBuild build);

}  // namespace augur::detail
