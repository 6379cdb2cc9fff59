#include "controller/tools/baseline.hpp"

#include <algorithm>
#include <cmath>

#include "controller/clf.hpp"
#include "controller/polar_state.hpp"

namespace safenav::controller::sim {
namespace {

/// The arc of (v, omega) followed by braking at `a` keeps every obstacle beyond R + z_safe.
bool arc_is_free(const ObstacleSet& obstacles, double v, double omega, const ControllerParams& p) {
  const double a = p.max_linear_acceleration;
  const double horizon = p.control_period + v / a;
  constexpr double kStep = 0.05;
  Pose2 pose{};
  double speed = v;
  for (double t = 0.0; t <= horizon + kStep; t += kStep) {
    for (const Obstacle& o : obstacles.view()) {
      if (std::hypot(o.x - pose.x, o.y - pose.y) - p.robot_radius - o.radius < p.z_safe) {
        return false;
      }
    }
    const double next = t < p.control_period ? speed : std::max(0.0, speed - a * kStep);
    const double mean = 0.5 * (speed + next);
    pose.x += mean * kStep * std::cos(pose.yaw);
    pose.y += mean * kStep * std::sin(pose.yaw);
    pose.yaw += omega * kStep;
    speed = next;
  }
  return true;
}

}  // namespace

ControlOutput Baseline::step(const ControlInput& in) {
  ControlOutput out;
  const double T = p_.control_period;
  const PolarState s = polar_state(in.pose, in.goal);
  out.r = s.r;
  const double heading_error = wrap_angle(in.goal.yaw - in.pose.yaw);
  auto reachable = [&](double target, double now, double step, double lo, double hi) {
    return std::clamp(std::clamp(target, now - step, now + step), lo, hi);
  };
  const double dv = p_.max_linear_acceleration * T;
  const double dw = p_.max_angular_acceleration * T;
  if (s.r <= p_.goal_position_tolerance) {
    if (std::abs(heading_error) <= p_.goal_heading_tolerance) arrived_ = true;
    out.status = arrived_ ? ControlStatus::GoalReached : ControlStatus::Ok;
    out.command = {0.0, arrived_ ? 0.0
                                 : reachable(p_.align_gain * heading_error, in.velocity.omega, dw,
                                             -p_.max_yaw_rate, p_.max_yaw_rate)};
    return out;
  }
  arrived_ = false;
  // Nav2's graceful controller turns toward the path first when the heading is far off.
  double v_target = 0.0;
  double w_target = 0.0;
  if (std::abs(s.delta) > 0.8) {
    w_target = -std::copysign(p_.max_yaw_rate, s.delta);
  } else {
    v_target = std::min(p_.max_speed, p_.k3 * s.r + 0.1);
    if (s.r > p_.slowdown_radius) v_target = p_.max_speed;
    w_target = reference_yaw_rate(s, v_target, p_.k1, p_.k2, 0.02);
    // Slow down on sharp curvature so the yaw rate limit is respected.
    if (std::abs(w_target) > p_.max_yaw_rate) {
      v_target *= p_.max_yaw_rate / std::abs(w_target);
      w_target = std::copysign(p_.max_yaw_rate, w_target);
    }
  }
  const double w = reachable(w_target, in.velocity.omega, dw, -p_.max_yaw_rate, p_.max_yaw_rate);
  double v = reachable(v_target, in.velocity.v, dv, 0.0, p_.max_speed);
  out.status = ControlStatus::Ok;
  bool free = false;
  for (double scale : {1.0, 0.75, 0.5, 0.25, 0.0}) {
    if (arc_is_free(in.obstacles, v * scale, w, p_)) {
      v *= scale;
      free = true;
      break;
    }
  }
  if (!free) {
    out.status = ControlStatus::Infeasible;
    v = 0.0;
  }
  out.command = {v, w};
  return out;
}

}  // namespace safenav::controller::sim
