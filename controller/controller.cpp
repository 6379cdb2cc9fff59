#include "controller/controller.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>

#include "controller/cbf.hpp"
#include "controller/clf.hpp"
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
      in.obstacles.size > kMaxObstacles) {
    return false;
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
    out.solve_time_us =
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
    return out;
  };

  // Reachable command box: the base slews at most a T per period (notes §6).
  const double T = p.control_period;
  const Interval v_box =
      reachable(std::isfinite(in.velocity.v) ? in.velocity.v : 0.0, p.max_linear_acceleration * T,
                -p.max_reverse_speed, p.max_speed);
  const Interval w_box = reachable(std::isfinite(in.velocity.omega) ? in.velocity.omega : 0.0,
                                   p.max_angular_acceleration * T, -p.max_yaw_rate, p.max_yaw_rate);
  const Twist2 brake{toward_zero(v_box), toward_zero(w_box)};
  if (!valid(in)) {
    solver_.reset();
    return finish(ControlStatus::InvalidInput, brake);
  }

  if (!have_goal_ || in.goal.x != goal_.x || in.goal.y != goal_.y || in.goal.yaw != goal_.yaw) {
    have_goal_ = true;
    goal_ = in.goal;
    arrived_ = false;
    solver_.reset();
  }

  // Barriers, clearance, and the braking-distance bound on the speed command.
  const double v0 = in.velocity.v;
  const BrakingModel braking{T,
                             p.max_linear_acceleration,
                             in.velocity.omega,
                             p.max_yaw_rate,
                             p.max_angular_acceleration,
                             p.safety_margin};
  std::array<Barrier, kMaxObstacles> barriers;
  std::array<SpeedRow, kMaxObstacles> zeroing;  // unrelaxed zeroing rows, used twice below
  const auto obstacles = in.obstacles.view();
  double forward_bound = std::numeric_limits<double>::infinity();
  double reverse_bound = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    const Obstacle& o = obstacles[i];
    barriers[i] = barrier(o, p.robot_radius, p.z_safe);
    zeroing[i] = zeroing_row(barriers[i], p.cbf_alpha);
    out.min_clearance = std::min(out.min_clearance, barriers[i].h + p.z_safe);
    out.in_safe_set = out.in_safe_set && barriers[i].h >= 0.0;
    forward_bound =
        std::min(forward_bound, braking_speed_bound(barriers[i], v0, v_box.hi, braking));
    if (p.max_reverse_speed > 0.0) {
      // Backing up is driving forward in the mirrored frame.
      const Obstacle mirrored{-o.x, -o.y, o.radius, -o.vx, -o.vy};
      const Barrier mb = barrier(mirrored, p.robot_radius, p.z_safe);
      reverse_bound = std::min(reverse_bound, braking_speed_bound(mb, -v0, -v_box.lo, braking));
    }
  }
  out.speed_bound = forward_bound;

  // Goal: arrival latch, final in-place turn, slow-down zone.
  const PolarState polar = polar_state(in.pose, in.goal);
  const PolarRates rates = polar_rates(polar, tuning::kMinPolarRadius);
  out.r = polar.r;
  const ValueRate v1 = clf_v1(polar, rates);
  out.V1 = v1.value;
  const double heading_error = wrap_angle(in.goal.yaw - in.pose.yaw);
  if (in.final_goal) {
    if (arrived_ && polar.r > tuning::kArrivalReleaseFactor * p.goal_position_tolerance) {
      arrived_ = false;
    }
    if (polar.r <= p.goal_position_tolerance &&
        std::abs(heading_error) <= p.goal_heading_tolerance) {
      arrived_ = true;
    }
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
  if (v_range.hi < v_box.lo || v_range.lo > v_box.hi || v_range.lo > v_range.hi) {
    // No reachable speed keeps the braking distance: brake as hard as the base can.
    solver_.reset();
    return finish(ControlStatus::Infeasible, brake);
  }
  if (in.final_goal && polar.r < p.slowdown_radius) {
    v_range.hi = std::max(v_range.lo, std::min(v_range.hi, p.k3 * polar.r));
  }

  // Mode toggle with hysteresis on the obstacles lying toward the desired heading (-z1).
  const ValueRate z1 = steering_z1(polar, rates, p.k1);
  int nearest = -1;
  double nearest_h = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    // Only obstacles toward the desired heading and nearer than the goal can block the way.
    const double surface_distance = barriers[i].h + p.z_safe;
    if (std::abs(wrap_angle(barriers[i].bearing + z1.value)) <= p.avoid_cone &&
        surface_distance < polar.r && barriers[i].h < nearest_h) {
      nearest_h = barriers[i].h;
      nearest = static_cast<int>(i);
    }
  }
  const auto kind = static_cast<AvoidHeading>(p.avoid_heading);
  // The avoided obstacle is kept in the frame of in.pose (a point: its pose's yaw is unused).
  auto remember_avoided = [&](const Obstacle& o) {
    have_avoided_ = true;
    avoided_ = compose(in.pose, Pose2{o.x, o.y, 0.0});
    avoided_radius_ = o.radius;
  };
  if (mode_ == SteeringMode::GoToTarget && nearest >= 0 && nearest_h < p.avoid_enter_clearance) {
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
      const Pose2 rel = compose(inverse(in.pose), avoided_);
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

  QpTerms terms;
  terms.v1 = v1;
  terms.v = v_range;
  terms.omega = w_box;
  if (mode_ == SteeringMode::GoToTarget || nearest < 0) {
    terms.v2 = clf_v2(z1);
    terms.v2_extra_decay =
        2.0 * p.k2 * std::max(v0, 0.0) / std::max(polar.r, tuning::kMinPolarRadius);
  } else {
    terms.v2 = clf_v2(steering_z2(obstacles[static_cast<std::size_t>(steer_around)], kind,
                                  tangent_side_, p.avoid_tangent_angle));
    terms.go_to_target_clf = false;
    terms.speed_reward = p.avoid_speed;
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
    if (barriers[i].h > 0.0) add_row(reciprocal_row(barriers[i], p.cbf_gamma));
  }
  terms.barrier_rows = {rows.data(), num_rows};
  build_qp(terms, p, problem_);
  const QpSolution sol = solver_.solve(problem_);
  out.qp_status = sol.status;
  out.qp_iterations = sol.iterations;
  if (sol.status != QpStatus::Optimal) {
    solver_.reset();
    return finish(sol.status == QpStatus::Infeasible ? ControlStatus::Infeasible
                                                     : ControlStatus::SolverFailed,
                  brake);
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
  return finish(ControlStatus::Ok, {v, std::clamp(sol.x[kOmega], w_box.lo, w_box.hi)});
}

}  // namespace safenav::controller
