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
