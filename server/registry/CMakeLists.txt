# augur::registry: the hot-reloading model registry (inotify watcher, JSON and .so loaders, catalogue).
add_library(augur_registry
  src/registry.cpp
  src/resource_limits.cpp
  src/json_model.cpp
  src/plugin_model.cpp
  src/plugin_descriptor.cpp)
add_library(augur::registry ALIAS augur_registry)
target_include_directories(augur_registry PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(augur_registry PUBLIC augur::core Threads::Threads PRIVATE ${CMAKE_DL_LIBS})
# The plugin ABI header; plugins/ defines augur::plugin_api unless AUGUR_BUILD_PLUGINS is off.
if(TARGET augur::plugin_api)
  target_link_libraries(augur_registry PRIVATE augur::plugin_api)
else()
  target_include_directories(augur_registry PRIVATE ${PROJECT_SOURCE_DIR}/plugins/include)
endif()
set_target_properties(augur_registry PROPERTIES OUTPUT_NAME augur-registry EXPORT_NAME registry)
augur_strict_warnings(augur_registry)
augur_unity_build(augur_registry)
install(DIRECTORY include/augur/registry DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/augur COMPONENT devel)
