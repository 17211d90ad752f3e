# Augur: real-time behavior recognition and prediction with hidden Markov models.
cmake_minimum_required(VERSION 3.25)
project(Augur VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Each part can be switched off, so a developer can build one area alone.
option(AUGUR_BUILD_TESTS "Build the test suite" ON)
option(AUGUR_BUILD_BENCH "Build the benchmarks" ON)
option(AUGUR_BUILD_PLUGINS "Build the plugin ABI and example plugins" ON)
option(AUGUR_BUILD_SERVER "Build augurd (needs Cyclone DDS)" ON)
option(AUGUR_BUILD_SIMULATOR "Build augur-sim (needs Simbody and Cyclone DDS)" ON)
option(AUGUR_BUILD_CLIENTS "Build the augur CLI" ON)
option(AUGUR_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(AUGUR_TSAN "Build with ThreadSanitizer" OFF)
option(AUGUR_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; the \"fuzz\" preset)" OFF)
# The Python package (clients/python) is loaded by Debian's uninstrumented /usr/bin/python3, which
# cannot host an ASan, TSan or libFuzzer build of it: the sanitizer presets leave it out.
if(AUGUR_SANITIZE OR AUGUR_TSAN OR AUGUR_FUZZ)
  set(augur_python_default OFF)
else()
  set(augur_python_default ON)
endif()
option(AUGUR_BUILD_PYTHON "Build the Python package augur (pybind11; needs the clients)"
       ${augur_python_default})

# ccache, when installed, makes rebuilds in other checkouts and presets cheap: paths are taken
# relative to the checkout (a fresh clone elsewhere hits the same entries), and precompiled
# headers are cacheable.
find_program(AUGUR_CCACHE ccache)
if(AUGUR_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(augur_ccache_launcher ${CMAKE_COMMAND} -E env CCACHE_BASEDIR=${PROJECT_SOURCE_DIR} CCACHE_NOHASHDIR=1
      CCACHE_SLOPPINESS=pch_defines,time_macros ${AUGUR_CCACHE})
  set(CMAKE_C_COMPILER_LAUNCHER ${augur_ccache_launcher})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${augur_ccache_launcher})
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(AugurWarnings)
include(AugurUnityBuild)
include(GNUInstallDirs)

if(AUGUR_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
    # GCC 12 reports false maybe-uninitialized in libstdc++'s <regex> under ASan at -O1.
    -Wno-maybe-uninitialized)
  add_link_options(-fsanitize=address,undefined)
endif()
if(AUGUR_FUZZ)
  # Coverage for libFuzzer and ASan/UBSan on everything; the fuzz targets link -fsanitize=fuzzer.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
    -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(AUGUR_TSAN)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Threads REQUIRED)

if(AUGUR_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
endif()

add_subdirectory(core)
if(AUGUR_BUILD_SERVER OR AUGUR_BUILD_SIMULATOR OR AUGUR_BUILD_CLIENTS)
  find_package(CycloneDDS REQUIRED)
  add_subdirectory(schemas)
endif()
# The CLI's export-plugin command needs the plugin generator, so clients imply plugins.
if(AUGUR_BUILD_PLUGINS OR AUGUR_BUILD_CLIENTS)
  add_subdirectory(plugins)
endif()
# The model registry builds without the DDS server, for plugin work on its own.
if(AUGUR_BUILD_PLUGINS AND NOT AUGUR_BUILD_SERVER)
  add_subdirectory(server/registry)
endif()
if(AUGUR_BUILD_SERVER)
  add_subdirectory(server)
endif()
if(AUGUR_BUILD_SIMULATOR)
  add_subdirectory(simulator)
endif()
if(AUGUR_BUILD_CLIENTS)
  add_subdirectory(clients)
endif()
if(AUGUR_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(AUGUR_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# The CMake package (find_package(Augur)): the plugin API and augur_add_behavior_plugin come from
# plugins/; the C++ libraries are exported here.
install(TARGETS augur_core EXPORT AugurTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT devel)
if(TARGET augur_registry)
  install(TARGETS augur_registry EXPORT AugurTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT devel)
endif()
install(DIRECTORY core/include/augur/core DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/augur COMPONENT devel)
install(EXPORT AugurTargets NAMESPACE augur:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/Augur COMPONENT devel)
