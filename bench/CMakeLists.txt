# Benchmarks (Google Benchmark and bench/ scripts). Never part of ctest, except the soak's
# 60-second version (bench/soak).
find_package(benchmark REQUIRED)
if(AUGUR_BUILD_SERVER)
  add_subdirectory(support)
endif()
foreach(area core plugins server simulator)
  string(TOUPPER ${area} area_upper)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt AND (area STREQUAL "core" OR AUGUR_BUILD_${area_upper}))
    add_subdirectory(${area})
  endif()
endforeach()
# DDS Security's cost needs augurd and the CLI (`augur security init` makes the profile).
if(AUGUR_BUILD_SERVER AND AUGUR_BUILD_CLIENTS)
  add_subdirectory(security)
endif()
if(AUGUR_BUILD_SERVER)
  add_subdirectory(soak)
  add_subdirectory(spotting)
endif()
# The Python package's benchmark needs the package.
if(AUGUR_BUILD_PYTHON)
  add_subdirectory(python)
endif()
