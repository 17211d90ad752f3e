# Offline study of augurd's spotter: a recording through the shard, no DDS (bench/spotting/README.md).
find_package(CLI11 REQUIRED)
add_executable(spot_replay spot_replay.cpp)
target_link_libraries(spot_replay PRIVATE augur::server CLI11::CLI11 nlohmann_json::nlohmann_json)
augur_strict_warnings(spot_replay)
