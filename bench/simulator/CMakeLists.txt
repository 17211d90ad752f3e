# Benchmarks of augur-sim: real-time factor of whole episodes, and the cost of one laser scan.
add_executable(sim_bench sim_bench.cpp)
target_link_libraries(sim_bench PRIVATE augur::sim benchmark::benchmark)
target_compile_definitions(sim_bench PRIVATE AUGUR_SIM_DIR="${PROJECT_SOURCE_DIR}/simulator")
augur_strict_warnings(sim_bench)
