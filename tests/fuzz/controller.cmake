# Controller fuzz targets (included by tests/fuzz/CMakeLists.txt when SAFENAV_FUZZ=ON).
safenav_add_fuzzer(controller_step SOURCES ${CMAKE_CURRENT_LIST_DIR}/fuzz_controller_step.cpp
                   LIBS safenav_controller)
safenav_add_fuzzer(obstacle_tracker SOURCES ${CMAKE_CURRENT_LIST_DIR}/fuzz_obstacle_tracker.cpp
                   LIBS safenav_controller)
