# Tests of augur-sim. Labels: "unit;simulator" (fast, no DDS, no episodes) and
# "system;simulator" (runs episodes, real DDS on loopback, or the augur-sim binary).
include(GoogleTest)
# gtest_discover_tests flattens a list given to PROPERTIES, so the area label is set per directory.
set_property(DIRECTORY APPEND PROPERTY LABELS simulator)

set(AUGUR_SIM_UNIT_TESTS
  geometry_test
  laser_test
  world_test
  behaviors_test
  config_test
  kalman_test
  ekf_test
  detector_test
  tracker_test
  episode_test
  identity_test)
foreach(name IN LISTS AUGUR_SIM_UNIT_TESTS)
  add_executable(sim_${name} ${name}.cpp)
  target_link_libraries(sim_${name} PRIVATE augur::sim GTest::gtest_main)
  target_compile_definitions(sim_${name} PRIVATE AUGUR_SIM_DIR="${PROJECT_SOURCE_DIR}/simulator")
  augur_strict_warnings(sim_${name})
  gtest_discover_tests(sim_${name} PROPERTIES LABELS unit DISCOVERY_TIMEOUT 30)
endforeach()

add_executable(sim_simulation_test simulation_test.cpp)
target_link_libraries(sim_simulation_test PRIVATE augur::sim GTest::gtest_main)
target_compile_definitions(sim_simulation_test PRIVATE AUGUR_SIM_DIR="${PROJECT_SOURCE_DIR}/simulator")
augur_strict_warnings(sim_simulation_test)
gtest_discover_tests(sim_simulation_test PROPERTIES LABELS system TIMEOUT 120 DISCOVERY_TIMEOUT 30)

# Continuous mode: several agents for a few simulated minutes (no DDS).
add_executable(sim_continuous_test continuous_test.cpp)
target_link_libraries(sim_continuous_test PRIVATE augur::sim GTest::gtest_main)
target_compile_definitions(sim_continuous_test PRIVATE AUGUR_SIM_DIR="${PROJECT_SOURCE_DIR}/simulator")
augur_strict_warnings(sim_continuous_test)
gtest_discover_tests(sim_continuous_test PROPERTIES LABELS system TIMEOUT 300 DISCOVERY_TIMEOUT 30)

# Real DDS on loopback: domain 40 (and 44 for the truth segments of a continuous run), the
# project's loopback config.
add_executable(sim_dds_publisher_test dds_publisher_test.cpp)
target_link_libraries(sim_dds_publisher_test PRIVATE augur::sim_dds augur::dds GTest::gtest_main)
target_compile_definitions(sim_dds_publisher_test PRIVATE AUGUR_SIM_DIR="${PROJECT_SOURCE_DIR}/simulator"
  AUGUR_DDS_CONFIG="${PROJECT_SOURCE_DIR}/config/cyclonedds-loopback.xml")
augur_strict_warnings(sim_dds_publisher_test)
gtest_discover_tests(sim_dds_publisher_test PROPERTIES LABELS system TIMEOUT 60 DISCOVERY_TIMEOUT 30
  ENVIRONMENT "CYCLONEDDS_URI=file://${PROJECT_SOURCE_DIR}/config/cyclonedds-loopback.xml")

# The augur-sim binary: record to JSONL, --help, bad input (domains 41 and 45 for the live runs).
add_executable(sim_cli_test cli_test.cpp)
target_link_libraries(sim_cli_test PRIVATE nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(sim_cli_test PRIVATE AUGUR_SIM_EXE="$<TARGET_FILE:augur-sim>")
add_dependencies(sim_cli_test augur-sim)
augur_strict_warnings(sim_cli_test)
gtest_discover_tests(sim_cli_test PROPERTIES LABELS system TIMEOUT 60 DISCOVERY_TIMEOUT 30
  ENVIRONMENT "CYCLONEDDS_URI=file://${PROJECT_SOURCE_DIR}/config/cyclonedds-loopback.xml")

# The continuous experiment's metrics (pure, no DDS).
add_executable(sim_continuous_metrics_test continuous_metrics_test.cpp)
target_link_libraries(sim_continuous_metrics_test PRIVATE augur::sim_experiment GTest::gtest_main)
augur_strict_warnings(sim_continuous_metrics_test)
gtest_discover_tests(sim_continuous_metrics_test PROPERTIES LABELS unit DISCOVERY_TIMEOUT 30)

# The experiment's oracle and metrics (pure, no DDS).
add_executable(sim_experiment_test experiment_test.cpp)
target_link_libraries(sim_experiment_test PRIVATE augur::sim_experiment GTest::gtest_main)
target_compile_definitions(sim_experiment_test PRIVATE AUGUR_SIM_DIR="${PROJECT_SOURCE_DIR}/simulator")
augur_strict_warnings(sim_experiment_test)
gtest_discover_tests(sim_experiment_test PROPERTIES LABELS unit DISCOVERY_TIMEOUT 30)

if(TARGET augurd)
  # `augur-sim experiment` with the real augurd on loopback DDS (domain 42).
  add_executable(sim_experiment_system_test experiment_system_test.cpp)
  target_link_libraries(sim_experiment_system_test PRIVATE augur::dds nlohmann_json::nlohmann_json GTest::gtest_main)
  target_compile_definitions(sim_experiment_system_test PRIVATE AUGUR_SIM_EXE="$<TARGET_FILE:augur-sim>"
    AUGURD_EXE="$<TARGET_FILE:augurd>" AUGUR_MODELS_DIR="${PROJECT_SOURCE_DIR}/plugins/models/turn_leg_ratio")
  add_dependencies(sim_experiment_system_test augur-sim augurd)
  augur_strict_warnings(sim_experiment_system_test)
  gtest_discover_tests(sim_experiment_system_test PROPERTIES LABELS system TIMEOUT 300 DISCOVERY_TIMEOUT 30)

  # `augur-sim experiment --setting continuous` with the real augurd on loopback DDS (domain 46).
  add_executable(sim_continuous_experiment_system_test continuous_experiment_system_test.cpp)
  target_link_libraries(sim_continuous_experiment_system_test PRIVATE nlohmann_json::nlohmann_json GTest::gtest_main)
  target_compile_definitions(sim_continuous_experiment_system_test PRIVATE AUGUR_SIM_EXE="$<TARGET_FILE:augur-sim>"
    AUGURD_EXE="$<TARGET_FILE:augurd>" AUGUR_MODEL_SETS_DIR="${PROJECT_SOURCE_DIR}/plugins/models")
  add_dependencies(sim_continuous_experiment_system_test augur-sim augurd)
  augur_strict_warnings(sim_continuous_experiment_system_test)
  gtest_discover_tests(sim_continuous_experiment_system_test PROPERTIES LABELS system TIMEOUT 300 DISCOVERY_TIMEOUT 30)

  # augur-sim render: the PNG and the GIF, drawn by matplotlib.
  add_executable(sim_render_system_test render_system_test.cpp)
  target_link_libraries(sim_render_system_test PRIVATE GTest::gtest_main)
  target_compile_definitions(sim_render_system_test PRIVATE AUGUR_SIM_EXE="$<TARGET_FILE:augur-sim>")
  add_dependencies(sim_render_system_test augur-sim)
  augur_strict_warnings(sim_render_system_test)
  gtest_discover_tests(sim_render_system_test PROPERTIES LABELS system TIMEOUT 300 DISCOVERY_TIMEOUT 30)
endif()
