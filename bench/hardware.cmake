# Hardware benchmarks (included by bench/CMakeLists.txt). One program per line.

# --- RMP 200 ---
add_executable(bench_hardware_rmp ${CMAKE_CURRENT_LIST_DIR}/bench_hardware_rmp.cpp)
target_link_libraries(bench_hardware_rmp PRIVATE safenav_hardware benchmark::benchmark)

# --- Hokuyo SCIP 2.0 ---
add_executable(bench_hardware_scip ${CMAKE_CURRENT_LIST_DIR}/bench_hardware_scip.cpp)
target_link_libraries(bench_hardware_scip PRIVATE safenav_hardware benchmark::benchmark)

# --- simulator ---
add_executable(bench_hardware_sim ${CMAKE_CURRENT_LIST_DIR}/bench_hardware_sim.cpp)
target_link_libraries(bench_hardware_sim PRIVATE safenav_hardware benchmark::benchmark)
