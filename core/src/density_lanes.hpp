// density_lanes.hpp (private): batch scoring of DensityHmm feature sequences several at a time,
// one sequence per SIMD lane, bit-identical to DensityForwardFilter.
#pragma once

#include <atomic>
#include <cstddef>
#include <vector>

#include "augur/core/density_algorithms.hpp"
#include "augur/core/density_hmm.hpp"

namespace augur::detail {

/// Sequences in flight at once in density_lanes(): two vectors of four doubles per state with
/// AVX2, four pairs otherwise.
inline constexpr int kDensityLanes = 8;

/// Scores sequences[s] into results[s] for every s it takes from `next` (next++ until it passes
/// the end; workers on other threads may share the counter), kDensityLanes at a time.
///
/// Each lane holds one sequence; α̂, the log-densities and b̃ are stored state-major with the
/// lanes of one state side by side, so every operation of DensityForwardFilter::add's linear step
/// (densities, largest log-density, exponentials, Σ_i α̂(i) a_ij, scale, normalisation) is one
/// vector operation across the lanes, the same IEEE operations in the same order per lane (no
/// FMA, no reassociation; log-sum-exp over K > 1 components and log c_t go through the same
/// libm calls). A lane whose sequence ends, or turns impossible, takes the next sequence at once,
/// so lanes of different lengths never wait for each other. A lane whose next step would not be
/// linear (a product below 1e-280: the filter steps in log space) is handed to a
/// DensityForwardFilter in its exact state (DensityLaneResume), which finishes that sequence; so
/// does every lane once no sequence is left to take and at most kDensityTailLanes are still
/// running (scoring them one at a time is then cheaper). Either way each result has the bits
/// DensityForwardFilter gives that sequence alone: -inf for an impossible one, 0 for an empty one.
/// @pre every sequence has been checked (check_features: D columns, finite values).
void density_lanes(const DensityHmm& hmm, const std::vector<FeatureSequence>& sequences,
                   std::atomic<std::size_t>& next, double* results);

/// Lanes still running, with no sequence left to take, that density_lanes() finishes with the
/// filter rather than with vector steps.
inline constexpr int kDensityTailLanes = 2;

/// Puts a DensityForwardFilter into the state a lane reached after `length` >= 1 linear steps,
/// so that it continues that sequence exactly as if it had run those steps itself.
struct DensityLaneResume {
  /// alpha[j * stride] = α̂_t(j).
  static void resume(DensityForwardFilter& filter, const double* alpha, std::size_t stride,
                     double alpha_min, double log_scale, std::size_t length);
};

}  // namespace augur::detail
