# The live-tunable parameter table (names, units, ranges, validation) and the snapshot the
# control thread reads without waiting. Pure.
add_library(safenav_server_params STATIC server_params.cpp)
target_link_libraries(safenav_server_params PUBLIC safenav_controller)
