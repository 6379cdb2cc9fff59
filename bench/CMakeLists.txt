# Google Benchmark programs. Figures are quoted in docs/benchmarks.md; tests never time.
find_package(benchmark REQUIRED)
# The benchmarks read the repository's maps (tests/data/maps, maps/default) and, by default, the
# qp-bench set that the controller.qp_bench_generate ctest fixture writes into the build tree
# (environment variable SAFENAV_QPB_DIR: another set of the same format, docs/benchmarks.md).
add_compile_definitions(SAFENAV_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                        SAFENAV_QPB_FIXTURE_DIR="${CMAKE_BINARY_DIR}/tests/controller/qp_bench")

# Each area lists its benchmark programs in bench/<area>.cmake.
foreach(area controller maps localization hardware server arrival)
  include(${CMAKE_CURRENT_SOURCE_DIR}/${area}.cmake OPTIONAL)
endforeach()
