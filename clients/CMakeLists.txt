# augur: the command-line client (offline tools on core; online tools over DDS).
find_package(CLI11 REQUIRED)
add_executable(augur
  main.cpp
  offline_commands.cpp
  encode_command.cpp
  plugin_commands.cpp
  online_commands.cpp
  online_common.cpp
  online_watch.cpp
  online_recording.cpp
  security_command.cpp)
target_link_libraries(augur PRIVATE augur::core augur::plugin_export CLI11::CLI11 augur::dds)
augur_strict_warnings(augur)
# CLI11 and nlohmann-json dominate the compile time of every command file: parse them once.
target_precompile_headers(augur PRIVATE <CLI/CLI.hpp> <nlohmann/json.hpp>)
install(TARGETS augur RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
