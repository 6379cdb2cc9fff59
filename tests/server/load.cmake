# The server under load, over TLS, across a restart, and the lease keep-alive: each suite
# starts its own `safenav --port 0` on 127.0.0.1 (see tests/server/safenav_server.py).
# Included by tests/server/CMakeLists.txt.

if(TARGET safenav_runtime)
  add_executable(server_realtime_test realtime_test.cpp)
  target_link_libraries(server_realtime_test PRIVATE safenav_runtime GTest::gmock_main)
  safenav_discover_tests(server_realtime_test LABELS "server;unit" DISCOVERY_TIMEOUT 60)
endif()

if(TARGET safenav)
  foreach(suite api_keepalive api_tls api_restart)
    safenav_python_suite(${suite})
  endforeach()
  safenav_python_suite(api_load TIMEOUT 180 LABELS load)
endif()
