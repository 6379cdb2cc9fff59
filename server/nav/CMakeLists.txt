# What the robot does: the Navigator (goals, missions, route legs), route progress and stall
# recovery, the planner worker thread, the 40 Hz control loop with its real-time set-up, and the
# loop's side of localization (hand-off, trust rule, the filter run synchronously offline).
add_library(safenav_nav STATIC
  navigator.cpp
  route_progress.cpp
  back_off.cpp
  planner_worker.cpp
  control_loop.cpp
  realtime.cpp
  localization_core.cpp
  localization_guard.cpp
  localization_link.cpp
)
target_link_libraries(safenav_nav
  PUBLIC safenav_server_protocol safenav_server_params safenav_controller safenav_maps
         safenav_hardware safenav_localization Threads::Threads
  PRIVATE spdlog::spdlog)
