# libFuzzer targets (clang, SAFENAV_FUZZ=ON). Each runs for a bounded time as a ctest test,
# starting from its seed corpus in tests/fuzz/corpus/<name>/; inputs that once crashed are kept
# there as regression cases.
if(NOT SAFENAV_FUZZ)
  return()
endif()

set(SAFENAV_FUZZ_SECONDS 20 CACHE STRING "Seconds each fuzz target runs in ctest")

# safenav_add_fuzzer(<name> SOURCES <files...> LIBS <targets...>)
function(safenav_add_fuzzer name)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(fuzz_${name} ${F_SOURCES})
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_${name} PRIVATE ${F_LIBS})
  set(corpus ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  set(work ${CMAKE_CURRENT_BINARY_DIR}/corpus_${name})
  # The fuzzer writes new inputs to a scratch copy; the seed corpus in the tree stays read-only.
  add_test(NAME fuzz.${name}
           COMMAND sh -c "mkdir -p '${work}' && exec '$<TARGET_FILE:fuzz_${name}>' -max_total_time=${SAFENAV_FUZZ_SECONDS} -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix='${CMAKE_CURRENT_BINARY_DIR}/${name}-' '${work}' '${corpus}'")
  set_tests_properties(fuzz.${name} PROPERTIES LABELS fuzz TIMEOUT 300)
endfunction()

# Each area declares its fuzz targets in tests/fuzz/<area>.cmake.
foreach(area controller maps hardware server safety)
  include(${CMAKE_CURRENT_SOURCE_DIR}/${area}.cmake OPTIONAL)
endforeach()
