# augurd: the recognition daemon (registry, DDS endpoints, per-agent sessions, service life cycle).
add_subdirectory(registry)


find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)

# Everything but main(), so tests and benchmarks can drive the pieces.
add_library(augur_server STATIC
  src/config.cpp
  src/log.cpp
  src/counters.cpp
  src/recognition_group.cpp
  src/spotter.cpp
  src/agent_pages.cpp
  src/shard.cpp
  src/worker_pool.cpp
  src/worker_publisher.cpp
  src/estimate_message.cpp
  src/dds_endpoints.cpp
  src/control_service.cpp
  src/systemd_notifier.cpp
  src/daemon.cpp
  src/latency_trace.cpp
  src/track_frame_cdr.cpp
  src/publication_sources.cpp
  src/track_intake.cpp
  src/standby.cpp
  src/shard_watch.cpp)
add_library(augur::server ALIAS augur_server)
target_include_directories(augur_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(augur_server
  PUBLIC augur::registry augur::dds augur::core fmt::fmt Threads::Threads
  PRIVATE PkgConfig::SYSTEMD)
augur_strict_warnings(augur_server)
augur_unity_build(augur_server)

add_executable(augurd src/main.cpp)
target_link_libraries(augurd PRIVATE augur::server CLI11::CLI11)
augur_strict_warnings(augurd)
install(TARGETS augurd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
