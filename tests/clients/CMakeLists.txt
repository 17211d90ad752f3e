# CLI tests: run the real `augur` binary on real files.
find_program(DEBIAN_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
add_test(NAME cli.offline
         COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/offline_cli_test.py
                 $<TARGET_FILE:augur> ${AUGUR_TEST_DATA_DIR})
set_tests_properties(cli.offline PROPERTIES LABELS "cli" TIMEOUT 300)
add_test(NAME cli.encode
         COMMAND ${DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/encode_cli_test.py $<TARGET_FILE:augur>)
set_tests_properties(cli.encode PROPERTIES LABELS "cli" TIMEOUT 120)
