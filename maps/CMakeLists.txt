# Occupancy maps (ROS map_server format), clearance, PRM routes (OMPL), simulated laser.
# Uses controller/pose.hpp and nothing else of ours.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(yaml-cpp REQUIRED)
find_package(ompl REQUIRED)

add_library(safenav_maps STATIC
  occupancy_map.cpp
  map_loader.cpp
  map_file.cpp
  zone_mask.cpp
  zone_planning.cpp
  distance_field.cpp
  clearance_map.cpp
  clearance_overlay.cpp
  laser_geometry.cpp
  laser_simulator.cpp
  laser_trace.cpp
  laser_trace_avx512.cpp
  free_space.cpp
  grid_route.cpp
  ompl_adapters.cpp
  roadmap_planner.cpp
  roadmap_repair.cpp
  roadmap_query.cpp
  route_smoothing.cpp
  start_escape.cpp)
target_link_libraries(safenav_maps
  PUBLIC safenav_controller
  PRIVATE ${OpenCV_LIBS} yaml-cpp ${OMPL_LIBRARIES} Threads::Threads)
target_include_directories(safenav_maps SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS} ${OMPL_INCLUDE_DIRS})
# The bundled default map (maps/default/), for the server's --map default and the simulator.
target_compile_definitions(safenav_maps PUBLIC
  SAFENAV_DEFAULT_MAP_YAML="${CMAKE_CURRENT_SOURCE_DIR}/default/depot.yaml")
# The two ray tracing kernels must round alike (bit-identical scans whichever runs): no fused
# multiply-adds, whatever -march a build adds.
set_source_files_properties(laser_trace.cpp laser_trace_avx512.cpp
  PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
