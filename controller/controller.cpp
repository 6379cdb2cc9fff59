#include "controller/controller.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>

#include "controller/cbf.hpp"
#include "controller/clf.hpp"
#include "controller/obstacle_tracker.hpp"
#include "controller/polar_state.hpp"
#include "controller/qp_problem.hpp"

namespace safenav::controller {

namespace tuning {
/// [m] 1/r in the polar model is evaluated at max(r, this): only intermediate waypoints get
/// this close (a final goal switches to the in-place turn at goal_position_tolerance).
constexpr double kMinPolarRadius = 0.02;
/// A barrier row counts as active when its residual is below this [m/s].
constexpr double kActiveRowTolerance = 1e-7;
/// The arrival latch is released if the robot is pushed this many tolerances away.
constexpr double kArrivalReleaseFactor = 3.0;
}  // namespace tuning

const char* to_string(ControlStatus status) {
  switch (status) {
    case ControlStatus::Ok:
      return "Ok";
    case ControlStatus::GoalReached:
      return "GoalReached";
    case ControlStatus::InvalidInput:
      return "InvalidInput";
    case ControlStatus::Infeasible:
      return "Infeasible";
    case ControlStatus::SolverFailed:
      return "SolverFailed";
    case ControlStatus::DelayExceeded:
      return "DelayExceeded";
    case ControlStatus::ScanTooOld:
      return "ScanTooOld";
    case ControlStatus::Stuck:
      return "Stuck";
  }
  return "Unknown";
}

const char* to_string(SteeringMode mode) {
  return mode == SteeringMode::GoToTarget ? "GoToTarget(z1)" : "Avoid(z2)";
}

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

/// Smallest h over the fallback plan "command v = 0 and yaw rate `omega_cmd`" from `v`, on the
/// given obstacles (moving at their velocity), sampled every 50 ms until the stop (at most 1.6 s
/// from 0.8 m/s: 33 samples, so an Infeasible step stays within the step's time budget).
double fallback_clearance(const Barrier* barriers, const Obstacle* obstacles, std::size_t n,
                          const Twist2& v, double omega_cmd, const ControllerParams& p,
                          double robot_radius) {
  constexpr double kStep = 0.05;
  Pose2 pose{};
  Twist2 vel = v;
  double worst = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) worst = std::min(worst, barriers[i].h);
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
      const double z = barriers[i].d - robot_radius - o.radius - barriers[i].h;
      worst = std::min(worst, gap - z);
    }
  }
  return worst;
}

}  // namespace

Controller::Controller(ControllerParams params) : params_(params) { validate(params_); }

void Controller::set_params(const ControllerParams& params) {
  validate(params);
  params_ = params;
  solver_.reset();
}

void Controller::reset() {
  mode_ = SteeringMode::GoToTarget;
  tangent_side_ = 1;
  have_avoided_ = false;
  arrived_ = false;
  have_goal_ = false;
  history_.clear();
  have_anchor_ = false;
  solver_.reset();
}

ControlOutput Controller::step(const ControlInput& in) {
  const auto start = std::chrono::steady_clock::now();
  const ControllerParams& p = params_;
  ControlOutput out;
  out.mode = mode_;
  out.min_clearance = std::numeric_limits<double>::infinity();
  auto finish = [&](ControlStatus status, Twist2 command) {
    out.status = status;
    out.command = command;
    out.mode = mode_;
    history_.push(command);
    out.solve_time_us =
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
    return out;
  };
  // Every fault sends v = omega = 0: under an actuation delay the base brakes soonest that way
  // (the old v0 - aT, computed from a stale speed, lost clearance at one period of delay).
  const Twist2 zero{0.0, 0.0};
  if (!valid(in)) {
    solver_.reset();
    return finish(ControlStatus::InvalidInput, zero);
  }
  for (const Obstacle& o : in.obstacles.view()) {
    out.min_clearance =
        std::min(out.min_clearance, std::hypot(o.x, o.y) - p.robot_radius - o.radius);
  }
  const double delay = in.command_delay >= 0.0 ? in.command_delay : p.actuation_delay;
  out.delay = delay;
  // (1 us of slack: a delay of exactly the bound, summed from periods, must pass.)
  if (delay > p.max_actuation_delay + 1e-6) {
    solver_.reset();
    return finish(ControlStatus::DelayExceeded, zero);
  }
  // A 10 Hz laser delivers every scan older than the 40 Hz bound: the bound follows the laser's
  // own period (the compensation and the margin below are sized by the actual age).
  const double max_age = std::max(p.max_scan_age, p.max_scan_age_periods * in.scan_period);
  if (in.scan_age < 0.0 || in.scan_age > max_age + 1e-6) {
    solver_.reset();
    return finish(ControlStatus::ScanTooOld, zero);
  }

  // Move to the instant the new command takes effect: the commands in flight first.
  const double T = p.control_period;
  const UnicycleLimits limits = p.limits();
  const Prediction pred = in.sent_commands.empty()
                              ? predict_over_delay(in.velocity, history_, delay, T, limits)
                              : predict_over_delay(in.velocity, in.sent_commands, delay, T, limits);
  out.predicted_velocity = pred.velocity;
  const Pose2 pose = compose(in.pose, pred.pose);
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
  const ObstacleSet compensated = age > 0.0 || delay > 0.0 || position_error > 0.0
                                      ? compensate_obstacles(in.obstacles, at_scan, pred.pose,
                                                             age + delay, position_error, yaw_error)
                                      : in.obstacles;

  // Reachable command box: the base slews at most a T per period (notes §6).
  // A speed zone lowers the forward limit; a robot faster than it brakes at the base's rate.
  const Interval v_box = reachable(pred.velocity.v, p.max_linear_acceleration * T,
                                   -p.max_reverse_speed, std::min(p.max_speed, in.speed_limit));
  const Interval w_box = reachable(pred.velocity.omega, p.max_angular_acceleration * T,
                                   -p.max_yaw_rate, p.max_yaw_rate);
  const Twist2 brake{toward_zero(v_box), toward_zero(w_box)};

  if (!have_goal_ || in.goal.x != goal_.x || in.goal.y != goal_.y || in.goal.yaw != goal_.yaw) {
    have_goal_ = true;
    goal_ = in.goal;
    arrived_ = false;
    have_anchor_ = false;
    solver_.reset();
  }

  // Barriers and the braking-distance bound on the speed command, at the predicted state. The
  // bound uses the largest true speed the measurement allows.
  // A base that only slews toward its commands is never faster than the fastest of them, so
  // the commands sent cap what the measurement error can hide (and keep consecutive plans
  // consistent: cruising at the bound does not make the next step infeasible).
  const double v0 = pred.velocity.v;
  double v0_high = v0 >= 0.0 ? v0 * (1.0 + eps) : v0 * (1.0 - eps);
  if (in.sent_commands.empty() ? history_.size() > 0 : true) {
    double fastest = 0.0;
    if (in.sent_commands.empty()) {
      for (int k = 1; k <= history_.size(); ++k) fastest = std::max(fastest, history_.ago(k).v);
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
  std::array<Barrier, kMaxObstacles> barriers;
  std::array<SpeedRow, kMaxObstacles> zeroing;  // unrelaxed zeroing rows, used twice below
  const auto obstacles = compensated.view();
  double forward_bound = std::numeric_limits<double>::infinity();
  double forward_hold = std::numeric_limits<double>::infinity();
  double reverse_bound = std::numeric_limits<double>::infinity();
  int most_violated = -1;
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    const Obstacle& o = obstacles[i];
    const double z = o.person ? z_person : p.z_safe;
    barriers[i] = barrier(o, p.robot_radius, z);
    zeroing[i] = zeroing_row(barriers[i], p.cbf_alpha);
    if (barriers[i].h < 0.0) {
      out.in_safe_set = false;
      if (most_violated < 0 || barriers[i].h < barriers[static_cast<std::size_t>(most_violated)].h)
        most_violated = static_cast<int>(i);
    }
    // A person may turn toward the robot at any moment: the bound (which carries the
    // guarantee) takes their closing speed as at least person_speed_bound, whatever the
    // estimate, so the robot can always stop before a person walking at that speed reaches
    // the clearance (the zeroing rows keep the estimate: they only shape the approach).
    Barrier for_bound = barriers[i];
    if (o.person) for_bound.closing_speed = std::max(for_bound.closing_speed, p.person_speed_bound);
    forward_bound =
        std::min(forward_bound, braking_speed_bound(for_bound, v0_high, v_box.hi, braking_grow));
    forward_hold =
        std::min(forward_hold, braking_speed_bound(for_bound, v0_high, v_box.hi, braking_hold));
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
  Interval w_range = w_box;
  if (forward_bound < v_box.lo && forward_hold >= v_box.lo) {
    forward_bound = forward_hold;
    w_range.lo = std::max(w_range.lo, -w_now);
    w_range.hi = std::min(w_range.hi, w_now);
    if (w_range.lo > w_range.hi) w_range = {pred.velocity.omega, pred.velocity.omega};
  }
  out.speed_bound = forward_bound;
  out.recovering = most_violated >= 0;

  // Goal: arrival latch, final in-place turn, slow-down zone.
  const PolarState polar = polar_state(pose, in.goal);
  const PolarRates rates = polar_rates(polar, tuning::kMinPolarRadius);
  out.r = polar.r;
  const ValueRate v1 = clf_v1(polar, rates);
  out.V1 = v1.value;
  const double heading_error = wrap_angle(in.goal.yaw - pose.yaw);
  // Equilibrium monitor: neither moved 0.25 m nor got 0.05 m nearer the goal for
  // equilibrium_timeout (sitting still, turning on the spot or rocking back and forth), or
  // circling without getting stuck_min_progress nearer than ever for stuck_timeout.
  constexpr double kLeftTheSpot = 0.25;    // [m]
  constexpr double kNearerTheGoal = 0.05;  // [m]
  if (!have_anchor_ || std::hypot(pose.x - anchor_.x, pose.y - anchor_.y) > kLeftTheSpot ||
      polar.r < anchor_r_ - kNearerTheGoal) {
    if (!have_anchor_ || polar.r < best_r_ - p.stuck_min_progress) {
      best_r_ = polar.r;
      no_progress_time_ = 0.0;
    }
    have_anchor_ = true;
    anchor_ = pose;
    anchor_r_ = polar.r;
    at_rest_time_ = 0.0;
  } else {
    at_rest_time_ += T;
  }
  if (polar.r < best_r_ - p.stuck_min_progress) {
    best_r_ = polar.r;
    no_progress_time_ = 0.0;
  } else {
    no_progress_time_ += T;
  }
  if (in.final_goal) {
    if (arrived_ && polar.r > tuning::kArrivalReleaseFactor * p.goal_position_tolerance) {
      arrived_ = false;
    }
    if (polar.r <= p.goal_position_tolerance &&
        std::abs(heading_error) <= p.goal_heading_tolerance) {
      arrived_ = true;
    }
    if (arrived_ || polar.r <= p.goal_position_tolerance) have_anchor_ = false;
    if (arrived_) return finish(ControlStatus::GoalReached, brake);
    if (polar.r <= p.goal_position_tolerance) {
      // The polar model is singular at r = 0: finish with a turn in place, which moves no
      // point of the disc footprint and so keeps every barrier.
      out.aligning = true;
      return finish(ControlStatus::Ok,
                    {brake.v, std::clamp(p.align_gain * heading_error, w_box.lo, w_box.hi)});
    }
  }

  Interval v_range = v_box;
  v_range.hi = std::min(v_range.hi, forward_bound);
  v_range.lo = std::max(v_range.lo, -reverse_bound);
  // No reachable speed keeps the braking distance (an obstacle appeared inside it): the robot
  // brakes, but the steering below still runs, so it can turn and the avoid mode can start.
  const bool infeasible = v_range.hi < v_box.lo || v_range.lo > v_box.hi || v_range.lo > v_range.hi;
  if (infeasible) v_range = {v_box.lo, v_box.lo};
  if (in.final_goal && polar.r < p.slowdown_radius) {
    v_range.hi = std::max(v_range.lo, std::min(v_range.hi, p.k3 * polar.r));
  }
  if (out.recovering) v_range.hi = std::max(v_range.lo, std::min(v_range.hi, p.recovery_speed));

  // Mode toggle with hysteresis on the obstacles lying toward the desired heading (-z1).
  const ValueRate z1 = steering_z1(polar, rates, p.k1);
  int nearest = -1;
  double nearest_h = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    // Only obstacles toward the desired heading and nearer than the goal can block the way.
    // And only those the swept disc would touch driving that way: a corridor wall beside the
    // line does not block it (steering around it led out of corridors and doorways).
    const double surface_distance = barriers[i].d - p.robot_radius - obstacles[i].radius;
    const double off_desired = wrap_angle(barriers[i].bearing + z1.value);
    const double lateral = std::abs(barriers[i].d * std::sin(off_desired));
    const double z_i = barriers[i].d - p.robot_radius - obstacles[i].radius - barriers[i].h;
    const bool in_the_way =
        std::cos(off_desired) <= 0.0 || lateral < p.robot_radius + obstacles[i].radius + z_i;
    if (std::abs(off_desired) <= p.avoid_cone && in_the_way && surface_distance < polar.r &&
        barriers[i].h < nearest_h) {
      nearest_h = barriers[i].h;
      nearest = static_cast<int>(i);
    }
  }
  auto kind = static_cast<AvoidHeading>(p.avoid_heading);
  // The avoided obstacle is kept in the frame of the pose (a point: its pose's yaw is unused).
  auto remember_avoided = [&](const Obstacle& o) {
    have_avoided_ = true;
    avoided_ = compose(pose, Pose2{o.x, o.y, 0.0});
    avoided_radius_ = o.radius;
  };
  // Deadlock rule (the CLF-CBF-QP's non-goal equilibria, Reis et al. 2021): at rest away from
  // the goal for equilibrium_timeout, steer around the blocking obstacle, alternating sides.
  const bool stuck = at_rest_time_ >= p.equilibrium_timeout || no_progress_time_ >= p.stuck_timeout;
  if (stuck) {
    have_anchor_ = false;
    no_progress_time_ = 0.0;
    int blocking = nearest;
    if (blocking < 0) {
      double best = std::numeric_limits<double>::infinity();
      for (std::size_t i = 0; i < obstacles.size(); ++i) {
        if (barriers[i].h < best) best = barriers[i].h, blocking = static_cast<int>(i);
      }
    }
    if (blocking >= 0) {
      mode_ = SteeringMode::Avoid;
      tangent_side_ = deadlock_side_;
      deadlock_side_ = -deadlock_side_;
      remember_avoided(obstacles[static_cast<std::size_t>(blocking)]);
      if (nearest < 0) nearest = blocking;
      solver_.reset();
    }
  } else if (mode_ == SteeringMode::GoToTarget && nearest >= 0 &&
             nearest_h < p.avoid_enter_clearance) {
    mode_ = SteeringMode::Avoid;
    tangent_side_ = tangent_side(obstacles[static_cast<std::size_t>(nearest)], -polar.delta);
    remember_avoided(obstacles[static_cast<std::size_t>(nearest)]);
    solver_.reset();
  } else if (mode_ == SteeringMode::Avoid) {
    // The nearest obstacle in sight replaces the remembered one. One out of sight still
    // blocks while it lies toward the target, nearer than it, within the exit clearance:
    // only moving changes that, turning in place cannot.
    if (nearest >= 0) remember_avoided(obstacles[static_cast<std::size_t>(nearest)]);
    double remembered_h = std::numeric_limits<double>::infinity();
    if (have_avoided_) {
      const Pose2 rel = compose(inverse(pose), avoided_);
      const Barrier b =
          barrier(Obstacle{rel.x, rel.y, avoided_radius_, 0.0, 0.0}, p.robot_radius, p.z_safe);
      if (std::abs(wrap_angle(b.bearing + z1.value)) <= p.avoid_cone && b.h + p.z_safe < polar.r) {
        remembered_h = b.h;
      }
    }
    if (std::min(nearest_h, remembered_h) > p.avoid_exit_clearance) {
      mode_ = SteeringMode::GoToTarget;
      have_avoided_ = false;
      solver_.reset();
    }
  }

  // z2 steers around the obstacle that limits the speed most along the current heading (in a
  // gap the nearest obstacle is often beside the robot, and its tangent runs into the other).
  int steer_around = nearest;
  double tightest = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    const SpeedRow& row = zeroing[i];
    if (row.v_coef > 1e-3 && row.rhs / row.v_coef < tightest) {
      tightest = row.rhs / row.v_coef;
      steer_around = static_cast<int>(i);
    }
  }
  if (tightest > p.avoid_speed) steer_around = nearest;
  // Outside the safe set (z_safe raised, a person stepped in): face away from the worst
  // obstacle and back out slowly; the braking bound lets the robot move only where it does not
  // get closer, and turning in place moves no point of the disc.
  if (out.recovering) {
    steer_around = most_violated;
    kind = AvoidHeading::Away;
  }

  QpTerms terms;
  terms.v1 = v1;
  terms.v = v_range;
  terms.omega = w_range;
  const bool steer_z2 = out.recovering || (mode_ == SteeringMode::Avoid && steer_around >= 0);
  if (!steer_z2) {
    terms.v2 = clf_v2(z1);
    terms.v2_extra_decay =
        2.0 * p.k2 * std::max(v0, 0.0) / std::max(polar.r, tuning::kMinPolarRadius);
  } else {
    terms.v2 = clf_v2(steering_z2(obstacles[static_cast<std::size_t>(steer_around)], kind,
                                  tangent_side_, p.avoid_tangent_angle));
    terms.go_to_target_clf = false;
    terms.speed_reward = out.recovering ? p.recovery_speed : p.avoid_speed;
  }
  out.V2 = terms.v2.value;

  // Barrier rows, each relaxed just enough that the brake command v_range.lo satisfies it:
  // the robot cannot decelerate faster, and the braking bound above carries the guarantee.
  std::array<SpeedRow, 2 * kMaxObstacles> rows;
  std::size_t num_rows = 0;
  auto add_row = [&](SpeedRow row) {
    row.rhs = std::max(row.rhs, row.v_coef * v_range.lo);
    rows[num_rows++] = row;
  };
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    add_row(zeroing[i]);
    if (p.cbf_reciprocal != 0 && barriers[i].h > 0.0)
      add_row(reciprocal_row(barriers[i], p.cbf_gamma));
  }
  terms.barrier_rows = {rows.data(), num_rows};
  build_qp(terms, p, problem_);
  const QpSolution sol = solver_.solve(problem_);
  out.qp_status = sol.status;
  out.qp_iterations = sol.iterations;
  const bool solved = sol.status == QpStatus::Optimal;
  if (!solved) solver_.reset();
  const double qp_omega = solved ? std::clamp(sol.x[kOmega], w_range.lo, w_range.hi) : brake.omega;

  if (infeasible) {
    // Nearly stopped: turning in place moves no point of the disc, so the steering objective
    // may turn it. Moving: brake straight (the plan the bound certified), unless braking while
    // turning at full rate to one side keeps more clearance on the obstacles in view.
    double omega = qp_omega;
    if (std::abs(v0) > p.max_linear_acceleration * T) {
      omega = 0.0;
      double best = fallback_clearance(barriers.data(), obstacles.data(), obstacles.size(),
                                       pred.velocity, 0.0, p, p.robot_radius);
      for (double candidate : {-p.max_yaw_rate, p.max_yaw_rate}) {
        const double c = fallback_clearance(barriers.data(), obstacles.data(), obstacles.size(),
                                            pred.velocity, candidate, p, p.robot_radius);
        if (c > best + 1e-3) best = c, omega = candidate;
      }
    }
    return finish(ControlStatus::Infeasible, {0.0, omega});
  }
  if (!solved) {
    return finish(sol.status == QpStatus::Infeasible ? ControlStatus::Infeasible
                                                     : ControlStatus::SolverFailed,
                  zero);
  }
  out.lambda1 = sol.x[kLambda1];
  out.lambda2 = sol.x[kLambda2];
  out.alpha1 = sol.x[kAlpha1];
  out.alpha2 = sol.x[kAlpha2];
  const double v = std::clamp(sol.x[kV], v_range.lo, v_range.hi);
  for (std::size_t i = 0; i < num_rows; ++i) {
    if (rows[i].v_coef * v >= rows[i].rhs - tuning::kActiveRowTolerance) ++out.active_rows;
  }
  if (v >= forward_bound - tuning::kActiveRowTolerance) ++out.active_rows;
  return finish(stuck ? ControlStatus::Stuck : ControlStatus::Ok, {v, qp_omega});
}

}  // namespace safenav::controller
