# plugins/: the stable C plugin ABI, the export-plugin generator, the example plugins and the
# installable CMake package (find_package(Augur) + augur_add_behavior_plugin).
include(AugurPlugin)
include(CMakePackageConfigHelpers)

# --- the C ABI: a header-only INTERFACE library ---
add_library(augur_plugin_api INTERFACE)
add_library(augur::plugin_api ALIAS augur_plugin_api)
target_include_directories(augur_plugin_api INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
set_target_properties(augur_plugin_api PROPERTIES EXPORT_NAME plugin_api)
file(STRINGS include/augur/plugin.h _abi_major REGEX "^#define AUGUR_PLUGIN_ABI_MAJOR")
file(STRINGS include/augur/plugin.h _abi_minor REGEX "^#define AUGUR_PLUGIN_ABI_MINOR")
string(REGEX MATCH "[0-9]+" AUGUR_PLUGIN_ABI_MAJOR "${_abi_major}")
string(REGEX MATCH "[0-9]+" AUGUR_PLUGIN_ABI_MINOR "${_abi_minor}")

# --- the generator behind `augur export-plugin` (linked by clients/) ---
add_library(augur_plugin_export export/src/export.cpp)
add_library(augur::plugin_export ALIAS augur_plugin_export)
target_include_directories(augur_plugin_export PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/export/include>)
target_link_libraries(augur_plugin_export PUBLIC augur::core)
augur_strict_warnings(augur_plugin_export)

add_executable(augur_export_plugin_tool export/src/export_tool.cpp)
target_link_libraries(augur_export_plugin_tool PRIVATE augur::plugin_export)
set_target_properties(augur_export_plugin_tool PROPERTIES OUTPUT_NAME augur-export-plugin-tool)
augur_strict_warnings(augur_export_plugin_tool)

# --- example plugins (installed next to the models, for augurd's models directory) ---
set(AUGUR_PLUGIN_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/augur/plugins)
set(AUGUR_EXAMPLE_PLUGIN_DIR ${CMAKE_CURRENT_BINARY_DIR}/examples)

# 1. Exported from a JSON model at build time, exactly as `augur export-plugin` does.
set(_zigzag_dir ${CMAKE_CURRENT_BINARY_DIR}/examples/zigzag_demo-src)
add_custom_command(
  OUTPUT ${_zigzag_dir}/zigzag_demo_plugin.c
  COMMAND augur_export_plugin_tool ${CMAKE_CURRENT_SOURCE_DIR}/examples/exported/zigzag_demo.json ${_zigzag_dir}
  DEPENDS augur_export_plugin_tool ${CMAKE_CURRENT_SOURCE_DIR}/examples/exported/zigzag_demo.json
  COMMENT "Exporting plugins/examples/exported/zigzag_demo.json as a C plugin"
  VERBATIM)
augur_add_behavior_plugin(zigzag_demo
  SOURCES ${_zigzag_dir}/zigzag_demo_plugin.c
  OUTPUT_DIRECTORY ${AUGUR_EXAMPLE_PLUGIN_DIR}
  INSTALL_DESTINATION ${AUGUR_PLUGIN_INSTALL_DIR})
augur_strict_warnings(zigzag_demo)

# 2. Hand-written: a continuous-density HMM over turn angles, fed raw track samples.
augur_add_behavior_plugin(square_cdhmm
  SOURCES examples/turn_angle_cdhmm/turn_angle_cdhmm.c
  OUTPUT_DIRECTORY ${AUGUR_EXAMPLE_PLUGIN_DIR}
  INSTALL_DESTINATION ${AUGUR_PLUGIN_INSTALL_DIR})
augur_strict_warnings(square_cdhmm)

# --- the installed package: include/augur/plugin.h + lib/cmake/Augur ---
set(AUGUR_CMAKE_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/Augur)
install(FILES include/augur/plugin.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/augur COMPONENT devel)
install(TARGETS augur_plugin_api EXPORT AugurPluginTargets COMPONENT devel)
install(EXPORT AugurPluginTargets NAMESPACE augur:: DESTINATION ${AUGUR_CMAKE_INSTALL_DIR} COMPONENT devel)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/AugurConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/AugurConfig.cmake
  INSTALL_DESTINATION ${AUGUR_CMAKE_INSTALL_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/AugurConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES
  ${CMAKE_CURRENT_BINARY_DIR}/AugurConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/AugurConfigVersion.cmake
  ${PROJECT_SOURCE_DIR}/cmake/AugurPlugin.cmake
  DESTINATION ${AUGUR_CMAKE_INSTALL_DIR} COMPONENT devel)

# --- the shipped model sets, one directory per encoder (copy one into augurd's models_dir) ---
install(DIRECTORY models/ DESTINATION ${CMAKE_INSTALL_DATADIR}/augur/models FILES_MATCHING PATTERN "*.json")
