# Tests of the plugin ABI, the .so loader, export-plugin and the model registry (real files, real dlopen).
# Labels: unit;plugins (no inotify timing) and system;plugins (watcher, threads, out-of-tree build).
include(GoogleTest)
if(NOT TARGET augur::registry)
  message(STATUS "tests/plugins: skipped (augur::registry is built with the server: AUGUR_BUILD_SERVER=ON)")
  return()
endif()

# --- the test plugins: one source, one variant per defect ---
set(AUGUR_TEST_SO_DIR ${CMAKE_CURRENT_BINARY_DIR}/so)
set(AUGUR_TEST_PLUGINS)
function(augur_test_plugin name)
  augur_add_behavior_plugin(${name} SOURCES test_plugin.c OUTPUT_DIRECTORY ${AUGUR_TEST_SO_DIR})
  target_compile_definitions(${name} PRIVATE ${ARGN})
  augur_strict_warnings(${name})
  set(AUGUR_TEST_PLUGINS ${AUGUR_TEST_PLUGINS} ${name} PARENT_SCOPE)
endfunction()
augur_test_plugin(tp_versioned_v1 TP_NAME="versioned" TP_VERSION=1)
augur_test_plugin(tp_versioned_v2 TP_NAME="versioned" TP_VERSION=2)
augur_test_plugin(tp_versioned_v3 TP_NAME="versioned" TP_VERSION=3)
augur_test_plugin(tp_with_hmm TP_NAME="hmm_plugin" TP_WITH_HMM)
augur_test_plugin(tp_good_normalizer TP_NAME="normalized" TP_GOOD_NORMALIZER)
augur_test_plugin(tp_bad_normalizer TP_NAME="normalized" TP_BAD_NORMALIZER)
augur_test_plugin(tp_bad_major TP_BAD_MAJOR)
augur_test_plugin(tp_small_struct TP_SMALL_STRUCT)
augur_test_plugin(tp_null_observe TP_NULL_OBSERVE)
augur_test_plugin(tp_no_entry TP_NO_ENTRY)
augur_test_plugin(tp_bad_dims TP_BAD_DIMS)
augur_test_plugin(tp_bad_m TP_BAD_M)
# ABI 1.1: plugins of feature vectors, good and defective.
augur_test_plugin(tp_features TP_NAME="features" TP_FEATURES)
augur_test_plugin(tp_density TP_NAME="density_plugin" TP_DENSITY)
augur_test_plugin(tp_density_good_normalizer TP_NAME="density_normalized" TP_DENSITY_GOOD_NORMALIZER)
augur_test_plugin(tp_density_bad_normalizer TP_NAME="density_normalized" TP_DENSITY_BAD_NORMALIZER)
augur_test_plugin(tp_features_null_observe TP_FEATURES_NULL_OBSERVE)
augur_test_plugin(tp_features_bad_dim TP_FEATURES_BAD_DIM)
augur_test_plugin(tp_features_with_m TP_FEATURES_WITH_M)
augur_test_plugin(tp_features_with_hmm TP_FEATURES_WITH_HMM)
augur_test_plugin(tp_observe_features_only TP_OBSERVE_FEATURES_ONLY)
augur_test_plugin(tp_density_bad_dims TP_DENSITY_BAD_DIMS)
augur_test_plugin(tp_density_bad_weights TP_DENSITY_BAD_WEIGHTS)
# An old plugin: built against ABI 1.0's plugin.h, frozen in abi_1_0/, ahead of the current one.
augur_test_plugin(tp_abi_1_0 TP_NAME="old_abi" TP_ABI_1_0)
# A twin of the raw-sample example plugin under another name: two raw models at once (tests/server).
augur_add_behavior_plugin(square_cdhmm_twin
  SOURCES ${PROJECT_SOURCE_DIR}/plugins/examples/turn_angle_cdhmm/turn_angle_cdhmm.c
  OUTPUT_DIRECTORY ${AUGUR_TEST_SO_DIR})
target_compile_definitions(square_cdhmm_twin PRIVATE CDHMM_MODEL_NAME="square_cdhmm_twin")
augur_strict_warnings(square_cdhmm_twin)
# A slow but working model (500 µs per symbol), for augurd's overload test (tests/server).
augur_test_plugin(tp_slow TP_NAME="slow" TP_SLOW_US=500)
target_include_directories(tp_abi_1_0 BEFORE PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/abi_1_0)

# Exported plugins of three HMMs (one with structural zeros, one scored past its normaliser table, one
# with a transition of 1e-300 that core steps over linearly, as the plugin does).
foreach(model sparse_export rand_export tiny_transition_export)
  set(_src ${CMAKE_CURRENT_BINARY_DIR}/exported/${model})
  add_custom_command(
    OUTPUT ${_src}/${model}_plugin.c
    COMMAND augur_export_plugin_tool ${CMAKE_CURRENT_SOURCE_DIR}/data/${model}.json ${_src}
    DEPENDS augur_export_plugin_tool ${CMAKE_CURRENT_SOURCE_DIR}/data/${model}.json
    VERBATIM)
  augur_add_behavior_plugin(${model} SOURCES ${_src}/${model}_plugin.c OUTPUT_DIRECTORY ${AUGUR_TEST_SO_DIR})
  augur_strict_warnings(${model})
  list(APPEND AUGUR_TEST_PLUGINS ${model})
endforeach()

# Exported density plugins (ABI 1.1): a shipped track_features model, and three test models (log-space
# steps of densities e^1080 apart, a left-right chain with structural zeros, three components).
set(AUGUR_DENSITY_EXPORTS rectangle density_extreme density_sparse density_mix)
foreach(model IN LISTS AUGUR_DENSITY_EXPORTS)
  if(model STREQUAL "rectangle")
    set(_json ${PROJECT_SOURCE_DIR}/plugins/models/track_features/rectangle.json)
    set(_target density_export_rectangle)
  else()
    set(_json ${CMAKE_CURRENT_SOURCE_DIR}/data/${model}.json)
    set(_target ${model}_export)
  endif()
  set(_src ${CMAKE_CURRENT_BINARY_DIR}/exported/${_target})
  add_custom_command(
    OUTPUT ${_src}/${model}_plugin.c
    COMMAND augur_export_plugin_tool ${_json} ${_src}
    DEPENDS augur_export_plugin_tool ${_json}
    VERBATIM)
  augur_add_behavior_plugin(${_target} SOURCES ${_src}/${model}_plugin.c OUTPUT_DIRECTORY ${AUGUR_TEST_SO_DIR})
  augur_strict_warnings(${_target})
  list(APPEND AUGUR_TEST_PLUGINS ${_target})
endforeach()

# Every test here carries "plugins" through the directory (gtest_discover_tests would split a
# "unit;plugins" list into two property arguments); each test adds "unit" or "system".
set_property(DIRECTORY APPEND PROPERTY LABELS plugins)

function(augur_plugin_test name label)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE augur::registry augur::plugin_api augur::plugin_export GTest::gtest_main
                                        GTest::gmock ${CMAKE_DL_LIBS})
  target_compile_definitions(${name} PRIVATE
    AUGUR_TEST_SO_DIR="${AUGUR_TEST_SO_DIR}"
    AUGUR_EXAMPLE_SO_DIR="$<TARGET_FILE_DIR:square_cdhmm>"
    AUGUR_EXAMPLE_JSON_DIR="${PROJECT_SOURCE_DIR}/plugins/examples/exported"
    AUGUR_PLUGIN_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
    AUGUR_TEST_DATA_DIR="${AUGUR_TEST_DATA_DIR}"
    AUGUR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(${name} ${AUGUR_TEST_PLUGINS} zigzag_demo square_cdhmm)
  augur_strict_warnings(${name})
  gtest_discover_tests(${name} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
endfunction()

augur_plugin_test(plugin_loader_test unit)
augur_plugin_test(registry_test unit)
augur_plugin_test(registry_watch_test system)
augur_plugin_test(registry_concurrency_test system)

# --- out-of-tree build against the installed package ---
add_executable(plugins_load_check load_check.cpp)
target_link_libraries(plugins_load_check PRIVATE augur::registry)
augur_strict_warnings(plugins_load_check)
add_test(NAME plugins_out_of_tree
  COMMAND ${CMAKE_COMMAND}
    -DAUGUR_BINARY_DIR=${PROJECT_BINARY_DIR}
    -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/out_of_tree
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/out_of_tree_work
    -DGENERATOR=${CMAKE_GENERATOR}
    -DLOAD_CHECK=$<TARGET_FILE:plugins_load_check>
    -DEXPORT_TOOL=$<TARGET_FILE:augur_export_plugin_tool>
    -DMODEL_JSON=${CMAKE_CURRENT_SOURCE_DIR}/data/rand_export.json
    -DDENSITY_JSON=${PROJECT_SOURCE_DIR}/plugins/models/track_features/triangle.json
    -P ${CMAKE_CURRENT_SOURCE_DIR}/out_of_tree.cmake)
set_tests_properties(plugins_out_of_tree PROPERTIES LABELS "system;plugins" TIMEOUT 300)
