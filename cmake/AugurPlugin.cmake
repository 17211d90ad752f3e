# AugurPlugin.cmake: augur_add_behavior_plugin(name SOURCES ...) builds an augurd behavior plugin (.so).
#
#   augur_add_behavior_plugin(<name>
#     SOURCES src...                 # C or C++ sources; one defines augur_behavior_plugin()
#     [LINK_LIBRARIES lib...]        # extra libraries, linked PRIVATE
#     [OUTPUT_DIRECTORY dir]         # where <name>.so goes (default: the current binary dir)
#     [INSTALL_DESTINATION dir])     # install(TARGETS) into dir when given
#
# The result is a MODULE library named exactly <name>.so (no "lib" prefix), with hidden
# visibility so that only the entry point is exported, linked against augur::plugin_api
# (the header-only C ABI). Floating-point contraction is off, so exported plugins reproduce
# core's arithmetic bit for bit. Works in the Augur tree and from an installed package
# (find_package(Augur)).
include_guard(GLOBAL)

function(augur_add_behavior_plugin name)
  cmake_parse_arguments(PARSE_ARGV 1 ARG "" "OUTPUT_DIRECTORY;INSTALL_DESTINATION" "SOURCES;LINK_LIBRARIES")
  if(NOT ARG_SOURCES)
    message(FATAL_ERROR "augur_add_behavior_plugin(${name}): SOURCES is required")
  endif()
  if(ARG_UNPARSED_ARGUMENTS)
    message(FATAL_ERROR "augur_add_behavior_plugin(${name}): unknown arguments ${ARG_UNPARSED_ARGUMENTS}")
  endif()
  if(NOT TARGET augur::plugin_api)
    message(FATAL_ERROR "augur_add_behavior_plugin(${name}): augur::plugin_api is missing; call find_package(Augur)")
  endif()
  add_library(${name} MODULE ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE augur::plugin_api ${ARG_LINK_LIBRARIES})
  if(UNIX)
    target_link_libraries(${name} PRIVATE m)
  endif()
  set_target_properties(${name} PROPERTIES
    PREFIX ""
    SUFFIX ".so"
    C_VISIBILITY_PRESET hidden
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON)
  target_compile_options(${name} PRIVATE
    $<$<OR:$<COMPILE_LANG_AND_ID:C,GNU,Clang,AppleClang>,$<COMPILE_LANG_AND_ID:CXX,GNU,Clang,AppleClang>>:-ffp-contract=off>)
  if(ARG_OUTPUT_DIRECTORY)
    set_target_properties(${name} PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${ARG_OUTPUT_DIRECTORY})
  endif()
  if(ARG_INSTALL_DESTINATION)
    install(TARGETS ${name} LIBRARY DESTINATION ${ARG_INSTALL_DESTINATION})
  endif()
endfunction()
