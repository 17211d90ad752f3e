# Google Benchmark cases for libaugur-core, and the GHMM side-by-side driver (bench/compare-ghmm).
add_executable(augur_core_bench core_bench.cpp)
target_link_libraries(augur_core_bench PRIVATE augur::core benchmark::benchmark)
augur_strict_warnings(augur_core_bench)
# The 8-lane forward kernel (core/src/forward_lanes.cpp) is benchmarked on its own as well; until
# libaugur-core compiles it, the benchmark compiles it itself.
get_target_property(augur_core_sources augur_core SOURCES)
if(NOT "src/forward_lanes.cpp" IN_LIST augur_core_sources)
  target_sources(augur_core_bench PRIVATE ${PROJECT_SOURCE_DIR}/core/src/forward_lanes.cpp)
endif()
target_include_directories(augur_core_bench PRIVATE ${PROJECT_SOURCE_DIR}/core/src)

# The GHMM comparison is built only where Debian's libghmm-dev is installed.
find_path(GHMM_INCLUDE_DIR ghmm/model.h)
find_library(GHMM_LIBRARY NAMES ghmm)
if(GHMM_INCLUDE_DIR AND GHMM_LIBRARY)
  add_executable(augur_compare_ghmm compare_ghmm.cpp clapack_stubs.c)
  target_include_directories(augur_compare_ghmm SYSTEM PRIVATE ${GHMM_INCLUDE_DIR})
  target_link_libraries(augur_compare_ghmm PRIVATE augur::core ${GHMM_LIBRARY})
  augur_strict_warnings(augur_compare_ghmm)
  # Also time the 8-lane forward kernel alone (reported on stderr) while log_likelihoods does
  # not use it yet.
  target_include_directories(augur_compare_ghmm PRIVATE ${PROJECT_SOURCE_DIR}/core/src)
  target_compile_definitions(augur_compare_ghmm PRIVATE AUGUR_COMPARE_FORWARD_LANES)
  if(NOT "src/forward_lanes.cpp" IN_LIST augur_core_sources)
    target_sources(augur_compare_ghmm PRIVATE ${PROJECT_SOURCE_DIR}/core/src/forward_lanes.cpp)
  endif()
else()
  message(STATUS "GHMM (libghmm-dev) not found: bench/compare-ghmm is not built")
endif()
