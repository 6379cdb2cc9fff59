# Maps benchmarks (included by bench/CMakeLists.txt): load + clearance, roadmap build and query,
# simulated scans. Figures in docs/benchmarks.md.
add_executable(bench_maps ${CMAKE_CURRENT_LIST_DIR}/bench_maps.cpp)
target_link_libraries(bench_maps PRIVATE safenav_maps safenav_arrival benchmark::benchmark)
