# Localization: the Monte Carlo localizer against oracles written here (brute-force surface
# distances, the motion model's closed-form moments) and on simulated drives (drive_scenario:
# PRM tours, a pure-pursuit unicycle, the simulated laser on the true pose, drifting odometry).
# The scenario library is shared with bench/bench_localization.cpp.
add_library(safenav_localization_scenario STATIC drive_scenario.cpp)
target_link_libraries(safenav_localization_scenario PUBLIC safenav_localization safenav_maps)

add_executable(test_localization
  test_likelihood_field.cpp
  test_beam_selection.cpp
  test_motion_model.cpp
  test_kld.cpp
  test_localizer.cpp)
target_link_libraries(test_localization PRIVATE safenav_localization_scenario GTest::gtest_main)
gtest_discover_tests(test_localization PROPERTIES LABELS "localization" DISCOVERY_TIMEOUT 120)

# Its own executable: it replaces the global operator new to count allocations.
add_executable(test_localization_no_alloc test_no_alloc.cpp)
target_link_libraries(test_localization_no_alloc PRIVATE safenav_localization GTest::gtest_main)
gtest_discover_tests(test_localization_no_alloc PROPERTIES LABELS "localization")
