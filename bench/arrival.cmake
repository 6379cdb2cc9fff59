# The arrival benchmark (issue #15): safenav-arrival runs offline missions between oracle-
# reachable start/goal pairs on the test maps and generated buildings. Figures in
# docs/benchmarks.md "Arrival".
add_library(safenav_arrival STATIC
  ${CMAKE_CURRENT_LIST_DIR}/arrival/building_maps.cpp
  ${CMAKE_CURRENT_LIST_DIR}/arrival/reachability.cpp)
target_link_libraries(safenav_arrival PUBLIC safenav_maps)

find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
add_executable(safenav-arrival ${CMAKE_CURRENT_LIST_DIR}/arrival/arrival_main.cpp
                               ${CMAKE_CURRENT_LIST_DIR}/arrival/draw_run.cpp)
target_link_libraries(safenav-arrival PRIVATE safenav_arrival safenav_mission ${OpenCV_LIBS})
target_include_directories(safenav-arrival SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
set(SAFENAV_TEST_MAPS_DIR "${CMAKE_SOURCE_DIR}/tests/data/maps" CACHE PATH
    "The test maps (tests/data/maps/<folder>/<file>.yaml) the arrival benchmark drives on")
target_compile_definitions(safenav-arrival PRIVATE
  SAFENAV_TEST_MAPS_DIR="${SAFENAV_TEST_MAPS_DIR}"
  SAFENAV_DEFAULT_MAP="${CMAKE_SOURCE_DIR}/maps/default/depot.yaml")

# A representative subset for CI (about a minute): the bundled depot map, two test maps, one
# office and one hall of reporting seeds, 3 pairs each; zero violations and collisions, and a
# floor on the reached share (below the issue's 98 % target until the controller's
# robustness work lands: see docs/benchmarks.md "Arrival").
add_test(NAME arrival.subset
         COMMAND safenav-arrival --families real,office,hall --seeds 101 --pairs 3
                 --only "nav2_depot|aws_small_house|office|hall" --min-reached 60
                 --smooth 1.22 --ideal-sim)
set_tests_properties(arrival.subset PROPERTIES LABELS "server;integration" TIMEOUT 300)

# The same subset on the simulated real base (50 ms delay, lag, drifting odometry, late laser):
# only safety is asserted (zero violations and collisions); what it reaches is reported. No
# minimum: on odometry alone the drift decides (office-s101 0/3 on this subset); the minimum is
# asserted below, with laser localization in the loop (docs/benchmarks.md "Arrival").
add_test(NAME arrival.subset_real_base
         COMMAND safenav-arrival --families real,office,hall --seeds 101 --pairs 3
                 --only "nav2_depot|aws_small_house|office|hall" --min-reached 0
                 --smooth 1.22)
set_tests_properties(arrival.subset_real_base PROPERTIES LABELS "server;integration" TIMEOUT 300)

# The same subset with laser localization in the loop (issue #17): zero violations and
# collisions, and at least 2 of 3 goals on every map (the ideal base's floor; it reached 12/12).
add_test(NAME arrival.subset_real_base_localized
         COMMAND safenav-arrival --families real,office,hall --seeds 101 --pairs 3
                 --only "nav2_depot|aws_small_house|office|hall" --min-reached 60
                 --smooth 1.22 --localization)
set_tests_properties(arrival.subset_real_base_localized PROPERTIES LABELS "server;integration"
                     TIMEOUT 300)
