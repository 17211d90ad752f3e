# The test suite. Labels: unit (fast, no processes), cli (runs real binaries),
# system (real DDS, real processes, simulator runs), fuzz (libFuzzer smoke runs, fuzz preset
# only). `ctest -L unit` stays fast.
set(AUGUR_TEST_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR}/data)
add_subdirectory(fuzz)
if(AUGUR_FUZZ)
  return()  # the fuzz preset builds the fuzz targets only
endif()
add_subdirectory(core)
foreach(area plugins server simulator clients python)
  string(TOUPPER ${area} area_upper)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt AND AUGUR_BUILD_${area_upper})
    add_subdirectory(${area})
  endif()
endforeach()
