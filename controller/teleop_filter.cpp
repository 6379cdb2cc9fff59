// The teleop safety filter (issue 19 item 1): an operator's velocity command is the nominal
// input of a QP with the navigation controller's own barriers, so driving by hand keeps the
// same guarantee as driving to a goal (docs/controller.md §7, docs/safety.md).
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>

#include "controller/controller.hpp"
#include "controller/safety_envelope.hpp"

namespace safenav::controller {

namespace {
/// [m/s], [rad/s] A command component counts as changed by the filter beyond this.
constexpr double kUnchanged = 1e-6;
/// A row or bound counts as active within this [m/s].
constexpr double kActive = 1e-7;
}  // namespace

const char* to_string(FilterLimit limit) {
  switch (limit) {
    case FilterLimit::None:
      return "none";
    case FilterLimit::BrakingBound:
      return "braking_bound";
    case FilterLimit::Barrier:
      return "barrier";
    case FilterLimit::Recovery:
      return "recovery";
    case FilterLimit::Acceleration:
      return "acceleration";
    case FilterLimit::SpeedLimit:
      return "speed_limit";
    case FilterLimit::NoReverse:
      return "no_reverse";
    case FilterLimit::YawRate:
      return "yaw_rate";
    case FilterLimit::Infeasible:
      return "infeasible";
    case FilterLimit::Fault:
      return "fault";
  }
  return "none";
}

FilterOutput Controller::filter(const ControlInput& in, const Twist2& nominal) {
  const auto start = std::chrono::steady_clock::now();
  const ControllerParams& p = params_;
  FilterOutput result;
  result.nominal = nominal;
  ControlOutput& out = result.control;
  out.mode = mode_;
  auto finish = [&](ControlStatus status, Twist2 command, FilterLimit limit, int obstacle) {
    out.status = status;
    out.command = command;
    result.limit = limit;
    result.obstacle = obstacle;
    history_.push(command);
    out.solve_time_us =
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
    return result;
  };
  const Twist2 zero{0.0, 0.0};
  SafetyEnvelope& env = envelope_;
  build_safety_envelope(in, p, history_, &env, &out);
  if (env.fault == ControlStatus::Ok &&
      (!std::isfinite(nominal.v) || !std::isfinite(nominal.omega)))
    env.fault = ControlStatus::InvalidInput;
  if (env.fault != ControlStatus::Ok) {
    filter_solver_.reset();
    return finish(env.fault, zero, FilterLimit::Fault, -1);
  }

  // The speeds the barriers allow, exactly as in step(): the reachable box cut by the braking
  // bound (and its mirror backing up), capped at recovery_speed outside the safe set.
  Interval v_range = env.v_box;
  v_range.hi = std::min(v_range.hi, env.forward_bound);
  v_range.lo = std::max(v_range.lo, -env.reverse_bound);
  const Interval w_range = env.w_range;
  const bool infeasible =
      v_range.hi < env.v_box.lo || v_range.lo > env.v_box.hi || v_range.lo > v_range.hi;
  if (infeasible) {
    // Moving: brake straight, or while turning to the side that keeps more clearance (the
    // plan the bound certified). Nearly stopped: a turn in place moves no point of the disc,
    // so the operator may turn.
    const double T = p.control_period;
    double omega = std::clamp(nominal.omega, w_range.lo, w_range.hi);
    if (std::abs(env.v0) > p.max_linear_acceleration * T) {
      omega = 0.0;
      double best = fallback_clearance(env, env.pred.velocity, 0.0, p);
      for (double candidate : {-p.max_yaw_rate, p.max_yaw_rate}) {
        const double c = fallback_clearance(env, env.pred.velocity, candidate, p);
        if (c > best + 1e-3) best = c, omega = candidate;
      }
    }
    filter_solver_.reset();
    return finish(ControlStatus::Infeasible, {0.0, omega}, FilterLimit::Infeasible,
                  env.forward_limiter);
  }
  const bool recovering = env.most_violated >= 0;
  if (recovering) v_range.hi = std::max(v_range.lo, std::min(v_range.hi, p.recovery_speed));

  // minimise 1/2 |u|^2 - nominal . u  (= 1/2 |u - nominal|^2 + const), u = (v, omega),
  // s.t. the barrier rows (relaxed so that the brake command satisfies them, as in step()).
  QpProblem& qp = filter_problem_;
  qp.num_variables = 2;
  qp.hessian_diagonal.setOnes();
  qp.linear_cost.setZero();
  qp.linear_cost[0] = -nominal.v;
  qp.linear_cost[1] = -nominal.omega;
  qp.lower_bound[0] = v_range.lo;
  qp.upper_bound[0] = v_range.hi;
  qp.lower_bound[1] = w_range.lo;
  qp.upper_bound[1] = w_range.hi;
  std::array<int, 2 * kMaxObstacles> row_obstacle{};
  int rows = 0;
  const auto obstacles = env.obstacles.view();
  auto add_row = [&](SpeedRow row, int obstacle) {
    row.rhs = std::max(row.rhs, row.v_coef * v_range.lo);
    qp.A(rows, 0) = row.v_coef;
    qp.A(rows, 1) = 0.0;
    qp.b[rows] = row.rhs;
    row_obstacle[static_cast<std::size_t>(rows)] = obstacle;
    ++rows;
  };
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    add_row(env.zeroing[i], static_cast<int>(i));
    if (p.cbf_reciprocal != 0 && env.barriers[i].h > 0.0)
      add_row(reciprocal_row(env.barriers[i], p.cbf_gamma), static_cast<int>(i));
  }
  qp.num_rows = rows;
  const QpSolution sol = filter_solver_.solve(qp);
  out.qp_status = sol.status;
  out.qp_iterations = sol.iterations;
  if (sol.status != QpStatus::Optimal) {
    filter_solver_.reset();
    return finish(sol.status == QpStatus::Infeasible ? ControlStatus::Infeasible
                                                     : ControlStatus::SolverFailed,
                  zero, FilterLimit::Fault, -1);
  }
  const double v = std::clamp(sol.x[0], v_range.lo, v_range.hi);
  const double omega = std::clamp(sol.x[1], w_range.lo, w_range.hi);

  // What limited it: the active constraint that explains the change.
  int binding_row = -1;
  for (int r = 0; r < rows; ++r) {
    if (qp.A(r, 0) * v >= qp.b[r] - kActive) {
      ++out.active_rows;
      if (binding_row < 0 && qp.A(r, 0) > 0.0) binding_row = r;
    }
  }
  if (v >= env.forward_bound - kActive) ++out.active_rows;
  FilterLimit limit = FilterLimit::None;
  int obstacle = -1;
  if (nominal.v > v + kUnchanged) {
    if (binding_row >= 0) {
      limit = FilterLimit::Barrier;
      obstacle = row_obstacle[static_cast<std::size_t>(binding_row)];
    } else if (v >= env.forward_bound - kActive) {
      limit = FilterLimit::BrakingBound;
      obstacle = env.forward_limiter;
    } else if (recovering && v >= p.recovery_speed - kActive) {
      limit = FilterLimit::Recovery;
      obstacle = env.most_violated;
    } else if (v >= std::min(p.max_speed, in.speed_limit) - kActive) {
      limit = FilterLimit::SpeedLimit;
    } else {
      limit = FilterLimit::Acceleration;
    }
  } else if (nominal.v < v - kUnchanged) {
    if (v > env.v_box.lo + kActive && v <= -env.reverse_bound + kActive) {
      limit = FilterLimit::BrakingBound;  // the mirrored bound: something close behind
    } else if (v <= env.v_box.lo + kActive && env.v_box.lo > -p.max_reverse_speed + kActive) {
      limit = FilterLimit::Acceleration;
    } else {
      limit = p.max_reverse_speed > 0.0 ? FilterLimit::SpeedLimit : FilterLimit::NoReverse;
    }
  } else if (std::abs(nominal.omega - omega) > kUnchanged) {
    if (std::abs(omega) >= p.max_yaw_rate - kActive) {
      limit = FilterLimit::YawRate;
    } else if (w_range.lo > env.w_box.lo || w_range.hi < env.w_box.hi) {
      // The braking plan holds the yaw rate (turning faster would leave no safe speed).
      limit = FilterLimit::BrakingBound;
      obstacle = env.forward_limiter;
    } else {
      limit = FilterLimit::Acceleration;
    }
  }
  return finish(ControlStatus::Ok, {v, omega}, limit, obstacle);
}

}  // namespace safenav::controller
