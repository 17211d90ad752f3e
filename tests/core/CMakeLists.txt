# Unit and property tests of libaugur-core.
include(GoogleTest)
# gtest_discover_tests flattens a list given to PROPERTIES, so the area label is set per directory.
set_property(DIRECTORY APPEND PROPERTY LABELS core)
set(AUGUR_CORE_TESTS
  hmm_test
  forward_filter_test
  algorithms_test
  forward_lanes_test
  posterior_lanes_test
  baum_welch_test
  thread_pool_test
  reference_test
  recognizer_test
  model_test
  json_numbers_test
  normalizer_test
  numerics_test
  track_encoder_test
  mirror_test
  density_hmm_test
  density_lanes_test
  density_mixture_test
  density_reference_test
  density_training_test
  density_normalizer_test)
foreach(test_name IN LISTS AUGUR_CORE_TESTS)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${test_name}.cpp)
    add_executable(${test_name} ${test_name}.cpp)
    target_link_libraries(${test_name} PRIVATE augur::core GTest::gtest_main GTest::gmock)
    target_compile_definitions(${test_name} PRIVATE AUGUR_TEST_DATA_DIR="${AUGUR_TEST_DATA_DIR}")
    augur_strict_warnings(${test_name})
    # One precompiled gtest/Eigen/json header serves every core test (same flags throughout).
    if(NOT DEFINED augur_core_test_pch)
      set(augur_core_test_pch ${test_name})
      target_precompile_headers(${test_name} PRIVATE <gtest/gtest.h> <gmock/gmock.h>
                                <nlohmann/json.hpp> <Eigen/Core>)
    else()
      target_precompile_headers(${test_name} REUSE_FROM ${augur_core_test_pch})
    endif()
    gtest_discover_tests(${test_name} PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
  endif()
endforeach()

# The discrete lane kernel's builds against the filter (private header).
target_include_directories(forward_lanes_test PRIVATE ${PROJECT_SOURCE_DIR}/core/src)
# The lane E-step's builds against posteriors(), and Baum-Welch on both paths (private headers).
target_include_directories(posterior_lanes_test PRIVATE ${PROJECT_SOURCE_DIR}/core/src)
# The pool against the batch functions, and their private order of sequences (batch_work.hpp).
target_include_directories(thread_pool_test PRIVATE ${PROJECT_SOURCE_DIR}/core/src)
# A white-box test of the density forward step's private exponential.
target_include_directories(density_hmm_test PRIVATE ${PROJECT_SOURCE_DIR}/core/src)
# Bit-identity of the density step and lane kernel against a frozen copy of the step (private
# headers; built like core, without FMA contraction).
target_include_directories(density_lanes_test PRIVATE ${PROJECT_SOURCE_DIR}/core/src)
target_compile_options(density_lanes_test PRIVATE -ffp-contract=off)
# The mixture step against long double log space (reads the frozen reference's step count).
target_include_directories(density_mixture_test PRIVATE ${PROJECT_SOURCE_DIR}/core/src)
target_compile_options(density_mixture_test PRIVATE -ffp-contract=off)

target_compile_definitions(mirror_test PRIVATE AUGUR_SHIPPED_MODELS_DIR="${PROJECT_SOURCE_DIR}/plugins/models")

# The shipped JSON Schema stays true: it accepts the valid models and rejects the invalid ones.
find_program(DEBIAN_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(DEBIAN_PYTHON3)
  add_test(NAME schema.AcceptsValidRejectsInvalid
           COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/schema_test.py
                   ${PROJECT_SOURCE_DIR}/schemas/behavior-model.schema.json ${AUGUR_TEST_DATA_DIR}/models
                   ${PROJECT_SOURCE_DIR}/plugins/models/heading_change ${PROJECT_SOURCE_DIR}/plugins/models/turn_leg_ratio
                   ${PROJECT_SOURCE_DIR}/plugins/models/track_features)
  set_tests_properties(schema.AcceptsValidRejectsInvalid PROPERTIES LABELS "unit;core")
endif()
