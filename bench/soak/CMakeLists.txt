# Load and soak (not a test, except the 60-second version registered in tests/server): AGENTS
# agents at RATE Hz through augurd; RSS must stay flat and no estimate may be lost.
# Run: build/<dir>/bench/soak/soak_bench [SECONDS] [AGENTS] [RATE] [CSV] [DOMAIN]  (bench/soak/README.md)
add_executable(soak_bench soak_bench.cpp)
target_link_libraries(soak_bench PRIVATE augur_bench_traffic augur_bench_support augur::dds augur::core)
target_compile_definitions(soak_bench PRIVATE AUGURD_PATH="$<TARGET_FILE:augurd>")
add_dependencies(soak_bench augurd)
augur_strict_warnings(soak_bench)
# The CI's 60-second version, with the same checks (label "soak"; release preset only, as the
# benchmarks are not built under the sanitizers).
if(AUGUR_BUILD_TESTS)
  add_test(NAME soak.augurd_60s COMMAND soak_bench 60 1000 10 ${CMAKE_CURRENT_BINARY_DIR}/soak-60s.csv 156)
  set_tests_properties(soak.augurd_60s PROPERTIES LABELS "system;soak" TIMEOUT 180)
endif()
