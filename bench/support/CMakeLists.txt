# What the daemon benchmarks share: child processes and random models.
add_library(augur_bench_support STATIC bench_support.cpp)
target_include_directories(augur_bench_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(augur_bench_support PRIVATE nlohmann_json::nlohmann_json)
augur_strict_warnings(augur_bench_support)
