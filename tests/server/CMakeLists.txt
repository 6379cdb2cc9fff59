# Server tests: protocol parsing, parameters, the Navigator stepped offline, and the real
# server exercised over real HTTP and WebSocket connections (python3-websocket).

add_executable(server_protocol_test
  command_test.cpp
  param_table_test.cpp
)
target_link_libraries(server_protocol_test PRIVATE safenav_server_protocol GTest::gmock_main)
safenav_discover_tests(server_protocol_test LABELS "server;unit")

if(TARGET safenav_mission)
  add_executable(server_navigator_test navigator_test.cpp mission_live_test.cpp)
  target_link_libraries(server_navigator_test PRIVATE safenav_mission GTest::gmock_main)
  safenav_discover_tests(server_navigator_test LABELS "server;integration" DISCOVERY_TIMEOUT 60)
  # Stall recovery: the state machine alone and the Navigator in a deadlock (fast, unit).
  add_executable(server_recovery_test recovery_test.cpp)
  target_link_libraries(server_recovery_test PRIVATE safenav_nav GTest::gmock_main)
  safenav_discover_tests(server_recovery_test LABELS "server;unit" DISCOVERY_TIMEOUT 60)
  # depot_long.yaml offline on seeds 1..20 (1, 13, 15, 16 under sanitizers): one ctest per seed.
  add_executable(server_depot_mission_test depot_mission_test.cpp)
  target_link_libraries(server_depot_mission_test PRIVATE safenav_mission GTest::gtest_main)
  safenav_discover_tests(server_depot_mission_test LABELS "server;integration"
                         PROPERTIES TIMEOUT 120 DISCOVERY_TIMEOUT 60)
  # Teleop: validity and expiry, goal pause, and full speed at walls on the simulated real base.
  add_executable(server_teleop_test teleop_test.cpp)
  target_link_libraries(server_teleop_test PRIVATE safenav_nav GTest::gmock_main)
  safenav_discover_tests(server_teleop_test LABELS "server;integration" PROPERTIES DISCOVERY_TIMEOUT 60)
  # Own executable: it replaces the global operator new (per-thread allocation counter).
  add_executable(server_control_loop_no_alloc_test control_loop_no_alloc_test.cpp)
  target_link_libraries(server_control_loop_no_alloc_test PRIVATE safenav_runtime GTest::gtest_main)
  safenav_discover_tests(server_control_loop_no_alloc_test LABELS "server;integration"
                         DISCOVERY_TIMEOUT 60)
  # Issue #18: a live recording has one frame per control cycle (FrameRing -> Recorder).
  add_executable(server_recording_frames_test recording_frames_test.cpp)
  target_link_libraries(server_recording_frames_test PRIVATE safenav_runtime GTest::gtest_main)
  safenav_discover_tests(server_recording_frames_test LABELS "server;recording;integration"
                         DISCOVERY_TIMEOUT 60)
endif()

if(TARGET safenav_api)
  # The plot history the server keeps for reloaded pages (GET /api/v1/plots).
  add_executable(server_plot_history_test plot_history_test.cpp)
  target_link_libraries(server_plot_history_test PRIVATE safenav_api GTest::gtest_main)
  safenav_discover_tests(server_plot_history_test LABELS "server;unit" PROPERTIES DISCOVERY_TIMEOUT 60)
endif()

if(TARGET safenav-mission)
  # A mission whose goal cannot be reached must make the client exit non-zero (1).
  add_test(NAME server.mission_failure_exits_nonzero
           COMMAND sh -c "'$<TARGET_FILE:safenav-mission>' --offline --map '${CMAKE_SOURCE_DIR}/tests/data/maps/aws_bookstore/map.yaml' '${CMAKE_CURRENT_SOURCE_DIR}/missions/unreachable.yaml' --report '${CMAKE_CURRENT_BINARY_DIR}/unreachable_report.json'; test $? -eq 1 && grep -q '\"reached\": false' '${CMAKE_CURRENT_BINARY_DIR}/unreachable_report.json'")
  set_tests_properties(server.mission_failure_exits_nonzero PROPERTIES LABELS "server;integration")
  # The example mission (waits and a parameter change included) completes: exit 0.
  add_test(NAME server.mission_depot_tour
           COMMAND $<TARGET_FILE:safenav-mission> --offline ${CMAKE_CURRENT_SOURCE_DIR}/missions/depot_tour.yaml
                   --report ${CMAKE_CURRENT_BINARY_DIR}/depot_tour_report.json)
  set_tests_properties(server.mission_depot_tour PROPERTIES LABELS "server;integration")
endif()

if(TARGET safenav_fig3)
  # Fig. 3: five waypoints on the depot map; exit 0 only if all were reached with zero clearance
  # violations and no collision. The report must list five reached goals and the PNG must exist.
  set(_fig3_dir ${CMAKE_CURRENT_BINARY_DIR}/fig3)
  add_test(NAME server.fig3_depot_waypoints
           COMMAND sh -c "mkdir -p '${_fig3_dir}' && '$<TARGET_FILE:safenav_fig3>' --out '${_fig3_dir}/fig3.png' > '${_fig3_dir}/report.json' && test -s '${_fig3_dir}/fig3.png' && test $(grep -c '\"reached\": true' '${_fig3_dir}/report.json') -eq 5 && ! grep -q '\"violations\": [1-9]' '${_fig3_dir}/report.json'")
  set_tests_properties(server.fig3_depot_waypoints PROPERTIES LABELS "server;integration")
endif()

# safenav_python_suite(<suite> [TIMEOUT s] [LABELS l...]): tests/server/test_<suite>.py as the
# ctest server.<suite>, run by Debian's python3 against the built safenav (and safenav-mission);
# each suite starts its own `safenav --port 0` on 127.0.0.1 (safenav_server.py).
function(safenav_python_suite suite)
  cmake_parse_arguments(S "" "TIMEOUT" "LABELS" ${ARGN})
  if(NOT S_TIMEOUT)
    set(S_TIMEOUT 240)
  endif()
  set(env "SAFENAV_BIN=$<TARGET_FILE:safenav>;SAFENAV_SOURCE_DIR=${CMAKE_SOURCE_DIR}")
  if(TARGET safenav-mission)
    list(APPEND env "SAFENAV_MISSION_BIN=$<TARGET_FILE:safenav-mission>")
  endif()
  add_test(NAME server.${suite}
           COMMAND ${SAFENAV_DEBIAN_PYTHON} -m unittest -v test_${suite}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set(labels server api ${S_LABELS})
  set_tests_properties(server.${suite} PROPERTIES
    LABELS "${labels}" TIMEOUT ${S_TIMEOUT} ENVIRONMENT "${env}")
endfunction()

if(TARGET safenav)
  foreach(suite api_ws api_http api_access api_security)
    safenav_python_suite(${suite})
  endforeach()
endif()

if(TARGET safenav AND TARGET safenav-mission)
  # mission_live: safenav-mission --server against a real safenav (simulation): a 3-goal
  # mission with a wait and a parameter change completes; a killed server, an emergency stop and
  # a refused goal each end the run non-zero with the reason.
  # sim_load_map: load_map swaps the simulated world (laser, collisions), robot stopped.
  foreach(suite mission_live sim_load_map)
    safenav_python_suite(${suite} TIMEOUT 300)
  endforeach()
endif()

include(${CMAKE_CURRENT_SOURCE_DIR}/safety.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/devices.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/load.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/localization.cmake OPTIONAL)

# Zones (issue #19): speed cap in the Navigator and on the simulated real base, keepout exit.
if(TARGET safenav_mission)
  add_executable(server_zones_test zones_test.cpp)
  target_link_libraries(server_zones_test PRIVATE safenav_mission GTest::gtest_main)
  safenav_discover_tests(server_zones_test LABELS "server;integration" DISCOVERY_TIMEOUT 60)
endif()
