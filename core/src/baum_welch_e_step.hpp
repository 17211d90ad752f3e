// baum_welch_e_step.hpp (private): discrete Baum-Welch with a chosen E-step kernel, so that tests
// and benchmarks can run the scalar path (the lane path's fallback and oracle) beside the lane
// path that baum_welch() uses.
#pragma once

#include <vector>

#include "augur/core/baum_welch.hpp"

namespace augur::detail {

/// How the E-step runs its forward-backward passes.
enum class EStepKernel {
  /// 16 sequences at once in SIMD lanes (posterior_lanes()), longest first; a lane that leaves
  /// the linear range is redone by posteriors(). What baum_welch() uses.
  lanes,
  /// One sequence at a time through posteriors(), in index order.
  scalar,
};

/// baum_welch() with the given E-step kernel.
BaumWelchResult baum_welch_using(EStepKernel kernel, const Hmm& initial,
                                 const std::vector<Sequence>& sequences,
                                 const BaumWelchOptions& options);

}  // namespace augur::detail
