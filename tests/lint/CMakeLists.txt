# clang-format --dry-run --Werror over every C++ file we own.
add_test(NAME lint.clang_format
         COMMAND ${CMAKE_SOURCE_DIR}/tests/lint/check_format.sh ${CMAKE_SOURCE_DIR})
set_tests_properties(lint.clang_format PROPERTIES LABELS lint)

# Includes follow the one-way dependencies of docs/architecture.md (a folder includes only
# the folders below it).
add_test(NAME lint.layers
         COMMAND ${SAFENAV_DEBIAN_PYTHON} ${CMAKE_SOURCE_DIR}/tests/lint/check_layers.py ${CMAKE_SOURCE_DIR})
set_tests_properties(lint.layers PROPERTIES LABELS lint)

# No tracked file may refer to the shared folder beside the repository (issue #14).
add_test(NAME lint.no_shared_paths
         COMMAND ${CMAKE_SOURCE_DIR}/tests/lint/check_no_shared.sh ${CMAKE_SOURCE_DIR})
set_tests_properties(lint.no_shared_paths PROPERTIES LABELS lint)
