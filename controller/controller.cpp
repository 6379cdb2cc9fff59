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
#include "controller/safety_envelope.hpp"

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
  SafetyEnvelope& env = envelope_;
  build_safety_envelope(in, p, history_, &env, &out);
  if (env.fault != ControlStatus::Ok) {
    solver_.reset();
    return finish(env.fault, zero);
  }
  const double T = p.control_period;
  const Prediction& pred = env.pred;
  const Pose2& pose = env.pose;
  const Interval& v_box = env.v_box;
  const Interval& w_box = env.w_box;
  const Interval& w_range = env.w_range;
  const Twist2& brake = env.brake;
  const double v0 = env.v0;
  const auto& barriers = env.barriers;
  const auto& zeroing = env.zeroing;
  const auto obstacles = env.obstacles.view();
  const double forward_bound = env.forward_bound;
  const double reverse_bound = env.reverse_bound;
  const int most_violated = env.most_violated;

  if (!have_goal_ || in.goal.x != goal_.x || in.goal.y != goal_.y || in.goal.yaw != goal_.yaw) {
    have_goal_ = true;
    goal_ = in.goal;
    arrived_ = false;
    have_anchor_ = false;
    solver_.reset();
  }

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
      double best = fallback_clearance(env, pred.velocity, 0.0, p);
      for (double candidate : {-p.max_yaw_rate, p.max_yaw_rate}) {
        const double c = fallback_clearance(env, pred.velocity, candidate, p);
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
