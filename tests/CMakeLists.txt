find_package(GTest REQUIRED)
find_package(nlohmann_json REQUIRED)
include(GoogleTest)
include(${CMAKE_CURRENT_SOURCE_DIR}/discover_tests.cmake)

# Test sources compile at -O1 (after the build type's -O2/-O3, so it wins): the code under test
# is the libraries', built with the build type's flags, while a GoogleTest source at -O3 costs
# about twice the CPU of -O1 (11.5 s vs 6.0 s for test_occupancy_map.cpp) for nothing the tests
# measure. CI builds every test twice without a compiler cache, so this is most of its budget.
add_compile_options(-O1)

# Tests find their data in the repository (tests/data, maps/default) through the source root;
# the qp-bench set is generated into the build tree (tests/controller/CMakeLists.txt).
add_compile_definitions(SAFENAV_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

# The Debian python3 that owns python3-cvxopt and python3-numpy (not whatever python3 is on PATH).
set(SAFENAV_DEBIAN_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with python3-cvxopt")

foreach(area lint controller maps localization hardware server recording web fuzz)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()

# SAFENAV_PCH (clang builds, see the top-level CMakeLists.txt): one precompiled header for every
# GoogleTest executable. GoogleTest/GoogleMock, Eigen's core, nlohmann-json and the standard
# headers the tests use are parsed and instantiated once per build instead of once per test
# source (~3 s of CPU per source under ASan; CI builds without a compiler cache). The consumers
# reuse the PCH of safenav_test_pch, so they must compile with its flags: they all sit below this
# directory (same definitions) and take no per-target compile options. A consumer may add
# definitions of its own (clang accepts extra macros) as long as no PCH header reads them.
# -Winvalid-pch: GCC, if enabled there, says so when it falls back to parsing the headers.
if(SAFENAV_PCH)
  set(_pch_anchor ${CMAKE_CURRENT_BINARY_DIR}/test_pch_anchor.cpp)
  file(CONFIGURE OUTPUT ${_pch_anchor} CONTENT "// Owner of the tests' precompiled header.\n")
  add_library(safenav_test_pch OBJECT ${_pch_anchor})
  target_link_libraries(safenav_test_pch PRIVATE GTest::gmock GTest::gtest Eigen3::Eigen
                                                 nlohmann_json::nlohmann_json)
  target_precompile_headers(safenav_test_pch PRIVATE
    <gmock/gmock.h> <gtest/gtest.h> <Eigen/Core> <nlohmann/json.hpp>
    <algorithm> <array> <atomic> <chrono> <cmath> <cstdint> <cstdio> <cstdlib> <cstring>
    <filesystem> <fstream> <functional> <limits> <map> <memory> <numbers> <random> <set>
    <sstream> <stdexcept> <string> <string_view> <thread> <vector>)
  target_compile_options(safenav_test_pch PRIVATE -Winvalid-pch)

  # Every executable defined below tests/ that links GoogleTest reuses it.
  function(_safenav_targets_below dir out)
    get_property(targets DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
    get_property(subdirs DIRECTORY ${dir} PROPERTY SUBDIRECTORIES)
    foreach(sub IN LISTS subdirs)
      _safenav_targets_below(${sub} more)
      list(APPEND targets ${more})
    endforeach()
    set(${out} ${targets} PARENT_SCOPE)
  endfunction()
  _safenav_targets_below(${CMAKE_CURRENT_SOURCE_DIR} _test_targets)
  foreach(t IN LISTS _test_targets)
    get_target_property(type ${t} TYPE)
    get_target_property(libs ${t} LINK_LIBRARIES)
    if(type STREQUAL "EXECUTABLE" AND libs MATCHES "GTest::")
      target_precompile_headers(${t} REUSE_FROM safenav_test_pch)
      target_compile_options(${t} PRIVATE -Winvalid-pch)
    endif()
  endforeach()
endif()
