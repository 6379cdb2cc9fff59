# The API's wire vocabulary: what a client message becomes (parse_command) and what the
# telemetry frame says. Pure, no sockets and no devices (also the api_command fuzz target's).
add_library(safenav_server_protocol STATIC command.cpp telemetry.cpp)
target_link_libraries(safenav_server_protocol
  PUBLIC safenav_server_params safenav_controller nlohmann_json::nlohmann_json)
