# safenav_discover_tests(<target> LABELS "<l1;l2;...>" [gtest_discover_tests arguments...]):
# gtest_discover_tests with a list of labels. CMake < 3.28 flattens a list given inside its
# PROPERTIES (`PROPERTIES LABELS "a;b"` labels the tests "a" only, and "b" becomes a property
# name), so `ctest -L b` selected none of them. Here the labels are set by a ctest include file
# that runs after the target's discovery file and sees the discovered names in <target>_TESTS.
# Included by tests/CMakeLists.txt; every GoogleTest executable below tests/ uses it.
function(safenav_discover_tests target)
  # PARSE_ARGV keeps the quoted list "a;b" one argument (ARGN would flatten it, as above).
  cmake_parse_arguments(PARSE_ARGV 1 D "" "LABELS" "")
  if(NOT D_LABELS)
    message(FATAL_ERROR "safenav_discover_tests(${target}): LABELS is required")
  endif()
  gtest_discover_tests(${target} ${D_UNPARSED_ARGUMENTS})
  set(labels_file ${CMAKE_CURRENT_BINARY_DIR}/${target}_labels.cmake)
  file(WRITE ${labels_file}
       "if(${target}_TESTS)\n"
       "  set_tests_properties(\${${target}_TESTS} PROPERTIES LABELS \"${D_LABELS}\")\n"
       "endif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${labels_file})
endfunction()
