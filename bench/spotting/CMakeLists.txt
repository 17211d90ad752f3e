# Offline study of augurd's spotter: a recording through the shard, no DDS (bench/spotting/README.md).
find_package(CLI11 REQUIRED)
add_executable(spot_replay spot_replay.cpp)
target_link_libraries(spot_replay PRIVATE augur::server CLI11::CLI11 nlohmann_json::nlohmann_json)
augur_strict_warnings(spot_replay)

# The scoring cost per event: frames through one Shard, timed, no DDS (shard_bench.cpp).
add_executable(shard_bench shard_bench.cpp)
target_link_libraries(shard_bench PRIVATE augur::server augur_bench_support CLI11::CLI11)
augur_strict_warnings(shard_bench)
