# schemas/: Augur's contracts and their one C++ binding, augur::dds.
#
# augur::dds is what every program that speaks DDS links (augurd, the augur CLI, augur-sim, the
# benchmarks and the tests): the C types generated from augur.idl, topic names, QoS, a
# participant on the loopback-only default config, the control client and JSON views of the
# wire types. Nothing else in the tree spells a topic name or sets a QoS. It depends on
# Cyclone DDS and on core's error and JSON number rules; core never depends on it.
idlc_generate(TARGET augur_idl FILES augur.idl WARNINGS no-implicit-extensibility)

set(AUGUR_LOOPBACK_CONFIG_FILE ${PROJECT_SOURCE_DIR}/config/cyclonedds-loopback.xml)
file(READ ${AUGUR_LOOPBACK_CONFIG_FILE} AUGUR_LOOPBACK_CONFIG_XML)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${AUGUR_LOOPBACK_CONFIG_FILE})
configure_file(src/loopback_config.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/loopback_config.hpp @ONLY)

add_library(augur_dds STATIC
  src/participant.cpp
  src/qos.cpp
  src/json_views.cpp
  src/control_client.cpp
  src/best_effort_input.cpp
  src/ros2_service.cpp)
add_library(augur::dds ALIAS augur_dds)
# idlc_generate yields an INTERFACE library whose INTERFACE_SOURCES are the generated C files.
# Linking it PRIVATE compiles them here, once, and not again in every consumer; consumers get
# only the generated headers.
target_link_libraries(augur_dds
  PRIVATE augur_idl
  PUBLIC CycloneDDS::ddsc augur::core nlohmann_json::nlohmann_json)
target_include_directories(augur_dds
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include $<TARGET_PROPERTY:augur_idl,INTERFACE_INCLUDE_DIRECTORIES>
  PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
augur_strict_warnings(augur_dds)
augur_unity_build(augur_dds)
