# tests/python: pytest of the Python package (clients/python) with Debian's /usr/bin/python3,
# importing the extension from the build tree. python.offline checks values against
# tests/data/hmm, tests/data/density, pomegranate 0.14, brute force and the CLI (the C++ core);
# python.online runs a real augurd on loopback (DDS domains 144, 145, 189 and 200).
set(python_test_environment
  "PYTHONPATH=${CMAKE_BINARY_DIR}/python"
  "PYTHONDONTWRITEBYTECODE=1"
  "AUGUR_TEST_DATA_DIR=${AUGUR_TEST_DATA_DIR}")
add_test(NAME python.offline
         COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                 --ignore=${CMAKE_CURRENT_SOURCE_DIR}/test_online.py ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(python.offline PROPERTIES LABELS "python;unit" TIMEOUT 300
                     ENVIRONMENT "${python_test_environment};AUGUR_BUILD_DIR=${CMAKE_BINARY_DIR};AUGUR_INSTALL_PREFIX=${CMAKE_INSTALL_PREFIX};AUGUR_PYTHON_INSTALL_DIR=${AUGUR_PYTHON_INSTALL_DIR}")
# test_density.py checks the package against the C++ core behind the CLI (sample, score, train).
if(TARGET augur)
  set_property(TEST python.offline APPEND PROPERTY ENVIRONMENT "AUGUR_CLI=$<TARGET_FILE:augur>")
endif()
if(TARGET augurd)
  add_test(NAME python.online
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/test_online.py)
  set_tests_properties(python.online PROPERTIES LABELS "python;system" TIMEOUT 300
                       ENVIRONMENT "${python_test_environment};AUGURD=$<TARGET_FILE:augurd>")
endif()
