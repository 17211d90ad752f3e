# Tests of augur-sim. Labels: "unit;simulator" (fast, no DDS, no episodes) and
# "system;simulator" (runs episodes, real DDS on loopback, or the augur-sim binary).
include(GoogleTest)
# gtest_discover_tests flattens a list given to PROPERTIES, so the area label is set per directory.
set_property(DIRECTORY APPEND PROPERTY LABELS simulator)

# Three binaries, each compiled in unity batches (cmake/AugurUnityBuild.cmake): the Simbody,
# gtest and json templates are compiled once per batch rather than once per file. ctest still
# runs each test case in its own process.

# Fast tests, no DDS, no episodes; the experiment's oracle and metrics (pure).
add_executable(augur_sim_unit_test
  geometry_test.cpp
  laser_test.cpp
  world_test.cpp
  behaviors_test.cpp
  config_test.cpp
  kalman_test.cpp
  ekf_test.cpp
  detector_test.cpp
  tracker_test.cpp
  episode_test.cpp
  identity_test.cpp
  continuous_metrics_test.cpp
  experiment_test.cpp)
target_link_libraries(augur_sim_unit_test PRIVATE augur::sim augur::sim_experiment GTest::gtest_main)
target_compile_definitions(augur_sim_unit_test PRIVATE AUGUR_SIM_DIR="${PROJECT_SOURCE_DIR}/simulator")
augur_strict_warnings(augur_sim_unit_test)
augur_unity_build(augur_sim_unit_test)
gtest_discover_tests(augur_sim_unit_test PROPERTIES LABELS unit DISCOVERY_TIMEOUT 30)

# Episodes in process: whole simulations, continuous mode (several agents for a few simulated
# minutes), and the DDS publisher on loopback (domain 40, and 44 for the truth segments of a
# continuous run; the project's loopback config).
add_executable(augur_sim_system_test
  simulation_test.cpp
  continuous_test.cpp
  dds_publisher_test.cpp)
target_link_libraries(augur_sim_system_test PRIVATE augur::sim augur::sim_dds augur::dds GTest::gtest_main)
target_compile_definitions(augur_sim_system_test PRIVATE AUGUR_SIM_DIR="${PROJECT_SOURCE_DIR}/simulator"
  AUGUR_DDS_CONFIG="${PROJECT_SOURCE_DIR}/config/cyclonedds-loopback.xml")
augur_strict_warnings(augur_sim_system_test)
augur_unity_build(augur_sim_system_test)
gtest_discover_tests(augur_sim_system_test PROPERTIES LABELS system TIMEOUT 300 DISCOVERY_TIMEOUT 30
  ENVIRONMENT "CYCLONEDDS_URI=file://${PROJECT_SOURCE_DIR}/config/cyclonedds-loopback.xml")

# The augur-sim binary: record to JSONL, --help, bad input (domains 41 and 45 for the live runs).
# With augurd: `augur-sim experiment` against the real daemon on loopback DDS (domain 42), the
# continuous setting (domain 46), and `augur-sim render` (the PNG and the GIF, by matplotlib).
set(sim_binary_tests cli_test.cpp)
set(sim_binary_definitions AUGUR_SIM_EXE="$<TARGET_FILE:augur-sim>")
if(TARGET augurd)
  list(APPEND sim_binary_tests experiment_system_test.cpp continuous_experiment_system_test.cpp
       render_system_test.cpp)
  list(APPEND sim_binary_definitions AUGURD_EXE="$<TARGET_FILE:augurd>"
       AUGUR_MODELS_DIR="${PROJECT_SOURCE_DIR}/plugins/models/turn_leg_ratio"
       AUGUR_MODEL_SETS_DIR="${PROJECT_SOURCE_DIR}/plugins/models")
endif()
add_executable(augur_sim_binary_test ${sim_binary_tests})
target_link_libraries(augur_sim_binary_test PRIVATE augur::dds nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(augur_sim_binary_test PRIVATE ${sim_binary_definitions})
add_dependencies(augur_sim_binary_test augur-sim)
if(TARGET augurd)
  add_dependencies(augur_sim_binary_test augurd)
endif()
augur_strict_warnings(augur_sim_binary_test)
augur_unity_build(augur_sim_binary_test)
gtest_discover_tests(augur_sim_binary_test PROPERTIES LABELS system TIMEOUT 300 DISCOVERY_TIMEOUT 30
  ENVIRONMENT "CYCLONEDDS_URI=file://${PROJECT_SOURCE_DIR}/config/cyclonedds-loopback.xml")
