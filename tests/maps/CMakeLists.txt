# Maps: loader, clearance, laser simulator, roadmap planner. Oracles are computed in the tests
# (own PGM reader, brute-force distances and ray casts, independent inflation and rasterisation).
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)

add_executable(test_maps
  test_support.cpp
  test_occupancy_map.cpp
  test_map_errors.cpp
  test_clearance_map.cpp
  test_clearance_overlay.cpp
  test_laser_simulator.cpp
  test_laser_tracers.cpp
  test_roadmap_planner.cpp
  test_zone_mask.cpp)
target_link_libraries(test_maps PRIVATE safenav_maps ${OpenCV_LIBS} GTest::gtest_main GTest::gmock
                      Threads::Threads)
target_include_directories(test_maps SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
gtest_discover_tests(test_maps PROPERTIES LABELS "maps" DISCOVERY_TIMEOUT 60)

# The test maps are byte for byte the upstream files listed in tests/data/maps/SOURCES.md.
add_test(NAME maps.test_data_checksums
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_test_data.sh ${CMAKE_SOURCE_DIR})
set_tests_properties(maps.test_data_checksums PROPERTIES LABELS maps)

# Issue #15: routes exactly when the clearance field's connected components (OpenCV, the oracle)
# join start and goal, on every test map and on rooms with doors 0.1 m wider than needed.
add_executable(test_route_oracle test_route_oracle.cpp)
target_link_libraries(test_route_oracle PRIVATE safenav_maps ${OpenCV_LIBS} GTest::gtest_main)
target_include_directories(test_route_oracle SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
gtest_discover_tests(test_route_oracle PROPERTIES LABELS "maps" DISCOVERY_TIMEOUT 60 TIMEOUT 600)

# Issue #19: zone masks written by the web UI load into the grid Nav2's rules give (an
# independent reader in the test), and safenav's loader agrees with it on random masks.
add_executable(zone_mask_dump zone_mask_dump.cpp)
target_link_libraries(zone_mask_dump PRIVATE safenav_maps)
find_program(SAFENAV_NODE node)
if(SAFENAV_NODE)
  add_test(NAME maps.zones_roundtrip
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/zones_roundtrip_test.py
                   ${SAFENAV_NODE} $<TARGET_FILE:zone_mask_dump> ${CMAKE_SOURCE_DIR})
  set_tests_properties(maps.zones_roundtrip PROPERTIES LABELS maps)
endif()
