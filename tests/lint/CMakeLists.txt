# clang-format --dry-run --Werror over every C++ file we own.
add_test(NAME lint.clang_format
         COMMAND ${CMAKE_SOURCE_DIR}/tests/lint/check_format.sh ${CMAKE_SOURCE_DIR})
set_tests_properties(lint.clang_format PROPERTIES LABELS lint)

# Includes follow the one-way dependencies of docs/architecture.md (a folder includes only
# the folders below it).
add_test(NAME lint.layers
         COMMAND ${SAFENAV_DEBIAN_PYTHON} ${CMAKE_SOURCE_DIR}/tests/lint/check_layers.py ${CMAKE_SOURCE_DIR})
set_tests_properties(lint.layers PROPERTIES LABELS lint)
