#include "server/recording/foxglove_encode.hpp"

#include <chrono>
#include <cmath>
#include <cstring>

#include "maps/clearance_map.hpp"
#include "maps/occupancy_map.hpp"

namespace safenav::recording {
namespace {

// A person entity outlives its last update by this much, then disappears (track ended) [ns].
constexpr int kPersonLifetimeNs = 500'000'000;

using nlohmann::json;
using server::TelemetryFrame;

json stamp(std::uint64_t ns) { return {{"sec", ns / 1000000000u}, {"nsec", ns % 1000000000u}}; }
json vec3(double x, double y, double z) { return {{"x", x}, {"y", y}, {"z", z}}; }
json yaw_quat(double yaw) {
  return {{"x", 0.0}, {"y", 0.0}, {"z", std::sin(0.5 * yaw)}, {"w", std::cos(0.5 * yaw)}};
}
json pose(double x, double y, double yaw, double z = 0.0) {
  return {{"position", vec3(x, y, z)}, {"orientation", yaw_quat(yaw)}};
}
json color(double r, double g, double b, double a) {
  return {{"r", r}, {"g", g}, {"b", b}, {"a", a}};
}
json finite_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

// 0.1 mm: drawn geometry needs no more, and the 17-digit doubles would triple the size.
double mm10(double v) { return std::round(v * 1e4) / 1e4; }

// A circle as a closed line loop in the x-y plane of its entity's frame.
json ring(double cx, double cy, double radius, const json& rgba, double thickness) {
  constexpr int kSegments = 32;
  json points = json::array();
  for (int i = 0; i < kSegments; ++i) {
    const double a = 2.0 * M_PI * i / kSegments;
    points.push_back(vec3(mm10(cx + radius * std::cos(a)), mm10(cy + radius * std::sin(a)), 0.02));
  }
  return {{"type", 1},  // LINE_LOOP
          {"pose", pose(0, 0, 0)},
          {"thickness", thickness},
          {"scale_invariant", false},
          {"points", std::move(points)},
          {"color", rgba},
          {"colors", json::array()},
          {"indices", json::array()}};
}

json entity(std::string_view id, std::string_view frame, std::uint64_t ns) {
  return {{"timestamp", stamp(ns)},
          {"frame_id", frame},
          {"id", id},
          {"lifetime", {{"sec", 0}, {"nsec", 0}}},  // until replaced (same id, same topic)
          {"frame_locked", frame != "map"},
          {"metadata", json::array()},
          {"arrows", json::array()},
          {"cubes", json::array()},
          {"spheres", json::array()},
          {"cylinders", json::array()},
          {"lines", json::array()},
          {"triangles", json::array()},
          {"texts", json::array()},
          {"models", json::array()}};
}

}  // namespace

std::uint64_t frame_time_ns(std::uint64_t epoch_ns, double t) {
  if (!std::isfinite(t) || t <= 0.0) return epoch_ns;
  return epoch_ns + static_cast<std::uint64_t>(std::llround(t * 1e9));
}

std::uint64_t unix_now_ns() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                        std::chrono::system_clock::now().time_since_epoch())
                                        .count());
}

std::string base64(const void* data, std::size_t size) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  const auto* p = static_cast<const unsigned char*>(data);
  std::string out;
  out.reserve((size + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < size; i += 3) {
    const std::uint32_t v = (p[i] << 16) | (p[i + 1] << 8) | p[i + 2];
    out.push_back(kAlphabet[(v >> 18) & 63]);
    out.push_back(kAlphabet[(v >> 12) & 63]);
    out.push_back(kAlphabet[(v >> 6) & 63]);
    out.push_back(kAlphabet[v & 63]);
  }
  if (i + 1 == size) {
    const std::uint32_t v = p[i] << 16;
    out.push_back(kAlphabet[(v >> 18) & 63]);
    out.push_back(kAlphabet[(v >> 12) & 63]);
    out += "==";
  } else if (i + 2 == size) {
    const std::uint32_t v = (p[i] << 16) | (p[i + 1] << 8);
    out.push_back(kAlphabet[(v >> 18) & 63]);
    out.push_back(kAlphabet[(v >> 12) & 63]);
    out.push_back(kAlphabet[(v >> 6) & 63]);
    out.push_back('=');
  }
  return out;
}

json grid_message(const maps::OccupancyMap& map, std::uint64_t ns) {
  const int w = map.width(), h = map.height();
  std::string cells(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), '\0');
  for (int row = 0; row < h; ++row) {
    for (int col = 0; col < w; ++col) {
      cells[static_cast<std::size_t>(row) * w + col] = static_cast<char>(map.occupancy(col, row));
    }
  }
  const Pose2 o = map.origin();
  return {{"timestamp", stamp(ns)},
          {"frame_id", "map"},
          {"pose", pose(o.x, o.y, o.yaw)},
          {"column_count", w},
          {"cell_size", {{"x", map.resolution()}, {"y", map.resolution()}}},
          {"row_stride", w},
          {"cell_stride", 1},
          {"fields", json::array({{{"name", "occupancy"}, {"offset", 0}, {"type", 2}}})},  // INT8
          {"data", base64(cells.data(), cells.size())}};
}

json clearance_grid_message(const maps::ClearanceMap& clearance, std::uint64_t ns) {
  const maps::GridFrame& g = clearance.frame();
  std::string cells(static_cast<std::size_t>(g.width) * static_cast<std::size_t>(g.height) * 4,
                    '\0');
  for (int row = 0; row < g.height; ++row) {
    for (int col = 0; col < g.width; ++col) {
      const float v = static_cast<float>(clearance.clearance_at(col, row));
      const std::size_t at = (static_cast<std::size_t>(row) * g.width + col) * 4;
      std::uint32_t bits = 0;
      std::memcpy(&bits, &v, 4);
      for (int k = 0; k < 4; ++k) cells[at + k] = static_cast<char>((bits >> (8 * k)) & 0xFF);
    }
  }
  return {
      {"timestamp", stamp(ns)},
      {"frame_id", "map"},
      {"pose", pose(g.origin.x, g.origin.y, g.origin.yaw)},
      {"column_count", g.width},
      {"cell_size", {{"x", g.resolution}, {"y", g.resolution}}},
      {"row_stride", g.width * 4},
      {"cell_stride", 4},
      {"fields", json::array({{{"name", "clearance"}, {"offset", 0}, {"type", 7}}})},  // FLOAT32
      {"data", base64(cells.data(), cells.size())}};
}

json scan_message(const TelemetryFrame& f, std::uint64_t ns) {
  json ranges = json::array();
  for (int i = 0; i < f.beam_count; ++i) {
    const float r = f.ranges[static_cast<std::size_t>(i)];
    // JSON has no infinity and the schema no null: a beam without a return is range 0.
    ranges.push_back(std::isfinite(r) ? std::round(double{r} * 1000.0) / 1000.0 : 0.0);
  }
  const double end = f.scan_angle_min + f.scan_angle_increment * std::max(0, f.beam_count - 1);
  return {{"timestamp", stamp(ns)},          {"frame_id", "laser"}, {"pose", pose(0, 0, 0)},
          {"start_angle", f.scan_angle_min}, {"end_angle", end},    {"ranges", std::move(ranges)},
          {"intensities", json::array()}};
}

json tf_message(const TelemetryFrame& f, std::uint64_t ns) {
  auto tf = [&](const char* parent, const char* child, double x, double y, double yaw) {
    return json{{"timestamp", stamp(ns)},
                {"parent_frame_id", parent},
                {"child_frame_id", child},
                {"translation", vec3(x, y, 0.0)},
                {"rotation", yaw_quat(yaw)}};
  };
  // The laser's mounting: its map pose at the scan expressed in base_link.
  const double c = std::cos(f.pose.yaw), s = std::sin(f.pose.yaw);
  const double dx = f.laser_pose.x - f.pose.x, dy = f.laser_pose.y - f.pose.y;
  double lx = c * dx + s * dy, ly = -s * dx + c * dy;
  double lyaw = std::remainder(f.laser_pose.yaw - f.pose.yaw, 2.0 * M_PI);
  if (f.scan_seq == 0) lx = ly = lyaw = 0.0;
  return {{"transforms", json::array({tf("map", "odom", 0, 0, 0),
                                      tf("odom", "base_link", f.pose.x, f.pose.y, f.pose.yaw),
                                      tf("base_link", "laser", lx, ly, lyaw)})}};
}

json robot_pose_message(const TelemetryFrame& f, std::uint64_t ns) {
  return {{"timestamp", stamp(ns)},
          {"frame_id", "map"},
          {"pose", pose(f.pose.x, f.pose.y, f.pose.yaw)}};
}

json goal_message(const TelemetryFrame& f, std::uint64_t ns) {
  return {{"timestamp", stamp(ns)},
          {"frame_id", "map"},
          {"pose", pose(f.goal.x, f.goal.y, f.goal.yaw)}};
}

json scene_message(const TelemetryFrame& f, std::uint64_t ns) {
  json route = entity("route", "map", ns);
  if (f.route_count > 0) {
    json points = json::array();
    for (int i = 0; i < f.route_count; ++i) {
      const Pose2& p = f.route[static_cast<std::size_t>(i)];
      points.push_back(vec3(mm10(p.x), mm10(p.y), 0.03));
    }
    route["lines"].push_back({{"type", 0},  // LINE_STRIP
                              {"pose", pose(0, 0, 0)},
                              {"thickness", 0.05},
                              {"scale_invariant", false},
                              {"points", std::move(points)},
                              {"color", color(0.15, 0.45, 1.0, 0.9)},
                              {"colors", json::array()},
                              {"indices", json::array()}});
  }
  json obstacles = entity("obstacles", "map", ns);
  const json barrier_color = color(1.0, 0.55, 0.0, 0.8);
  for (int i = 0; i < f.obstacle_count; ++i) {
    const auto& o = f.obstacles[static_cast<std::size_t>(i)];
    const double d = 2.0 * std::max(o.radius, 0.01);
    obstacles["cylinders"].push_back({{"pose", pose(o.x, o.y, 0.0, 0.15)},
                                      {"size", vec3(d, d, 0.3)},
                                      {"bottom_scale", 1.0},
                                      {"top_scale", 1.0},
                                      {"color", color(0.9, 0.1, 0.1, 0.8)}});
    // h = 0: the robot's centre must stay at least R + rho + z_safe from the row's centre.
    obstacles["lines"].push_back(
        ring(o.x, o.y, o.radius + f.robot_radius + f.z_safe, barrier_color, 0.015));
    const double speed = std::hypot(o.vx, o.vy);
    if (speed > 0.05) {
      obstacles["arrows"].push_back({{"pose", pose(o.x, o.y, std::atan2(o.vy, o.vx), 0.3)},
                                     {"shaft_length", speed},
                                     {"shaft_diameter", 0.03},
                                     {"head_length", 0.1},
                                     {"head_diameter", 0.08},
                                     {"color", color(1.0, 0.2, 0.8, 0.9)}});
    }
  }
  json robot = entity("robot", "base_link", ns);
  robot["lines"].push_back(ring(0, 0, f.robot_radius, color(0.1, 0.8, 0.2, 1.0), 0.02));
  robot["lines"].push_back(ring(0, 0, f.robot_radius + f.z_safe, color(0.1, 0.8, 0.2, 0.5), 0.01));
  json entities = json::array({std::move(route), std::move(obstacles), std::move(robot)});
  // One entity per confirmed person track ("person/<id>"), so a panel can pick, follow or hide
  // one person. A short lifetime removes a track that ended without needing a deletion.
  for (int i = 0; i < f.track_count; ++i) {
    const server::PersonTrack& t = f.tracks[static_cast<std::size_t>(i)];
    json person = entity("person/" + std::to_string(t.id), "map", ns);
    person["lifetime"] = {{"sec", 0}, {"nsec", kPersonLifetimeNs}};
    person["metadata"].push_back(json{{"key", "track_id"}, {"value", std::to_string(t.id)}});
    person["cylinders"].push_back({{"pose", pose(t.x, t.y, 0.0, 0.9)},
                                   {"size", vec3(0.5, 0.5, 1.8)},
                                   {"bottom_scale", 1.0},
                                   {"top_scale", 1.0},
                                   {"color", color(0.6, 0.2, 0.9, 0.5)}});
    const double speed = std::hypot(t.vx, t.vy);
    if (speed > 0.01) {
      // The arrow's length is the speed: 1 m of shaft per 1 m/s.
      person["arrows"].push_back({{"pose", pose(t.x, t.y, std::atan2(t.vy, t.vx), 1.0)},
                                  {"shaft_length", speed},
                                  {"shaft_diameter", 0.04},
                                  {"head_length", 0.12},
                                  {"head_diameter", 0.1},
                                  {"color", color(0.6, 0.2, 0.9, 1.0)}});
    }
    entities.push_back(std::move(person));
  }
  return {{"deletions", json::array()}, {"entities", std::move(entities)}};
}

json controller_message(const TelemetryFrame& f, std::uint64_t ns) {
  return {{"timestamp", stamp(ns)},
          {"seq", f.seq},
          {"v", f.velocity.v},
          {"omega", f.velocity.omega},
          {"cmd_v", f.command.v},
          {"cmd_omega", f.command.omega},
          {"V1", finite_or_null(f.V1)},
          {"V2", finite_or_null(f.V2)},
          {"clearance", finite_or_null(f.min_clearance)},
          {"z_safe", f.z_safe},
          {"qp_solve_us", f.qp_solve_us},
          {"qp_status", f.qp_status != nullptr ? f.qp_status : "none"},
          {"control_status", f.control_status != nullptr ? f.control_status : "none"},
          {"mode", f.mode_z2 ? "z2" : "z1"},
          {"nav", server::to_string(f.nav)},
          {"estop", f.estop},
          {"cycle_ms", f.last_cycle_ms},
          {"overruns", f.overruns}};
}

json log_message(std::string_view level, std::string_view text, std::uint64_t ns) {
  const int lv = level == "error" ? 4 : level == "warn" ? 3 : level == "debug" ? 1 : 2;
  return {{"timestamp", stamp(ns)}, {"level", lv}, {"message", text},
          {"name", "safenav"},      {"file", ""},  {"line", 0}};
}

json command_message(std::string_view session, std::string_view role, std::string_view op, bool ok,
                     std::string_view message, const json& command, std::uint64_t ns) {
  return {{"timestamp", stamp(ns)}, {"session", session}, {"role", role}, {"op", op}, {"ok", ok},
          {"message", message},     {"command", command}};
}

json command_fields(const server::Command& cmd) {
  using server::Op;
  auto pose_json = [](const Pose2& p) { return json{{"x", p.x}, {"y", p.y}, {"yaw", p.yaw}}; };
  json c = {{"op", server::to_string(cmd.op)}};
  switch (cmd.op) {
    case Op::Goal:
    case Op::SetInitialPose:
    case Op::SetPoseEstimate:
      c["pose"] = pose_json(cmd.pose);
      break;
    case Op::Mission: {
      json goals = json::array();
      for (const auto& g : cmd.goals) goals.push_back(pose_json(g));
      c["goals"] = std::move(goals);
      break;
    }
    case Op::Estop:
      c["reason"] = cmd.reason;
      break;
    case Op::SetParams:
      c["values"] = cmd.values;
      break;
    case Op::LoadMap:
      c["path"] = cmd.path;
      break;
    case Op::SetZones:
      if (!cmd.path.empty()) {
        c["path"] = cmd.path;
      } else {
        c["filters"] = cmd.zone_filters.size();
      }
      break;
    case Op::RecordStart:
      c["dir"] = cmd.path;
      break;
    case Op::Subscribe:
      c["rate_hz"] = cmd.rate_hz;
      break;
    case Op::LeaseHandover:
      c["target"] = cmd.target;
      break;
    case Op::Teleop:
      c["v"] = cmd.twist.v;
      c["omega"] = cmd.twist.omega;
      break;
    default:
      break;  // Auth: the token is a secret and stays out of recordings
  }
  return c;
}

json params_message(const json& values, std::uint64_t ns) {
  return {{"timestamp", stamp(ns)}, {"values", values}};
}

}  // namespace safenav::recording
