# augurd's tests: system tests run augurd and the augur CLI as real processes over real Cyclone DDS
# on loopback (each test its own domain id, 60-99, 100-129, 193-195 and 199-200 for the estimate
# arrays, 179 for list_agents's pages and 114-117 for the shards, claimed machine-wide for the
# test's life so that two test runs side by side never share one: system_support.hpp,
# claim_domain);
# unit tests cover the config and the contract files.
include(GoogleTest)
# Every test here carries the "server" label; a list in gtest_discover_tests PROPERTIES would be
# split into separate property names, so the second label comes from the directory.
set_property(DIRECTORY APPEND PROPERTY LABELS server)

add_executable(augur_server_unit_test
  agent_pages_test.cpp
  agent_table_test.cpp
  config_test.cpp
  control_service_test.cpp
  ros2_msgs_match_idl_test.cpp
  shard_filter_test.cpp
  shard_watch_test.cpp
  standby_rule_test.cpp
  spotter_test.cpp
  track_frame_cdr_test.cpp
  worker_pool_test.cpp)
target_link_libraries(augur_server_unit_test PRIVATE augur::server GTest::gtest_main)
target_compile_definitions(augur_server_unit_test PRIVATE
  AUGUR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
augur_strict_warnings(augur_server_unit_test)
augur_unity_build(augur_server_unit_test)
gtest_discover_tests(augur_server_unit_test PROPERTIES LABELS unit)

# SpscQueue's timed wait, in a binary of its own: it interposes clock_gettime.
add_executable(augur_spsc_queue_test spsc_queue_test.cpp)
target_link_libraries(augur_spsc_queue_test PRIVATE GTest::gtest_main Threads::Threads ${CMAKE_DL_LIBS})
target_include_directories(augur_spsc_queue_test PRIVATE ${PROJECT_SOURCE_DIR}/server/src)
augur_strict_warnings(augur_spsc_queue_test)
gtest_discover_tests(augur_spsc_queue_test PROPERTIES LABELS unit)

if(TARGET augur)
  add_executable(augur_server_system_test
    system_support.cpp
    catalog_system_test.cpp
    scoring_system_test.cpp
    listener_intake_system_test.cpp
    control_system_test.cpp
    robustness_system_test.cpp
    episode_system_test.cpp
    service_system_test.cpp
    cli_streams_system_test.cpp
    ros2_qos_system_test.cpp
    ros2_service_system_test.cpp
    estimate_array_system_test.cpp
    agent_pages_system_test.cpp
    shard_system_test.cpp
    failover_support.cpp
    standby_system_test.cpp)
  target_link_libraries(augur_server_system_test PRIVATE augur::dds augur::core GTest::gtest_main)
  # agent_hash.hpp (header-only): the shard hash the sharding test checks instances against.
  target_include_directories(augur_server_system_test PRIVATE ${PROJECT_SOURCE_DIR}/server/src)
  target_compile_definitions(augur_server_system_test PRIVATE
    AUGURD_PATH="$<TARGET_FILE:augurd>"
    AUGUR_CLI_PATH="$<TARGET_FILE:augur>")
  add_dependencies(augur_server_system_test augurd augur)
  # The plugins engineer's example .so models, when plugins are built: augurd serves them too.
  if(TARGET square_cdhmm AND TARGET zigzag_demo)
    target_compile_definitions(augur_server_system_test PRIVATE
      AUGUR_RAW_PLUGIN_PATH="$<TARGET_FILE:square_cdhmm>"
      AUGUR_SYMBOL_PLUGIN_PATH="$<TARGET_FILE:zigzag_demo>")
    add_dependencies(augur_server_system_test square_cdhmm zigzag_demo)
  endif()
  if(TARGET square_cdhmm_twin)  # the raw example under another name (tests/plugins)
    target_compile_definitions(augur_server_system_test PRIVATE
      AUGUR_RAW_TWIN_PLUGIN_PATH="$<TARGET_FILE:square_cdhmm_twin>")
    add_dependencies(augur_server_system_test square_cdhmm_twin)
  endif()
  # An exported density plugin (plugin ABI 1.1, tests/plugins) and the model file it came from.
  if(TARGET density_export_rectangle)
    target_compile_definitions(augur_server_system_test PRIVATE
      AUGUR_DENSITY_PLUGIN_PATH="$<TARGET_FILE:density_export_rectangle>"
      AUGUR_DENSITY_PLUGIN_JSON="${PROJECT_SOURCE_DIR}/plugins/models/track_features/rectangle.json")
    add_dependencies(augur_server_system_test density_export_rectangle)
  endif()
  augur_strict_warnings(augur_server_system_test)
  augur_unity_build(augur_server_system_test)
  target_precompile_headers(augur_server_system_test PRIVATE <gtest/gtest.h> <nlohmann/json.hpp>)
  gtest_discover_tests(augur_server_system_test PROPERTIES LABELS system TIMEOUT 120
    DISCOVERY_TIMEOUT 30)
endif()

# Security and faults (domains 130-179 and 196): augurd, augur-sim and augur as real processes with
# profiles from `augur security init`; the loopback capture test needs root (and tcpdump) and is
# skipped otherwise, as is the network isolation test (it makes network namespaces).
if(TARGET augur AND TARGET augur-sim)
  add_executable(augur_reliability_system_test
    system_support.cpp
    security_system_test.cpp
    fault_system_test.cpp
    fault_models_system_test.cpp
    fault_clients_system_test.cpp
    netns_support.cpp
    failover_support.cpp
    network_isolation_system_test.cpp
    failover_system_test.cpp
    participant_system_test.cpp)
  target_link_libraries(augur_reliability_system_test PRIVATE augur::dds augur::core GTest::gtest_main)
  # agent_hash.hpp (header-only): which shard owns an agent, for the failover tests.
  target_include_directories(augur_reliability_system_test PRIVATE ${PROJECT_SOURCE_DIR}/server/src)
  target_compile_definitions(augur_reliability_system_test PRIVATE
    AUGURD_PATH="$<TARGET_FILE:augurd>"
    AUGUR_CLI_PATH="$<TARGET_FILE:augur>"
    AUGUR_SIM_PATH="$<TARGET_FILE:augur-sim>"
    AUGUR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(augur_reliability_system_test augurd augur augur-sim)
  if(TARGET zigzag_demo)  # an example .so model, for the resource tests
    target_compile_definitions(augur_reliability_system_test PRIVATE
      AUGUR_SYMBOL_PLUGIN_PATH="$<TARGET_FILE:zigzag_demo>")
    add_dependencies(augur_reliability_system_test zigzag_demo)
  endif()
  if(TARGET tp_slow)  # a slow model (tests/plugins), for the overload test
    target_compile_definitions(augur_reliability_system_test PRIVATE
      AUGUR_SLOW_PLUGIN_PATH="$<TARGET_FILE:tp_slow>")
    add_dependencies(augur_reliability_system_test tp_slow)
  endif()
  augur_strict_warnings(augur_reliability_system_test)
  augur_unity_build(augur_reliability_system_test)
  gtest_discover_tests(augur_reliability_system_test PROPERTIES LABELS "system" TIMEOUT 120
    DISCOVERY_TIMEOUT 30)
endif()
