# clients/python: the Python package `augur`, a pybind11 extension over libaugur-core and the DDS
# binding (augur::dds), plus a thin pure-Python layer (the hmmlearn-shaped class, recordings).
#
# The build tree's ${CMAKE_BINARY_DIR}/python is an importable package root (PYTHONPATH=that);
# `cmake --install` copies the package where Debian's /usr/bin/python3 looks: under
# <prefix>/lib/python3/dist-packages for the prefix /usr, <prefix>/lib/python3.X/dist-packages
# otherwise (/usr/local/lib/python3.11/dist-packages with the default prefix).
# The first python3 on PATH may be a separate install that cannot see Debian's packages (NumPy,
# pytest, pomegranate): build against and test with Debian's, unless told otherwise. A cache
# variable, so tests/python runs the same interpreter.
if(EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the package is built for")
endif()
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.6 CONFIG REQUIRED)

set(AUGUR_PYTHON_PACKAGE_DIR ${CMAKE_BINARY_DIR}/python/augur)

# NO_EXTRAS: no LTO (the core libraries are not built with it, and it slows the link on 2 cores).
pybind11_add_module(augur_python MODULE NO_EXTRAS
  src/module.cpp
  src/conversions.cpp
  src/errors.cpp
  src/hmm_bindings.cpp
  src/training_bindings.cpp
  src/recognition_bindings.cpp
  src/density_bindings.cpp
  src/encoder_bindings.cpp
  src/client_bindings.cpp)
target_link_libraries(augur_python PRIVATE augur::core augur::dds augur::cli_support)
set_target_properties(augur_python PROPERTIES
  OUTPUT_NAME _augur
  LIBRARY_OUTPUT_DIRECTORY ${AUGUR_PYTHON_PACKAGE_DIR}
  CXX_VISIBILITY_PRESET hidden)
augur_strict_warnings(augur_python)
augur_unity_build(augur_python)
target_precompile_headers(augur_python PRIVATE <pybind11/pybind11.h> <pybind11/numpy.h>
  <nlohmann/json.hpp>)

# The pure-Python files, copied next to the extension at build time.
set(AUGUR_PYTHON_SOURCES
  augur/__init__.py
  augur/hmmlearn_compat.py
  augur/recordings.py)
set(copied_python_sources)
foreach(source IN LISTS AUGUR_PYTHON_SOURCES)
  get_filename_component(name ${source} NAME)
  add_custom_command(OUTPUT ${AUGUR_PYTHON_PACKAGE_DIR}/${name}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/${source}
            ${AUGUR_PYTHON_PACKAGE_DIR}/${name}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${source}
    COMMENT "Copying ${source} into the build tree's Python package")
  list(APPEND copied_python_sources ${AUGUR_PYTHON_PACKAGE_DIR}/${name})
endforeach()
add_custom_target(augur_python_sources ALL DEPENDS ${copied_python_sources})
add_dependencies(augur_python augur_python_sources)

if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  set(default_python_install_dir lib/python3/dist-packages)
else()
  set(default_python_install_dir
      lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages)
endif()
set(AUGUR_PYTHON_INSTALL_DIR ${default_python_install_dir} CACHE STRING
    "Where `cmake --install` puts the Python package augur (relative to the prefix)")
install(TARGETS augur_python LIBRARY DESTINATION ${AUGUR_PYTHON_INSTALL_DIR}/augur COMPONENT python)
install(FILES ${AUGUR_PYTHON_SOURCES} DESTINATION ${AUGUR_PYTHON_INSTALL_DIR}/augur
        COMPONENT python)
