# Scripted missions: the mission file, the offline runner (simulator, as fast as the CPU
# allows), the live client against a running server, and the safenav-mission command.
add_library(safenav_mission STATIC
  mission.cpp
  mission_live.cpp
  api_client.cpp
)
target_link_libraries(safenav_mission
  PUBLIC safenav_runtime safenav_nav safenav_recording safenav_server_protocol
         nlohmann_json::nlohmann_json
  PRIVATE yaml-cpp PkgConfig::LWS spdlog::spdlog)

add_executable(safenav-mission mission_main.cpp)
# Beside safenav (build/*/server/), where the README and the docs say it is.
set_target_properties(safenav-mission PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/server)
target_link_libraries(safenav-mission PRIVATE safenav_mission CLI11::CLI11 spdlog::spdlog)
