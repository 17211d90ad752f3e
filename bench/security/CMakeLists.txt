# What DDS Security costs (not a test): latency and throughput through augurd, security off and on.
# Run: build/<dir>/bench/security/security_bench [EVENTS] [FRAMES] [AGENTS]  (bench/security/README.md)
add_executable(security_bench security_bench.cpp)
target_link_libraries(security_bench PRIVATE augur_bench_support augur::dds augur::core)
target_compile_definitions(security_bench PRIVATE
  AUGURD_PATH="$<TARGET_FILE:augurd>"
  AUGUR_CLI_PATH="$<TARGET_FILE:augur>")
add_dependencies(security_bench augurd augur)
augur_strict_warnings(security_bench)
