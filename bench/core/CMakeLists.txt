# Google Benchmark cases for libaugur-core, and the GHMM side-by-side driver (bench/compare-ghmm).
add_executable(augur_core_bench core_bench.cpp)
target_link_libraries(augur_core_bench PRIVATE augur::core benchmark::benchmark)
augur_strict_warnings(augur_core_bench)
# BM_ForwardLanesKernel and BM_PosteriorLanesKernel call each build of the lane kernels
# (core/src/forward_lanes.hpp, posterior_lanes.hpp).
target_include_directories(augur_core_bench PRIVATE ${PROJECT_SOURCE_DIR}/core/src)

# Density HMMs (Gaussian emissions): the online step and batch scoring.
add_executable(augur_density_bench density_bench.cpp)
target_link_libraries(augur_density_bench PRIVATE augur::core benchmark::benchmark)
augur_strict_warnings(augur_density_bench)
# BM_DensityOnlineStepFrozen times the step as it was (tests/core/density_filter_reference.hpp,
# which reads core's private tables), built like core: no FMA contraction.
target_include_directories(augur_density_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/core
                                                       ${PROJECT_SOURCE_DIR}/core/src)
target_compile_options(augur_density_bench PRIVATE -ffp-contract=off)
# The same on a model and sequences read from files, for bench/core/density_vs_pomegranate.py.
add_executable(augur_density_timing density_timing.cpp)
target_link_libraries(augur_density_timing PRIVATE augur::core)
augur_strict_warnings(augur_density_timing)

# How often the normaliser search stays inexact on random models (a table for the docs).
add_executable(augur_normalizer_exactness normalizer_exactness.cpp)
target_link_libraries(augur_normalizer_exactness PRIVATE augur::core)
augur_strict_warnings(augur_normalizer_exactness)

# The GHMM comparison is built only where Debian's libghmm-dev is installed.
find_path(GHMM_INCLUDE_DIR ghmm/model.h)
find_library(GHMM_LIBRARY NAMES ghmm)
if(GHMM_INCLUDE_DIR AND GHMM_LIBRARY)
  add_executable(augur_compare_ghmm compare_ghmm.cpp clapack_stubs.c)
  target_include_directories(augur_compare_ghmm SYSTEM PRIVATE ${GHMM_INCLUDE_DIR})
  target_link_libraries(augur_compare_ghmm PRIVATE augur::core ${GHMM_LIBRARY})
  augur_strict_warnings(augur_compare_ghmm)
else()
  message(STATUS "GHMM (libghmm-dev) not found: bench/compare-ghmm is not built")
endif()

# Baum-Welch's trained parameters in hex, to diff two builds of core bit for bit.
add_executable(augur_baum_welch_bits baum_welch_bits.cpp)
target_link_libraries(augur_baum_welch_bits PRIVATE augur::core)
augur_strict_warnings(augur_baum_welch_bits)
