# Tests of the safety branch's modules: server/security (tokens, roles, lease, limits, origin,
# listen policy, TLS checks) and server/logging (run log, audit log). Included by
# tests/server/CMakeLists.txt.

# The libraries normally come from server/CMakeLists.txt; build them here if it does not (yet).
foreach(lib security logging)
  if(NOT TARGET safenav_${lib})
    add_subdirectory(${CMAKE_SOURCE_DIR}/server/${lib} ${CMAKE_BINARY_DIR}/server/${lib})
  endif()
endforeach()

find_package(GTest REQUIRED)
find_package(OpenSSL REQUIRED)
include(GoogleTest)

# safenav_safety_test(<name> <libs...>): tests/server/<name>.cpp as its own executable.
function(safenav_safety_test name)
  add_executable(${name} ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gmock GTest::gtest_main)
  safenav_discover_tests(${name} LABELS "server;unit;safety" TEST_PREFIX "${name}."
                         DISCOVERY_TIMEOUT 60)
endfunction()

safenav_safety_test(security_auth_test safenav_security)
target_compile_definitions(security_auth_test PRIVATE
                           SAFENAV_TOKEN_TOOL="$<TARGET_FILE:safenav-token>")
add_dependencies(security_auth_test safenav-token)
safenav_safety_test(security_roles_test safenav_security)
safenav_safety_test(security_listen_test safenav_security)
safenav_safety_test(security_tls_test safenav_security OpenSSL::Crypto)
safenav_safety_test(security_lease_test safenav_security)
safenav_safety_test(security_rate_limit_test safenav_security)
safenav_safety_test(security_origin_test safenav_security)
safenav_safety_test(security_config_test safenav_security)
safenav_safety_test(security_access_controller_test safenav_security)
safenav_safety_test(logging_run_log_test safenav_logging)
safenav_safety_test(logging_audit_log_test safenav_logging)
# Issue #16: the access state machine against a reference model (random interleavings).
safenav_safety_test(security_access_property_test safenav_security)
