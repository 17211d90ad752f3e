# Registry latency: how long a change in the models directory takes to reach the catalogue (target < 200 ms).
if(TARGET augur::registry)
  add_executable(augur_registry_latency registry_latency.cpp)
  target_link_libraries(augur_registry_latency PRIVATE augur::registry)
  target_compile_definitions(augur_registry_latency PRIVATE
    AUGUR_LATENCY_PLUGIN="$<TARGET_FILE:square_cdhmm>"
    AUGUR_LATENCY_MODEL="${PROJECT_SOURCE_DIR}/plugins/examples/exported/zigzag_demo.json")
  add_dependencies(augur_registry_latency square_cdhmm)
  augur_strict_warnings(augur_registry_latency)
endif()
