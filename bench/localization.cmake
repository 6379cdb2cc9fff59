# Localization benchmarks (included by bench/CMakeLists.txt): one filter update (1081-beam scan,
# 2000 particles), the global spread's first update, and tracking accuracy on every test map
# against pure odometry. Figures in docs/localization.md.
add_executable(bench_localization ${CMAKE_CURRENT_LIST_DIR}/bench_localization.cpp)
target_link_libraries(bench_localization PRIVATE safenav_localization_scenario
                      benchmark::benchmark)
target_compile_definitions(bench_localization PRIVATE SAFENAV_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

# One-off check of the sensor model on a real CARMEN log given on the command line (not a
# test; the log is not part of the repository and is never copied into it): docs/localization.md.
add_executable(localization_carmen_check ${CMAKE_CURRENT_LIST_DIR}/localization_carmen_check.cpp)
target_link_libraries(localization_carmen_check PRIVATE safenav_localization_scenario)
