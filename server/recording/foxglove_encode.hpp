#pragma once
// TelemetryFrame (and map, events, commands, parameters) -> the Foxglove messages of the
// topics in foxglove_schemas.hpp, as JSON. Pure functions, no sockets and no threads: the live
// Foxglove endpoint (server/api/foxglove_session.cpp) and the MCAP recorder (recorder.cpp) both
// encode through them, so what Lichtblick shows live is what a recording replays.
//
// Frames: "map" (the occupancy map's frame), "odom" (= map: safenav localises in the map and
// has no separate odometry frame, so map -> odom is the identity), "base_link" (the robot),
// "laser" (the scanner, its mounting from the frame's laser pose).
// Time: every message carries `stamp_ns`, nanoseconds since the Unix epoch (frame_time_ns).

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "server/protocol/command.hpp"
#include "server/protocol/telemetry.hpp"

namespace safenav::maps {
class OccupancyMap;
class ClearanceMap;
}  // namespace safenav::maps

namespace safenav::recording {

/// A frame's time stamp: the epoch of frame time 0 [ns] plus the frame's `t` [s].
std::uint64_t frame_time_ns(std::uint64_t epoch_ns, double t);
/// The system clock now [ns since the Unix epoch].
std::uint64_t unix_now_ns();

/// foxglove.Grid of the map: one INT8 field "occupancy" (nav_msgs convention: -1 unknown,
/// 0..100 %), row 0 at the map origin, data base64.
nlohmann::json grid_message(const maps::OccupancyMap& map, std::uint64_t stamp_ns);
/// foxglove.Grid of the clearance field (distance to the nearest blocking cell): one FLOAT32
/// field "clearance" [m], little-endian, same cells as the map grid.
nlohmann::json clearance_grid_message(const maps::ClearanceMap& clearance, std::uint64_t stamp_ns);
/// foxglove.LaserScan in frame "laser"; a beam without a return is sent as range 0.
nlohmann::json scan_message(const server::TelemetryFrame& f, std::uint64_t stamp_ns);
/// foxglove.FrameTransforms: map -> odom (identity), odom -> base_link, base_link -> laser.
nlohmann::json tf_message(const server::TelemetryFrame& f, std::uint64_t stamp_ns);
/// foxglove.PoseInFrame of base_link in map.
nlohmann::json robot_pose_message(const server::TelemetryFrame& f, std::uint64_t stamp_ns);
/// foxglove.PoseInFrame of the goal in map (call only when f.has_goal).
nlohmann::json goal_message(const server::TelemetryFrame& f, std::uint64_t stamp_ns);
/// foxglove.SceneUpdate: entity "route" (line strip), "obstacles" (a cylinder per obstacle row,
/// its barrier circle h = 0 at d = R + rho + z_safe, a velocity arrow per moving row),
/// "robot" (footprint ring R and the z_safe ring R + z_safe, in base_link) and one entity
/// "person/<id>" per confirmed person track (a cylinder and its velocity arrow, 0.5 s lifetime).
nlohmann::json scene_message(const server::TelemetryFrame& f, std::uint64_t stamp_ns);
/// safenav.Controller: the controller's numbers for the Plot panel.
nlohmann::json controller_message(const server::TelemetryFrame& f, std::uint64_t stamp_ns);
/// foxglove.Log from a safenav event level ("info" | "warn" | "error") and text.
nlohmann::json log_message(std::string_view level, std::string_view text, std::uint64_t stamp_ns);
/// safenav.Command: one command a session sent and how it ended.
nlohmann::json command_message(std::string_view session, std::string_view role, std::string_view op,
                               bool ok, std::string_view message, const nlohmann::json& command,
                               std::uint64_t stamp_ns);
/// The fields of a command as the API spells them (docs/api.md); never the auth token.
nlohmann::json command_fields(const server::Command& cmd);
/// safenav.Params: the whole parameter table after a change.
nlohmann::json params_message(const nlohmann::json& values, std::uint64_t stamp_ns);

/// Base64 (RFC 4648, with padding), for the schemas' "contentEncoding": "base64" bytes.
std::string base64(const void* data, std::size_t size);

}  // namespace safenav::recording
