#include "controller/safety_envelope.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "controller/controller.hpp"
#include "controller/obstacle_tracker.hpp"

namespace safenav::controller {

namespace {

bool finite(const Pose2& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.yaw);
}

bool valid(const ControlInput& in) {
  if (!finite(in.pose) || !finite(in.goal) || !std::isfinite(in.velocity.v) ||
      !std::isfinite(in.velocity.omega) || in.obstacles.size < 0 ||
      in.obstacles.size > kMaxObstacles || !std::isfinite(in.command_delay) ||
      !std::isfinite(in.scan_age) || !std::isfinite(in.scan_period) || in.scan_period < 0.0 ||
      !(in.speed_limit >= 0.0)) {
    return false;
  }
  for (const Twist2& c : in.sent_commands) {
    if (!std::isfinite(c.v) || !std::isfinite(c.omega)) return false;
  }
  for (const Obstacle& o : in.obstacles.view()) {
    if (!std::isfinite(o.x) || !std::isfinite(o.y) || !std::isfinite(o.radius) ||
        !std::isfinite(o.vx) || !std::isfinite(o.vy) || o.radius < 0.0) {
      return false;
    }
  }
  return true;
}

/// Commands reachable from x0 within one period at rate limit `step`, intersected with the
/// limits [lo, hi]. If they do not meet (a measured speed beyond the limits), the nearest limit:
/// the base saturates to it and ramps at its own rate, so nothing outside the limits is sent.
Interval reachable(double x0, double step, double lo, double hi) {
  const double a = x0 - step;
  const double b = x0 + step;
  if (b < lo) return {lo, lo};
  if (a > hi) return {hi, hi};
  return {std::max(a, lo), std::min(b, hi)};
}

/// The element of [i.lo, i.hi] nearest zero: the strongest deceleration the base allows.
double toward_zero(const Interval& i) { return std::clamp(0.0, i.lo, i.hi); }

}  // namespace

void build_safety_envelope(const ControlInput& in, const ControllerParams& p,
                           const CommandHistory& history, SafetyEnvelope* env_out,
                           ControlOutput* out_ptr) {
  SafetyEnvelope& env = *env_out;
  ControlOutput& out = *out_ptr;
  env.fault = ControlStatus::Ok;
  out.min_clearance = std::numeric_limits<double>::infinity();
  if (!valid(in)) {
    env.fault = ControlStatus::InvalidInput;
    return;
  }
  for (const Obstacle& o : in.obstacles.view()) {
    out.min_clearance =
        std::min(out.min_clearance, std::hypot(o.x, o.y) - p.robot_radius - o.radius);
  }
  const double delay = in.command_delay >= 0.0 ? in.command_delay : p.actuation_delay;
  out.delay = delay;
  // (1 us of slack: a delay of exactly the bound, summed from periods, must pass.)
  if (delay > p.max_actuation_delay + 1e-6) {
    env.fault = ControlStatus::DelayExceeded;
    return;
  }
  // A 10 Hz laser delivers every scan older than the 40 Hz bound: the bound follows the laser's
  // own period (the compensation and the margin below are sized by the actual age).
  const double max_age = std::max(p.max_scan_age, p.max_scan_age_periods * in.scan_period);
  if (in.scan_age < 0.0 || in.scan_age > max_age + 1e-6) {
    env.fault = ControlStatus::ScanTooOld;
    return;
  }

  // Move to the instant the new command takes effect: the commands in flight first.
  const double T = p.control_period;
  const UnicycleLimits limits = p.limits();
  const Prediction pred = in.sent_commands.empty()
                              ? predict_over_delay(in.velocity, history, delay, T, limits)
                              : predict_over_delay(in.velocity, in.sent_commands, delay, T, limits);
  env.pred = pred;
  out.predicted_velocity = pred.velocity;
  env.pose = compose(in.pose, pred.pose);
  // Ego-motion since the scan: base_link at the stamp, from the measured twist (exact arc).
  const Pose2 at_scan = extrapolate_pose({0.0, 0.0, 0.0}, in.velocity, -in.scan_age);
  // What the odometry and the prediction can be off (docs/controller.md §3.3): the speed error
  // integrated over age + delay, an unknown acceleration during the age, the lag over the
  // delay; the yaw the same way (it moves far points by distance x yaw error).
  const double eps = p.speed_measurement_error / (1.0 - p.speed_measurement_error);
  const double speed = std::max(std::abs(in.velocity.v), std::abs(pred.velocity.v));
  const double yaw_rate = std::max(std::abs(in.velocity.omega), std::abs(pred.velocity.omega));
  const double age = in.scan_age;
  const double position_error = eps * speed * (age + delay) +
                                0.5 * p.max_linear_acceleration * age * age +
                                p.velocity_lag * p.max_linear_acceleration * delay;
  const double yaw_error = eps * yaw_rate * (age + delay) +
                           0.5 * p.max_angular_acceleration * age * age +
                           p.velocity_lag * p.max_angular_acceleration * delay;
  env.obstacles = age > 0.0 || delay > 0.0 || position_error > 0.0
                      ? compensate_obstacles(in.obstacles, at_scan, pred.pose, age + delay,
                                             position_error, yaw_error)
                      : in.obstacles;

  // Reachable command box: the base slews at most a T per period (notes §6).
  // A speed zone lowers the forward limit; a robot faster than it brakes at the base's rate.
  env.v_box = reachable(pred.velocity.v, p.max_linear_acceleration * T, -p.max_reverse_speed,
                        std::min(p.max_speed, in.speed_limit));
  env.w_box = reachable(pred.velocity.omega, p.max_angular_acceleration * T, -p.max_yaw_rate,
                        p.max_yaw_rate);
  env.brake = {toward_zero(env.v_box), toward_zero(env.w_box)};
  const Interval& v_box = env.v_box;

  // Barriers and the braking-distance bound on the speed command, at the predicted state. The
  // bound uses the largest true speed the measurement allows.
  // A base that only slews toward its commands is never faster than the fastest of them, so
  // the commands sent cap what the measurement error can hide (and keep consecutive plans
  // consistent: cruising at the bound does not make the next step infeasible).
  const double v0 = pred.velocity.v;
  env.v0 = v0;
  double v0_high = v0 >= 0.0 ? v0 * (1.0 + eps) : v0 * (1.0 - eps);
  if (in.sent_commands.empty() ? history.size() > 0 : true) {
    double fastest = 0.0;
    if (in.sent_commands.empty()) {
      for (int k = 1; k <= history.size(); ++k) fastest = std::max(fastest, history.ago(k).v);
    } else {
      for (const Twist2& c : in.sent_commands) fastest = std::max(fastest, c.v);
    }
    if (v0 >= 0.0) v0_high = std::min(v0_high, std::max(v0, fastest));
  }
  // Two plans per obstacle. "Grow": this period's yaw-rate command may be anything reachable;
  // the bound is computed for the heading cone the *next* step will need if the yaw rate grows
  // (so cruising while a turn builds up does not make the next step infeasible). "Hold": the
  // yaw rate does not grow this period; used when the grow plan leaves no reachable speed.
  const double w_now = std::abs(pred.velocity.omega);
  const BrakingModel braking_grow{T,
                                  p.max_linear_acceleration,
                                  std::min(p.max_yaw_rate, w_now + p.max_angular_acceleration * T),
                                  p.max_yaw_rate,
                                  p.max_angular_acceleration,
                                  p.safety_margin,
                                  p.velocity_lag};
  BrakingModel braking_hold = braking_grow;
  braking_hold.yaw_rate = w_now;
  braking_hold.yaw_rate_held = true;
  const double z_person = std::max(p.z_safe, p.z_safe_person);
  const auto obstacles = env.obstacles.view();
  double forward_bound = std::numeric_limits<double>::infinity();
  double forward_hold = std::numeric_limits<double>::infinity();
  double reverse_bound = std::numeric_limits<double>::infinity();
  int grow_limiter = -1;
  int hold_limiter = -1;
  int most_violated = -1;
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    const Obstacle& o = obstacles[i];
    const double z = o.person ? z_person : p.z_safe;
    env.barriers[i] = barrier(o, p.robot_radius, z);
    env.zeroing[i] = zeroing_row(env.barriers[i], p.cbf_alpha);
    if (env.barriers[i].h < 0.0) {
      out.in_safe_set = false;
      if (most_violated < 0 ||
          env.barriers[i].h < env.barriers[static_cast<std::size_t>(most_violated)].h)
        most_violated = static_cast<int>(i);
    }
    // A person may turn toward the robot at any moment: the bound (which carries the
    // guarantee) takes their closing speed as at least person_speed_bound, whatever the
    // estimate, so the robot can always stop before a person walking at that speed reaches
    // the clearance (the zeroing rows keep the estimate: they only shape the approach).
    Barrier for_bound = env.barriers[i];
    if (o.person) for_bound.closing_speed = std::max(for_bound.closing_speed, p.person_speed_bound);
    const double grow = braking_speed_bound(for_bound, v0_high, v_box.hi, braking_grow);
    if (grow < forward_bound) forward_bound = grow, grow_limiter = static_cast<int>(i);
    const double hold = braking_speed_bound(for_bound, v0_high, v_box.hi, braking_hold);
    if (hold < forward_hold) forward_hold = hold, hold_limiter = static_cast<int>(i);
    if (p.max_reverse_speed > 0.0) {
      // Backing up is driving forward in the mirrored frame.
      Obstacle mirrored = o;
      mirrored.x = -o.x;
      mirrored.y = -o.y;
      mirrored.vx = -o.vx;
      mirrored.vy = -o.vy;
      Barrier mb = barrier(mirrored, p.robot_radius, z);
      if (o.person) mb.closing_speed = std::max(mb.closing_speed, p.person_speed_bound);
      reverse_bound =
          std::min(reverse_bound, braking_speed_bound(mb, -v0_high, -v_box.lo, braking_grow));
    }
  }
  // The grow plan leaves no reachable speed but holding the yaw rate does: hold it.
  Interval w_range = env.w_box;
  env.forward_limiter = grow_limiter;
  if (forward_bound < v_box.lo && forward_hold >= v_box.lo) {
    forward_bound = forward_hold;
    env.forward_limiter = hold_limiter;
    w_range.lo = std::max(w_range.lo, -w_now);
    w_range.hi = std::min(w_range.hi, w_now);
    if (w_range.lo > w_range.hi) w_range = {pred.velocity.omega, pred.velocity.omega};
  }
  env.w_range = w_range;
  env.forward_bound = forward_bound;
  env.reverse_bound = reverse_bound;
  env.most_violated = most_violated;
  out.speed_bound = forward_bound;
  out.recovering = most_violated >= 0;
}

double fallback_clearance(const SafetyEnvelope& env, const Twist2& v, double omega_cmd,
                          const ControllerParams& p) {
  constexpr double kStep = 0.05;
  const double robot_radius = p.robot_radius;
  const auto obstacles = env.obstacles.view();
  const std::size_t n = obstacles.size();
  Pose2 pose{};
  Twist2 vel = v;
  double worst = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) worst = std::min(worst, env.barriers[i].h);
  for (double t = 0.0; t < 3.0 && (vel.v > 1e-4 || t == 0.0); t += kStep) {
    const double v_next = std::max(0.0, vel.v - p.max_linear_acceleration * kStep);
    const double w_next =
        vel.omega + std::clamp(omega_cmd - vel.omega, -p.max_angular_acceleration * kStep,
                               p.max_angular_acceleration * kStep);
    const double vm = 0.5 * (vel.v + v_next);
    const double wm = 0.5 * (vel.omega + w_next);
    pose.x += vm * kStep * std::cos(pose.yaw + 0.5 * wm * kStep);
    pose.y += vm * kStep * std::sin(pose.yaw + 0.5 * wm * kStep);
    pose.yaw += wm * kStep;
    vel = {v_next, w_next};
    for (std::size_t i = 0; i < n; ++i) {
      const Obstacle& o = obstacles[i];
      const double ox = o.x + o.vx * (t + kStep);
      const double oy = o.y + o.vy * (t + kStep);
      const double gap = std::hypot(ox - pose.x, oy - pose.y) - robot_radius - o.radius;
      // Same offset as the barrier (z_safe of that obstacle): h = gap - z.
      const Barrier& b = env.barriers[i];
      const double z = b.d - robot_radius - o.radius - b.h;
      worst = std::min(worst, gap - z);
    }
  }
  return worst;
}

}  // namespace safenav::controller
