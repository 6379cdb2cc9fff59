# The process's parts wired together: its configuration (file + flags), the devices it opens
# (simulator, RMP 200, Hokuyo) and the Runtime that owns them, the control loop and the planner.
add_library(safenav_runtime STATIC
  runtime_config.cpp
  devices.cpp
  runtime.cpp
  localization_worker.cpp
  recording_control.cpp
)
target_link_libraries(safenav_runtime
  PUBLIC safenav_nav safenav_recording safenav_localization safenav_hardware safenav_security safenav_logging
         nlohmann_json::nlohmann_json spdlog::spdlog
  PRIVATE yaml-cpp)
