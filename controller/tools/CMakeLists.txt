# Closed-loop simulation support (tests, Fig. 2, Monte-Carlo, benchmark). Not part of the
# control law: it may allocate and use the standard library freely.
add_library(safenav_controller_sim STATIC
  sim_world.cpp
  baseline.cpp
  png_writer.cpp
  plot.cpp
)
target_link_libraries(safenav_controller_sim PUBLIC safenav_controller)

add_executable(safenav_montecarlo montecarlo_main.cpp)
target_link_libraries(safenav_montecarlo PRIVATE safenav_controller_sim)

add_executable(safenav_fig2 fig2_main.cpp)
target_link_libraries(safenav_fig2 PRIVATE safenav_controller_sim)

add_executable(safenav_walking_person walking_person_main.cpp)
target_link_libraries(safenav_walking_person PRIVATE safenav_controller_sim)
