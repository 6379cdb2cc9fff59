#include "server/protocol/telemetry.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "server/protocol/protocol.hpp"

namespace safenav::server {

const char* to_string(NavState state) {
  switch (state) {
    case NavState::Idle:
      return "idle";
    case NavState::Planning:
      return "planning";
    case NavState::Driving:
      return "driving";
    case NavState::Paused:
      return "paused";
    case NavState::Reached:
      return "reached";
    case NavState::Failed:
      return "failed";
    case NavState::EStop:
      return "estop";
    case NavState::Teleop:
      return "teleop";
  }
  return "unknown";
}

void FixedText::assign(const char* s) {
  if (s == nullptr) s = "";
  const std::size_t n = std::min(std::strlen(s), text.size() - 1);
  std::memcpy(text.data(), s, n);
  text[n] = '\0';
}

namespace {
nlohmann::json pose_json(const Pose2& p) { return {{"x", p.x}, {"y", p.y}, {"yaw", p.yaw}}; }
// JSON has no infinity: an absent clearance (no obstacle) is sent as null.
nlohmann::json finite_or_null(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}
}  // namespace

nlohmann::json state_message(const TelemetryFrame& f, bool with_scan) {
  nlohmann::json m;
  m["type"] = protocol::type::kState;
  m["seq"] = f.seq;
  m["t"] = f.t;
  m["pose"] = pose_json(f.pose);
  m["velocity"] = {{"v", f.velocity.v}, {"omega", f.velocity.omega}};
  m["command"] = {{"v", f.command.v}, {"omega", f.command.omega}};
  m["nav"] = to_string(f.nav);
  m["mode"] = f.mode_z2 ? "z2" : "z1";
  m["qp"] = {{"status", f.qp_status}, {"solve_us", f.qp_solve_us}};
  m["control_status"] = f.control_status;
  m["V1"] = finite_or_null(f.V1);
  m["min_clearance"] = finite_or_null(f.min_clearance);
  m["measured_delay"] = finite_or_null(f.measured_delay);
  m["z_safe"] = f.z_safe;
  m["robot_radius"] = f.robot_radius;
  nlohmann::json obstacles = nlohmann::json::array();
  for (int i = 0; i < f.obstacle_count; ++i) {
    const auto& o = f.obstacles[static_cast<std::size_t>(i)];
    obstacles.push_back({o.x, o.y, o.radius, o.vx, o.vy});
  }
  m["obstacles"] = std::move(obstacles);
  if (with_scan && f.scan_seq != 0) {
    nlohmann::json ranges = nlohmann::json::array();
    for (int i = 0; i < f.beam_count; ++i) {
      const float r = f.ranges[static_cast<std::size_t>(i)];
      // Millimetre resolution is all a Hokuyo offers; rounding keeps the message small.
      ranges.push_back(std::isfinite(r) ? nlohmann::json(std::round(double{r} * 1000.0) / 1000.0)
                                        : nlohmann::json(nullptr));
    }
    m["scan"] = {{"seq", f.scan_seq},
                 {"angle_min", f.scan_angle_min},
                 {"angle_increment", f.scan_angle_increment},
                 {"range_max", f.scan_range_max},
                 {"ranges", std::move(ranges)},
                 {"pose", pose_json(f.laser_pose)}};
  }
  m["goal"] = f.has_goal ? pose_json(f.goal) : nlohmann::json(nullptr);
  nlohmann::json route = nlohmann::json::array();
  for (int i = 0; i < f.route_count; ++i) {
    const auto& p = f.route[static_cast<std::size_t>(i)];
    route.push_back({p.x, p.y});
  }
  m["route"] = std::move(route);
  m["mission"] = {{"index", f.mission_index}, {"count", f.mission_count}};
  m["estop"] = {{"engaged", f.estop}, {"reason", f.estop_reason.c_str()}};
  m["fault"] = f.fault.empty() ? nlohmann::json(nullptr) : nlohmann::json(f.fault.c_str());
  m["progress"] = f.has_goal ? nlohmann::json{{"remaining", finite_or_null(f.remaining)},
                                              {"elapsed", f.goal_elapsed},
                                              {"recoveries", f.recoveries},
                                              {"route_index", f.route_index},
                                              {"route_count", f.route_targets},
                                              {"recovery", f.recovery_phase},
                                              {"recovery_step", f.recovery_step}}
                             : nlohmann::json(nullptr);
  const LocalizationTelemetry& l = f.localization;
  m["localization"] = {
      {"state", l.state},
      {"degraded", l.degraded},
      {"confidence", l.confidence},
      {"covariance", {{"xx", l.cov_xx}, {"xy", l.cov_xy}, {"yy", l.cov_yy}, {"yaw", l.cov_yaw}}},
      {"map_to_odom", pose_json(l.map_to_odom)},
      {"particles", l.particles},
      {"reason", l.reason.empty() ? nlohmann::json(nullptr) : nlohmann::json(l.reason.c_str())}};
  m["target"] = f.has_goal && f.has_target ? nlohmann::json{{"x", f.target.x},
                                                            {"y", f.target.y},
                                                            {"yaw", f.target.yaw},
                                                            {"carrot", f.target_is_carrot}}
                                           : nlohmann::json(nullptr);
  m["teleop"] =
      f.teleop
          ? nlohmann::json{{"request",
                            {{"v", f.teleop_request.v}, {"omega", f.teleop_request.omega}}},
                           {"command", {{"v", f.command.v}, {"omega", f.command.omega}}},
                           {"limit", f.teleop_limit},
                           {"obstacle", f.teleop_has_obstacle ? nlohmann::json{f.teleop_obstacle_x,
                                                                               f.teleop_obstacle_y}
                                                              : nlohmann::json(nullptr)},
                           {"expires_in", f.teleop_expires_in}}
          : nlohmann::json(nullptr);
  m["loop"] = {{"period_ms", f.loop_period_ms},
               {"overruns", f.overruns},
               {"last_cycle_ms", f.last_cycle_ms}};
  return m;
}

}  // namespace safenav::server
