# The safenav process: control loop, drivers, WebSocket/HTTP API, web UI, missions.
find_package(nlohmann_json REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LWS REQUIRED IMPORTED_TARGET libwebsockets)

# Access control (tokens, roles, lease, limits) and the run/audit logs: standalone libraries.
add_subdirectory(security)
add_subdirectory(logging)

# Protocol parsing and parameters: pure, no devices (also the api_command fuzz target's).
add_library(safenav_server_protocol STATIC
  command.cpp
  telemetry.cpp
  server_params.cpp
)
target_link_libraries(safenav_server_protocol PUBLIC safenav_controller nlohmann_json::nlohmann_json)

# Everything of the server except main(): tests and the mission runner reuse it.
add_library(safenav_server STATIC
  access_gate.cpp
  route_progress.cpp
  navigator.cpp
  planner_worker.cpp
  control_loop.cpp
  realtime.cpp
  devices.cpp
  runtime_config.cpp
  runtime.cpp
  ws_server.cpp
  ws_session.cpp
  http_api.cpp
  mission.cpp
  mission_live.cpp
  api_client.cpp
)
target_link_libraries(safenav_server
  PUBLIC safenav_server_protocol safenav_controller safenav_maps safenav_hardware
         safenav_security safenav_logging
         nlohmann_json::nlohmann_json spdlog::spdlog Threads::Threads
  PRIVATE yaml-cpp PkgConfig::LWS)

add_executable(safenav main.cpp)
target_link_libraries(safenav PRIVATE safenav_server CLI11::CLI11 spdlog::spdlog)
target_compile_definitions(safenav PRIVATE SAFENAV_WEB_ROOT="${CMAKE_SOURCE_DIR}/web")

add_executable(safenav-mission mission_main.cpp)
target_link_libraries(safenav-mission PRIVATE safenav_server CLI11::CLI11 spdlog::spdlog)
add_subdirectory(tools)
