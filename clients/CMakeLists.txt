# augur: the command-line client (offline tools on core; online tools over DDS).
find_package(CLI11 REQUIRED)
add_executable(augur
  main.cpp
  offline_commands.cpp
  plugin_commands.cpp
  online_commands.cpp)
target_link_libraries(augur PRIVATE augur::core CLI11::CLI11)
augur_strict_warnings(augur)
install(TARGETS augur RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
