# out_of_tree.cmake: installs Augur's devel component to a temp prefix, then builds a third-party plugin and an
# exported plugin project against it with find_package(Augur), and loads both with the real loader.
# Inputs: AUGUR_BINARY_DIR, SOURCE_DIR, WORK_DIR, GENERATOR, LOAD_CHECK, EXPORT_TOOL, MODEL_JSON,
# DENSITY_JSON (a density model: its exported plugin, ABI 1.1, is built out of tree too).
file(REMOVE_RECURSE ${WORK_DIR})
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
  set(last_output "${out}" PARENT_SCOPE)
endfunction()
run(${CMAKE_COMMAND} --install ${AUGUR_BINARY_DIR} --prefix ${WORK_DIR}/prefix --component devel)
foreach(required include/augur/plugin.h lib/cmake/Augur/AugurConfig.cmake lib/cmake/Augur/AugurPlugin.cmake)
  if(NOT EXISTS ${WORK_DIR}/prefix/${required})
    message(FATAL_ERROR "the install lacks ${required}")
  endif()
endforeach()
# Nothing from the source or build tree may leak in: configure with the prefix only.
run(${CMAKE_COMMAND} -S ${SOURCE_DIR} -B ${WORK_DIR}/third_party -G ${GENERATOR}
    -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix -DCMAKE_BUILD_TYPE=Release)
run(${CMAKE_COMMAND} --build ${WORK_DIR}/third_party)
run(${EXPORT_TOOL} ${MODEL_JSON} ${WORK_DIR}/exported-src)
run(${CMAKE_COMMAND} -S ${WORK_DIR}/exported-src -B ${WORK_DIR}/exported -G ${GENERATOR}
    -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix -DCMAKE_BUILD_TYPE=Release)
run(${CMAKE_COMMAND} --build ${WORK_DIR}/exported)
run(${LOAD_CHECK} ${WORK_DIR}/third_party/third_party.so ${WORK_DIR}/exported/rand_export.so ${MODEL_JSON})
message(STATUS "${last_output}")
if(NOT last_output MATCHES "third_party 0.1 so N=1 M=4 log_p\\(0\\)=-1.386294361")
  message(FATAL_ERROR "unexpected load_check output: ${last_output}")
endif()
if(NOT last_output MATCHES "identical")
  message(FATAL_ERROR "the out-of-tree exported plugin does not match its JSON model: ${last_output}")
endif()
# A density model's plugin, against the installed plugin.h (ABI 1.1).
run(${EXPORT_TOOL} ${DENSITY_JSON} ${WORK_DIR}/density-src)
run(${CMAKE_COMMAND} -S ${WORK_DIR}/density-src -B ${WORK_DIR}/density -G ${GENERATOR}
    -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix -DCMAKE_BUILD_TYPE=Release)
run(${CMAKE_COMMAND} --build ${WORK_DIR}/density)
get_filename_component(density_name ${DENSITY_JSON} NAME_WE)
run(${LOAD_CHECK} --features ${WORK_DIR}/density/${density_name}.so ${DENSITY_JSON})
message(STATUS "${last_output}")
if(NOT last_output MATCHES "features=1" OR NOT last_output MATCHES "identical")
  message(FATAL_ERROR "the out-of-tree density plugin does not match its JSON model: ${last_output}")
endif()
file(REMOVE_RECURSE ${WORK_DIR})
