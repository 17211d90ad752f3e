# augur: the command-line client (offline tools on core; online tools over DDS).
find_package(CLI11 REQUIRED)

# The CLI's pure parts (no DDS), unit-tested and fuzzed on their own: track files for
# publish-tracks, the lines of recordings, the offline commands' model and sequence files, and
# the per-agent view of watch.
add_library(augur_cli_support STATIC
  track_files.cpp
  recording_lines.cpp
  offline_io.cpp
  training_set.cpp
  watch_view.cpp)
add_library(augur::cli_support ALIAS augur_cli_support)
target_include_directories(augur_cli_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(augur_cli_support PUBLIC augur::core nlohmann_json::nlohmann_json)
augur_strict_warnings(augur_cli_support)
augur_unity_build(augur_cli_support)

add_executable(augur
  main.cpp
  offline_commands.cpp
  train_command.cpp
  encode_command.cpp
  train_set_command.cpp
  plugin_commands.cpp
  online_commands.cpp
  online_common.cpp
  online_watch.cpp
  online_detections.cpp
  online_recording.cpp
  security_command.cpp)
target_link_libraries(augur PRIVATE augur::core augur::plugin_export CLI11::CLI11 augur::dds
  augur::cli_support)
augur_strict_warnings(augur)
# CLI11 and nlohmann-json dominate the compile time of every command file: parse them once (the
# header), and compile what they emit once per batch (cmake/AugurUnityBuild.cmake).
target_precompile_headers(augur PRIVATE <CLI/CLI.hpp> <nlohmann/json.hpp>)
augur_unity_build(augur)
install(TARGETS augur RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# The Python package: a client of the core and of the binding, like this CLI.
if(AUGUR_BUILD_PYTHON)
  add_subdirectory(python)
endif()
