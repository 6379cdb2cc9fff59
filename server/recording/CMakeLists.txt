# MCAP recording and the Foxglove message encoding: the MCAP writer (from the specification;
# needs nothing of safenav), the Foxglove topics and their JSON schemas, the pure encoding of a
# TelemetryFrame into them (shared by the live Foxglove endpoint and the recorder), and the
# Recorder (its own thread, bounded queue).
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)

add_library(safenav_recording STATIC
  crc32.cpp
  mcap_writer.cpp
  mcap_reader.cpp
  foxglove_schemas.cpp
  foxglove_encode.cpp
  recorder.cpp
)
target_link_libraries(safenav_recording
  PUBLIC safenav_server_protocol safenav_maps nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE PkgConfig::ZSTD)
