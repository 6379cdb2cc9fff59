# Google Benchmark programs. Figures are quoted in docs/benchmarks.md; tests never time.
find_package(benchmark REQUIRED)
add_compile_definitions(SAFENAV_SHARED_DIR="${SAFENAV_SHARED_DIR}")

# Each area lists its benchmark programs in bench/<area>.cmake.
foreach(area controller maps hardware server arrival)
  include(${CMAKE_CURRENT_SOURCE_DIR}/${area}.cmake OPTIONAL)
endforeach()
