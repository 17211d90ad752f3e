# What the daemon benchmarks share: child processes and random models (augur_bench_support), and
# the bench side of augurd's topics (augur_bench_traffic, track_traffic.hpp).
add_library(augur_bench_support STATIC bench_support.cpp)
target_include_directories(augur_bench_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(augur_bench_support PRIVATE nlohmann_json::nlohmann_json)
augur_strict_warnings(augur_bench_support)

add_library(augur_bench_traffic STATIC track_traffic.cpp)
target_include_directories(augur_bench_traffic PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(augur_bench_traffic PUBLIC augur::dds)
augur_strict_warnings(augur_bench_traffic)
