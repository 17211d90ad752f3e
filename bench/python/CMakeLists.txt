# bench/python: the Python package's benchmark (bench.py, vs pomegranate 0.14) and its C++ side,
# which times the same core calls on the same data to measure the Python call overhead.
add_executable(augur_python_core_timing core_timing.cpp)
target_link_libraries(augur_python_core_timing PRIVATE augur::core)
augur_strict_warnings(augur_python_core_timing)
