# libaugur-core: HMM math, recognisers, encoders and the model JSON codec.
# Depends on Eigen and nlohmann-json only: no DDS, no filesystem watching, and no threads of its
# own beyond a batch call's (ThreadPool: the caller's, or one made for that call and joined).
set(AUGUR_CORE_SOURCES
  src/error.cpp
  src/hmm.cpp
  src/density_hmm.cpp
  src/density_algorithms.cpp
  src/density_lanes.cpp
  src/symbol_checks.cpp
  src/forward_step.cpp
  src/posteriors.cpp
  src/forward_filter.cpp
  src/forward_lanes.cpp
  src/posterior_lanes.cpp
  src/algorithms.cpp
  src/baum_welch.cpp
  src/thread_pool.cpp
  src/density_training.cpp
  src/normalizer.cpp
  src/density_normalizer.cpp
  src/recognizer.cpp
  src/encoder.cpp
  src/mirror.cpp
  src/track_encoder.cpp
  src/feature_encoder.cpp
  src/json_numbers.cpp
  src/json_fields.cpp
  src/json_reader.cpp
  src/model.cpp)
# Files still being written by parallel work are skipped until they exist.
foreach(source IN LISTS AUGUR_CORE_SOURCES)
  if(NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${source})
    list(REMOVE_ITEM AUGUR_CORE_SOURCES ${source})
  endif()
endforeach()
add_library(augur_core ${AUGUR_CORE_SOURCES})
add_library(augur::core ALIAS augur_core)
target_include_directories(augur_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(augur_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json PRIVATE Threads::Threads)
set_target_properties(augur_core PROPERTIES OUTPUT_NAME augur-core EXPORT_NAME core)
augur_strict_warnings(augur_core)
# Online, batch and lane-interleaved scoring must stay bit-identical: never fuse a*b+c into an
# FMA (GCC's default -ffp-contract=fast would, in the AVX-512 clone of the lane kernel). This flag,
# for every core source, is the only place that says so (no #pragma GCC optimize, which clang
# ignores).
target_compile_options(augur_core PRIVATE -ffp-contract=off)
if(AUGUR_FUZZ)
  # Clang's UBSan takes minutes over the lane kernels' instantiations (posterior_lanes.cpp: 203
  # CPU-s with it, 41 without), most of the fuzz preset's build. The fuzz preset keeps ASan and
  # coverage there; the asan preset runs these kernels under GCC's UBSan in every core test.
  set_source_files_properties(src/posterior_lanes.cpp src/forward_lanes.cpp
    PROPERTIES COMPILE_OPTIONS -fno-sanitize=undefined)
endif()
