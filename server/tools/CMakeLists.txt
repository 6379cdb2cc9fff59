# Figures drawn from offline missions (not part of the server process).
add_executable(safenav_fig3 fig3_main.cpp)
target_link_libraries(safenav_fig3 PRIVATE safenav_mission safenav_controller_sim CLI11::CLI11)
