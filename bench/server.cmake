# Server benchmarks (figures in docs/benchmarks.md § "Server").
add_executable(bench_server bench_server.cpp)
target_link_libraries(bench_server PRIVATE safenav_mission benchmark::benchmark)
