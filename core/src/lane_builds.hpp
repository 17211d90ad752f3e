// lane_builds.hpp (private): the instruction sets the lane kernels are built for, which of them
// this CPU can run, and the best of those (what forward_lanes() and posterior_lanes() run).
#pragma once

#include <utility>
#include <vector>

namespace augur::detail {

/// One build of a lane kernel, each at its instruction set's register width (lane_simd.hpp).
enum class LaneBuild { baseline, avx2, avx512 };

/// Every build, baseline first.
inline constexpr LaneBuild kLaneBuilds[] = {LaneBuild::baseline, LaneBuild::avx2,
                                            LaneBuild::avx512};

inline const char* lane_build_name(LaneBuild build) {
  switch (build) {
    case LaneBuild::avx2:
      return "avx2";
    case LaneBuild::avx512:
      return "avx512";
    default:
      return "baseline";
  }
}

/// Whether this CPU has the instruction set of `build`.
inline bool cpu_runs(LaneBuild build) {
  __builtin_cpu_init();
  switch (build) {
    case LaneBuild::avx2:
      return __builtin_cpu_supports("avx2");
    case LaneBuild::avx512:
      return __builtin_cpu_supports("avx512f");
    default:
      return true;
  }
}

/// The widest build this CPU runs.
inline LaneBuild best_lane_build() {
  if (cpu_runs(LaneBuild::avx512)) return LaneBuild::avx512;
  if (cpu_runs(LaneBuild::avx2)) return LaneBuild::avx2;
  return LaneBuild::baseline;
}

/// (name, kernel) of every build this CPU runs, baseline first, from a kernel's
/// `*_lanes_build` accessor: for tests and benchmarks that compare the builds.
template <class Kernel>
std::vector<std::pair<const char*, Kernel>> runnable_builds(Kernel (*kernel_of)(LaneBuild)) {
  std::vector<std::pair<const char*, Kernel>> builds;
  for (const LaneBuild build : kLaneBuilds) {
    if (cpu_runs(build)) builds.emplace_back(lane_build_name(build), kernel_of(build));
  }
  return builds;
}

}  // namespace augur::detail
