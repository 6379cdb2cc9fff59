# The CLF-CBF-QP control law: pure computation, no I/O. Depends on Eigen only.
# Sources, one per line.
add_library(safenav_controller STATIC
  qp_solver.cpp
  controller_params.cpp
  polar_state.cpp
  clf.cpp
  cbf.cpp
  obstacles.cpp
  obstacle_tracker.cpp
  qp_problem.cpp
  controller.cpp
  route_follower.cpp
)
target_link_libraries(safenav_controller PUBLIC Eigen3::Eigen)
add_subdirectory(tools)
