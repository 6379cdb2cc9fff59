# The localization thread (server/runtime/localization_worker): fed like the control loop would
# feed it, on the depot. Included by tests/server/CMakeLists.txt.
if(TARGET safenav_runtime AND TARGET safenav_localization_scenario)
  add_executable(server_localization_worker_test
    ${CMAKE_CURRENT_SOURCE_DIR}/localization_worker_test.cpp)
  target_link_libraries(server_localization_worker_test PRIVATE safenav_runtime
                        safenav_localization_scenario GTest::gtest_main)
  safenav_discover_tests(server_localization_worker_test LABELS "server;localization"
                         DISCOVERY_TIMEOUT 60)
  # Own executable: it replaces the global operator new.
  add_executable(server_localization_worker_no_alloc_test
    ${CMAKE_CURRENT_SOURCE_DIR}/localization_worker_no_alloc_test.cpp)
  target_link_libraries(server_localization_worker_no_alloc_test PRIVATE safenav_runtime
                        GTest::gtest_main)
  safenav_discover_tests(server_localization_worker_no_alloc_test LABELS "server;localization"
                         DISCOVERY_TIMEOUT 60)
endif()

# Localization in the running robot: the trust rule, the Navigator's response, a wrong pose
# (no violation) and a kidnap on the simulated real base (tests/server/localization_nav_test.cpp).
if(TARGET safenav_mission)
  add_executable(server_localization_nav_test
    ${CMAKE_CURRENT_SOURCE_DIR}/localization_nav_test.cpp)
  target_link_libraries(server_localization_nav_test PRIVATE safenav_mission GTest::gmock_main)
  gtest_discover_tests(server_localization_nav_test
                       PROPERTIES LABELS "server;localization" DISCOVERY_TIMEOUT 60 TIMEOUT 300)
endif()
