# Unit and property tests of libaugur-core.
include(GoogleTest)
# gtest_discover_tests flattens a list given to PROPERTIES, so the area label is set per directory.
set_property(DIRECTORY APPEND PROPERTY LABELS core)
# One binary, compiled in unity batches: the gtest, Eigen and json templates are compiled once
# per batch rather than once per file (cmake/AugurUnityBuild.cmake). ctest still runs each test
# case in its own process.
add_executable(augur_core_unit_test
  hmm_test.cpp
  forward_filter_test.cpp
  algorithms_test.cpp
  forward_lanes_test.cpp
  posterior_lanes_test.cpp
  baum_welch_test.cpp
  thread_pool_test.cpp
  reference_test.cpp
  recognizer_test.cpp
  model_test.cpp
  json_numbers_test.cpp
  normalizer_test.cpp
  numerics_test.cpp
  track_encoder_test.cpp
  mirror_test.cpp
  density_hmm_test.cpp
  density_lanes_test.cpp
  density_mixture_test.cpp
  density_reference_test.cpp
  density_training_test.cpp
  density_normalizer_test.cpp
  forward_filter_bank_test.cpp)
target_link_libraries(augur_core_unit_test PRIVATE augur::core GTest::gtest_main GTest::gmock)
target_compile_definitions(augur_core_unit_test PRIVATE AUGUR_TEST_DATA_DIR="${AUGUR_TEST_DATA_DIR}"
  AUGUR_SHIPPED_MODELS_DIR="${PROJECT_SOURCE_DIR}/plugins/models")
# White-box tests reach core's private headers: the lane kernels against the filter and
# posteriors(), the pool's order of sequences (batch_work.hpp), the density step's exponential.
target_include_directories(augur_core_unit_test PRIVATE ${PROJECT_SOURCE_DIR}/core/src)
# Built like core, without FMA contraction: the density tests hold the lane kernel bit-identical
# to a frozen copy of the step compiled here.
target_compile_options(augur_core_unit_test PRIVATE -ffp-contract=off)
augur_strict_warnings(augur_core_unit_test)
augur_unity_build(augur_core_unit_test)
gtest_discover_tests(augur_core_unit_test PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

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
