# augur::dds_api: Augur's DDS API as every participant uses it (augurd and the augur CLI):
# topic names, QoS, a participant on the loopback-only default config, and JSON views of the
# wire types. Depends on the generated types and core's JSON number rules; never on the server.
set(AUGUR_LOOPBACK_CONFIG_FILE ${PROJECT_SOURCE_DIR}/config/cyclonedds-loopback.xml)
file(READ ${AUGUR_LOOPBACK_CONFIG_FILE} AUGUR_LOOPBACK_CONFIG_XML)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${AUGUR_LOOPBACK_CONFIG_FILE})
configure_file(src/loopback_config.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/loopback_config.hpp @ONLY)

add_library(augur_dds_api STATIC
  src/participant.cpp
  src/qos.cpp
  src/json_views.cpp
  src/control_client.cpp)
add_library(augur::dds_api ALIAS augur_dds_api)
target_include_directories(augur_dds_api
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(augur_dds_api PUBLIC augur::dds_types augur::core nlohmann_json::nlohmann_json)
augur_strict_warnings(augur_dds_api)
