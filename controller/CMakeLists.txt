# The CLF-CBF-QP control law: pure computation, no I/O. Depends on Eigen only.
# Sources, one per line.
add_library(safenav_controller STATIC
  qp_solver.cpp
  qp_row_scan.cpp
  controller_params.cpp
  polar_state.cpp
  clf.cpp
  cbf.cpp
  delay_prediction.cpp
  delay_estimator.cpp
  obstacles.cpp
  obstacle_tracker.cpp
  qp_problem.cpp
  safety_envelope.cpp
  controller.cpp
  teleop_filter.cpp
  route_follower.cpp
)
target_link_libraries(safenav_controller PUBLIC Eigen3::Eigen)
# The QP's violation scan also gets an AVX2 + FMA build, chosen at run time (qp_row_scan.hpp),
# so one binary runs on any x86-64 and uses the wider units where they exist.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  target_sources(safenav_controller PRIVATE qp_row_scan_avx2.cpp)
  set_source_files_properties(qp_row_scan_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
  target_compile_definitions(safenav_controller PRIVATE SAFENAV_QP_ROW_SCAN_AVX2=1)
endif()
add_subdirectory(tools)
