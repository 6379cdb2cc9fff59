# clang-format --dry-run --Werror over every C++ file we own.
add_test(NAME lint.clang_format
         COMMAND ${CMAKE_SOURCE_DIR}/tests/lint/check_format.sh ${CMAKE_SOURCE_DIR})
set_tests_properties(lint.clang_format PROPERTIES LABELS lint)

# No tracked file may refer to the shared folder beside the repository (issue #14).
add_test(NAME lint.no_shared_paths
         COMMAND ${CMAKE_SOURCE_DIR}/tests/lint/check_no_shared.sh ${CMAKE_SOURCE_DIR})
set_tests_properties(lint.no_shared_paths PROPERTIES LABELS lint)
