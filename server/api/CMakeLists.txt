# The network API: WebSocket and HTTP over libwebsockets, sessions, and the access gate that
# applies roles, the control lease and rate limits before a command reaches the Runtime; the
# Foxglove WebSocket protocol beside safenav.v1, and the tap that feeds the MCAP recorder.
add_library(safenav_api STATIC
  access_gate.cpp
  ws_server.cpp
  file_mount.cpp
  ws_session.cpp
  http_api.cpp
  plot_history.cpp
  foxglove_session.cpp
  recording_tap.cpp
  replay_server.cpp
  refusal_ledger.cpp
  request_headers.cpp
  static_files.cpp
)
target_link_libraries(safenav_api
  PUBLIC safenav_runtime safenav_recording safenav_security safenav_logging
  PRIVATE PkgConfig::LWS spdlog::spdlog)
