# augurd benchmarks (not tests): end-to-end latency and sustained throughput against ddsperf.
# Run: build/<dir>/bench/server/augurd_bench   (see bench/server/README.md)
add_executable(augurd_bench augurd_bench.cpp)
target_link_libraries(augurd_bench PRIVATE augur_bench_support augur::dds augur::core Threads::Threads)
target_compile_definitions(augurd_bench PRIVATE
  AUGURD_PATH="$<TARGET_FILE:augurd>"
  AUGUR_LOOPBACK_CONFIG="${PROJECT_SOURCE_DIR}/config/cyclonedds-loopback.xml")
add_dependencies(augurd_bench augurd)
augur_strict_warnings(augurd_bench)
