#pragma once
// Everything the server needs to start, from the YAML config file and the command line
// (command line wins). load_config() checks every field and throws std::invalid_argument
// naming the file, field, value and rule before any device or thread is touched.

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "controller/pose.hpp"
#include "server/logging/run_log.hpp"
#include "server/nav/realtime.hpp"
#include "server/params/server_params.hpp"
#include "server/security/security_config.hpp"

namespace safenav::server {

/// Which base to drive: the simulator or a Segway RMP 200 over USB serial or CAN.
struct BaseSpec {
  enum class Kind { Sim, RmpSerial, RmpCan } kind{Kind::Sim};
  std::string device;  ///< e.g. /dev/ttyUSB0, can0
};

/// Which laser to read: the simulated one or a Hokuyo over TCP or USB-ACM serial.
struct LaserSpec {
  enum class Kind { Sim, ScipTcp, ScipSerial } kind{Kind::Sim};
  std::string host;    ///< ScipTcp
  int port{10940};     ///< ScipTcp
  std::string device;  ///< ScipSerial
};

/// Parses "sim" | "rmp-serial:/dev/ttyUSB0" (alias "rmp:/dev/ttyUSB0") | "rmp-can:can0".
BaseSpec parse_base_spec(const std::string& text);
/// Parses "sim" | "scip-tcp:HOST:PORT" | "scip-serial:/dev/ttyACM0" (alias "scip:DEVICE").
LaserSpec parse_laser_spec(const std::string& text);

struct RuntimeConfig {
  std::filesystem::path map_yaml;  ///< empty = the bundled default map
  /// Keepout / speed zones (a zones file of Nav2 filter masks, docs/maps.md "Zones"); empty:
  /// none. A bad file stops the start with the reason.
  std::filesystem::path zones_yaml;
  BaseSpec base;
  LaserSpec laser;
  std::string laser_model{"UTM-30LX"};  ///< URG-04LX | UTM-30LX | UST-10LX
  double rate_hz{40.0};                 ///< control loop rate [Hz]
  RealtimeConfig realtime;              ///< control thread scheduling ("realtime:" / --realtime)
  std::optional<Pose2> initial_pose;    ///< map frame; default: the most open point of the map
  Pose2 laser_mount{.x = 0.25, .y = 0.0, .yaw = 0.0};  ///< laser in base_link
  unsigned seed{1};                                    ///< roadmap and simulator noise seed
  /// Laser localization (docs/localization.md): the map pose is the filter's map<-odom
  /// composed with odometry. false ("--localization off"): odometry from the initial pose.
  bool localization{true};
  ServerParams params;
  std::filesystem::path maps_root;  ///< load_map paths resolve against this (and must stay in it)
  /// record_start writes MCAP files here (or in a sub-folder of it): --record DIR.
  std::filesystem::path record_dir{"recordings"};
};

/// Network options (kept apart: the Runtime does not listen).
struct NetworkConfig {
  std::string listen{"127.0.0.1"};
  int port{8080};
  std::filesystem::path web_root;
  security::SecurityConfig security;  ///< "security:" section (docs/security.md)
  /// "log:" section: run log (JSON lines, audit records); absent = audit kept in memory only.
  std::optional<logging::RunLogConfig> log;
};

/// Parses the "log:" section {directory, max_file_mb, keep_files}; `base_dir` resolves a
/// relative directory. Throws std::invalid_argument naming log.<field>, value, unit and rule.
logging::RunLogConfig parse_log_config(const YAML::Node& section,
                                       const std::filesystem::path& base_dir);

/// Reads a YAML config file into *runtime and *network (fields absent in the file keep their
/// current values). Parameters go through the same validation as set_params.
void load_config_file(const std::filesystem::path& file, RuntimeConfig* runtime,
                      NetworkConfig* network);

/// The listen address as the socket layer takes it: a numeric IPv4/IPv6 address (brackets
/// removed), "" for all interfaces, "localhost" as 127.0.0.1. Any other name is refused with
/// std::invalid_argument: lws would take it for an interface name, find none, and listen
/// nowhere while the banner printed a URL (issue #16).
std::string resolve_listen_address(std::string_view listen);

/// Applies "name=value" overrides (from --param) to params, all validated.
void apply_param_overrides(const std::vector<std::string>& overrides, ServerParams* params);

}  // namespace safenav::server
