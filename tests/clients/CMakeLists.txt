# CLI tests: run the real `augur` binary on real files.
find_program(DEBIAN_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
add_test(NAME cli.offline
         COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/offline_cli_test.py
                 $<TARGET_FILE:augur> ${AUGUR_TEST_DATA_DIR})
set_tests_properties(cli.offline PROPERTIES LABELS "cli" TIMEOUT 300)
add_test(NAME cli.density
         COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/density_cli_test.py
                 $<TARGET_FILE:augur> ${AUGUR_TEST_DATA_DIR})
set_tests_properties(cli.density PROPERTIES LABELS "cli" TIMEOUT 300)
add_test(NAME cli.encode
         COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/encode_cli_test.py $<TARGET_FILE:augur>)
set_tests_properties(cli.encode PROPERTIES LABELS "cli" TIMEOUT 120)
add_test(NAME cli.train_set
         COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/train_set_cli_test.py $<TARGET_FILE:augur>
                 $<$<TARGET_EXISTS:augur-sim>:$<TARGET_FILE:augur-sim>>)
set_tests_properties(cli.train_set PROPERTIES LABELS "cli" TIMEOUT 300)

# Unit tests of the CLI's pure parts: track files for publish-tracks and the view of watch.
# gtest_discover_tests flattens a list given to PROPERTIES, so the area label is set per directory.
include(GoogleTest)
set_property(DIRECTORY APPEND PROPERTY LABELS cli)
if(TARGET augur_cli_support)
  add_executable(augur_cli_unit_test track_files_test.cpp training_set_test.cpp watch_view_test.cpp)
  target_link_libraries(augur_cli_unit_test PRIVATE augur::cli_support GTest::gtest_main GTest::gmock)
  augur_strict_warnings(augur_cli_unit_test)
  augur_unity_build(augur_cli_unit_test)
  gtest_discover_tests(augur_cli_unit_test PROPERTIES LABELS unit)
endif()
