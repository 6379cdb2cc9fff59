# The server under load, over TLS, across a restart, and the lease keep-alive: each suite
# starts its own `safenav --port 0` on 127.0.0.1 (see tests/server/safenav_server.py).
# Included by tests/server/CMakeLists.txt.

if(TARGET safenav_server)
  add_executable(server_realtime_test realtime_test.cpp)
  target_link_libraries(server_realtime_test PRIVATE safenav_server GTest::gmock_main)
  gtest_discover_tests(server_realtime_test PROPERTIES LABELS "server;unit" DISCOVERY_TIMEOUT 60)
endif()

if(TARGET safenav)
  foreach(suite api_keepalive api_load api_tls api_restart)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_${suite}.py)
      add_test(NAME server.${suite}
               COMMAND ${SAFENAV_DEBIAN_PYTHON} -m unittest -v test_${suite}
               WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
      set_tests_properties(server.${suite} PROPERTIES
        LABELS "server;api"
        TIMEOUT 240
        ENVIRONMENT "SAFENAV_BIN=$<TARGET_FILE:safenav>;SAFENAV_SHARED_DIR=${SAFENAV_SHARED_DIR};SAFENAV_SOURCE_DIR=${CMAKE_SOURCE_DIR}")
    endif()
  endforeach()
  if(TEST server.api_load)
    set_tests_properties(server.api_load PROPERTIES LABELS "server;api;load" TIMEOUT 180)
  endif()
endif()
