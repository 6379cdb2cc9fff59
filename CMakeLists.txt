cmake_minimum_required(VERSION 3.25)
project(safenav VERSION 0.1.0 LANGUAGES CXX)

# Release unless asked otherwise: the control loop and the benchmarks are meant to run optimised.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(SAFENAV_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SAFENAV_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
option(SAFENAV_BENCHMARKS "Build the Google Benchmark programs" ON)
# Precompiled headers for the tests (tests/CMakeLists.txt): clang only. GCC 12 does not keep
# `#pragma GCC diagnostic` state in a PCH (GCC PR 64117), so libstdc++'s own suppressions are
# lost and -Warray-bounds false positives from <string> appear in files that build clean without.
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  set(_pch_default ON)
else()
  set(_pch_default OFF)
endif()
option(SAFENAV_PCH "Precompiled headers for the test executables (faster cold builds)"
       ${_pch_default})

add_compile_options(-Wall -Wextra -Wpedantic)

# Link with lld, else gold: GNU ld (bfd) spends about three times their CPU on our executables,
# and there are ~50 of them per build (tests, tools), each linked with debug info under ASan.
set(SAFENAV_LINKER "auto" CACHE STRING "Linker for -fuse-ld= (auto: lld, else gold, else default)")
if(SAFENAV_LINKER STREQUAL "auto")
  include(CheckLinkerFlag)
  foreach(ld lld gold)
    check_linker_flag(CXX -fuse-ld=${ld} SAFENAV_HAVE_LD_${ld})
    if(SAFENAV_HAVE_LD_${ld})
      add_link_options(-fuse-ld=${ld})
      break()
    endif()
  endforeach()
elseif(SAFENAV_LINKER)
  add_link_options(-fuse-ld=${SAFENAV_LINKER})
endif()
if(SAFENAV_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(SAFENAV_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SAFENAV_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  # Coverage instrumentation everywhere, so the fuzzers are guided by the libraries they call;
  # only the fuzz executables link libFuzzer's main (tests/fuzz/CMakeLists.txt).
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)

# Every target includes from the repository root: #include "controller/qp_solver.hpp".
# Which folder may use which is enforced by what each target links, and stated in docs/architecture.md.
include_directories(${CMAKE_SOURCE_DIR})

enable_testing()

# Dependencies point one way: controller <- maps <- hardware <- server; localization uses
# controller and maps, and server uses it.
add_subdirectory(controller)
add_subdirectory(maps)
add_subdirectory(localization)
add_subdirectory(hardware)
add_subdirectory(server)
add_subdirectory(tests)
if(SAFENAV_BENCHMARKS)
  add_subdirectory(bench)
endif()
