# Fuzz targets (libFuzzer). Each target is one LLVMFuzzerTestOneInput in <name>_fuzz.cpp with a
# seed corpus in corpus/<name>/ and the inputs that once crashed it in regressions/<name>/
# (a crash found by the fuzzer is copied there, so that every build replays it from then on).
#
# - With AUGUR_FUZZ (the "fuzz" preset: clang, -fsanitize=fuzzer,address,undefined) each target
#   is a libFuzzer binary, and ctest runs each for AUGUR_FUZZ_SMOKE_SECONDS (label "fuzz").
#   tests/fuzz/run-long runs them for as long as asked.
# - In every other build the same sources link replay_main.cpp instead: ctest replays the corpus
#   and the regressions through them (label "unit"), under ASan in the asan preset.
set(AUGUR_FUZZ_SMOKE_SECONDS 15 CACHE STRING "seconds of libFuzzer per target in the ctest smoke run")
set(fuzz_corpus ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
set(fuzz_regressions ${CMAKE_CURRENT_SOURCE_DIR}/regressions)
# The simulator's loaders are compiled into their targets: the fuzz build has no Simbody.
set(sim_loader_sources
  ${PROJECT_SOURCE_DIR}/simulator/src/geometry.cpp
  ${PROJECT_SOURCE_DIR}/simulator/src/world.cpp
  ${PROJECT_SOURCE_DIR}/simulator/src/config.cpp)

function(augur_fuzz_target name)
  cmake_parse_arguments(arg "" "" "SOURCES;LIBRARIES;INCLUDES" ${ARGN})
  set(target fuzz_${name})
  if(AUGUR_FUZZ)
    add_executable(${target} ${name}_fuzz.cpp ${arg_SOURCES})
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(${target} ${name}_fuzz.cpp replay_main.cpp ${arg_SOURCES})
  endif()
  target_link_libraries(${target} PRIVATE ${arg_LIBRARIES})
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${arg_INCLUDES})
  augur_strict_warnings(${target})
  set(inputs ${fuzz_corpus}/${name})
  if(IS_DIRECTORY ${fuzz_regressions}/${name})
    list(APPEND inputs ${fuzz_regressions}/${name})
  endif()
  if(AUGUR_FUZZ)
    set(work ${CMAKE_CURRENT_BINARY_DIR}/work/${name})
    file(MAKE_DIRECTORY ${work})
    # New inputs go to the build tree's work corpus, never into the source tree.
    add_test(NAME fuzz_smoke.${name}
      COMMAND ${target} -max_total_time=${AUGUR_FUZZ_SMOKE_SECONDS} -timeout=10 -rss_limit_mb=1024
              -print_final_stats=1 ${work} ${inputs})
    set_tests_properties(fuzz_smoke.${name} PROPERTIES LABELS "fuzz"
      TIMEOUT 300)
  else()
    add_test(NAME fuzz_replay.${name} COMMAND ${target} ${inputs})
    set_tests_properties(fuzz_replay.${name} PROPERTIES LABELS "unit")
  endif()
endfunction()

augur_fuzz_target(model_loader LIBRARIES augur::core)
augur_fuzz_target(heading_encoder LIBRARIES augur::core)
if(AUGUR_FUZZ)
  augur_fuzz_target(sim_world SOURCES ${sim_loader_sources} LIBRARIES nlohmann_json::nlohmann_json Eigen3::Eigen
    INCLUDES ${PROJECT_SOURCE_DIR}/simulator/include)
  augur_fuzz_target(sim_config SOURCES ${sim_loader_sources} LIBRARIES nlohmann_json::nlohmann_json Eigen3::Eigen
    INCLUDES ${PROJECT_SOURCE_DIR}/simulator/include)
elseif(TARGET augur::sim)
  augur_fuzz_target(sim_world LIBRARIES augur::sim)
  augur_fuzz_target(sim_config LIBRARIES augur::sim)
endif()
# augurd's handler of incoming samples and of the control requests that run on a shard, its
# request dispatcher, its detections path, its reader of serialized track frames, and the
# registry's checks on plugin descriptors.
if(TARGET augur::server)
  augur_fuzz_target(shard LIBRARIES augur::server)
  augur_fuzz_target(control_service LIBRARIES augur::server)
  augur_fuzz_target(spotter LIBRARIES augur::server)
  augur_fuzz_target(track_frame_cdr LIBRARIES augur::server)
  augur_fuzz_target(plugin_descriptor LIBRARIES augur::registry
    INCLUDES ${PROJECT_SOURCE_DIR}/server/registry/src ${PROJECT_SOURCE_DIR}/plugins/include)
endif()
# The CLI's readers of track files and JSON Lines recordings (compiled in where the build has no
# CLI, as the fuzz preset has not).
set(cli_reader_sources
  ${PROJECT_SOURCE_DIR}/clients/track_files.cpp
  ${PROJECT_SOURCE_DIR}/clients/recording_lines.cpp)
if(TARGET augur::cli_support)
  augur_fuzz_target(track_file LIBRARIES augur::cli_support)
  augur_fuzz_target(recording LIBRARIES augur::cli_support augur::dds)
elseif(TARGET augur::dds)
  augur_fuzz_target(track_file SOURCES ${cli_reader_sources} LIBRARIES augur::core
    INCLUDES ${PROJECT_SOURCE_DIR}/clients)
  augur_fuzz_target(recording SOURCES ${cli_reader_sources} LIBRARIES augur::core augur::dds
    INCLUDES ${PROJECT_SOURCE_DIR}/clients)
endif()
