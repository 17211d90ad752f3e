# augurd benchmarks (not tests): end-to-end latency and sustained throughput against ddsperf.
# Run: build/<dir>/bench/server/augurd_bench   (see bench/server/README.md)
# The latency floor: augurd's topics, types and QoS with nothing else (null_echo.cpp).
add_executable(augur_null_echo null_echo.cpp)
target_link_libraries(augur_null_echo PRIVATE augur::dds)
augur_strict_warnings(augur_null_echo)

add_executable(augurd_bench augurd_bench.cpp)
target_link_libraries(augurd_bench PRIVATE augur_bench_traffic augur_bench_support augur::dds augur::core Threads::Threads)
target_compile_definitions(augurd_bench PRIVATE
  AUGURD_PATH="$<TARGET_FILE:augurd>"
  AUGUR_NULL_ECHO_PATH="$<TARGET_FILE:augur_null_echo>"
  AUGUR_LOOPBACK_CONFIG="${PROJECT_SOURCE_DIR}/config/cyclonedds-loopback.xml")
add_dependencies(augurd_bench augurd augur_null_echo)
augur_strict_warnings(augurd_bench)

# Sustained ingest throughput in steady state, with per-thread CPU (ingest_bench.cpp).
add_executable(augurd_ingest_bench ingest_bench.cpp)
target_link_libraries(augurd_ingest_bench PRIVATE augur_bench_traffic augur_bench_support augur::core Threads::Threads)
target_compile_definitions(augurd_ingest_bench PRIVATE
  AUGURD_PATH="$<TARGET_FILE:augurd>"
  AUGUR_LOOPBACK_CONFIG="${PROJECT_SOURCE_DIR}/config/cyclonedds-loopback.xml")
add_dependencies(augurd_ingest_bench augurd)
# The secured configuration (secure_workers2_) makes its profile with `augur security init`.
if(TARGET augur)
  target_compile_definitions(augurd_ingest_bench PRIVATE AUGUR_CLI_PATH="$<TARGET_FILE:augur>")
  add_dependencies(augurd_ingest_bench augur)
else()
  target_compile_definitions(augurd_ingest_bench PRIVATE AUGUR_CLI_PATH="")
endif()
augur_strict_warnings(augurd_ingest_bench)

# Hot-standby takeover and shard scaling across network namespaces (failover_bench.cpp; needs
# root, skips otherwise). It drives augurd with the server system tests' own support
# (tests/server: processes, the test bus, the namespaces and the estimate ledger), so that the
# tests and the benchmark measure with one piece of code.
if(TARGET augur)
  add_executable(failover_bench
    failover_bench.cpp
    ${PROJECT_SOURCE_DIR}/tests/server/system_support.cpp
    ${PROJECT_SOURCE_DIR}/tests/server/netns_support.cpp
    ${PROJECT_SOURCE_DIR}/tests/server/failover_support.cpp)
  target_include_directories(failover_bench PRIVATE
    ${PROJECT_SOURCE_DIR}/tests/server ${PROJECT_SOURCE_DIR}/server/src)
  target_link_libraries(failover_bench PRIVATE
    augur_bench_traffic augur_bench_support augur::dds augur::core Threads::Threads)
  target_compile_definitions(failover_bench PRIVATE
    AUGURD_PATH="$<TARGET_FILE:augurd>" AUGUR_CLI_PATH="$<TARGET_FILE:augur>")
  add_dependencies(failover_bench augurd augur)
  augur_strict_warnings(failover_bench)
endif()
