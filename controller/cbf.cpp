#include "controller/cbf.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace safenav::controller {

Barrier barrier(const Obstacle& o, double robot_radius, double z_safe) {
  Barrier b;
  b.d = std::hypot(o.x, o.y);
  const double inv_d = b.d > 1e-12 ? 1.0 / b.d : 0.0;
  b.nx = -o.x * inv_d;
  b.ny = -o.y * inv_d;
  b.bearing = std::atan2(o.y, o.x);
  b.h = b.d - robot_radius - o.radius - z_safe;
  b.closing_speed = b.nx * o.vx + b.ny * o.vy;
  // h' = n . (v e - w) with e = (1, 0) in base_link.
  b.rate = {b.nx, 0.0, -b.closing_speed};
  return b;
}

SpeedRow zeroing_row(const Barrier& b, double alpha_h) {
  return {-b.rate.v_coef, alpha_h * b.h + b.rate.constant};
}

SpeedRow reciprocal_row(const Barrier& b, double gamma) {
  return {-b.rate.v_coef, gamma * b.h * b.h * b.h + b.rate.constant};
}

ValueRateB reciprocal_barrier(const Barrier& b) {
  const double inv_h = 1.0 / b.h;
  return {inv_h, combine(-inv_h * inv_h, b.rate, 0.0, b.rate)};
}

double plan_heading_change(const BrakingModel& m) {
  const double T = m.period;
  const double alpha = m.max_yaw_acceleration;
  const double w0 = std::min(std::abs(m.yaw_rate), m.max_yaw_rate);
  const double during_period =
      m.yaw_rate_held ? w0 * T : std::min(m.max_yaw_rate * T, w0 * T + 0.5 * alpha * T * T);
  const double w1 = m.yaw_rate_held ? w0 : std::min(m.max_yaw_rate, w0 + alpha * T);
  // Braking the yaw rate from w1 at alpha turns w1^2/(2 alpha); a lagged response turns at
  // most w1 * tau more (the integral of the lag's tracking error).
  return during_period + w1 * w1 / (2.0 * alpha) + w1 * m.velocity_lag;
}

namespace {

/// Largest root of A u^2 + B u + C = 0 (A, B >= 0, C <= 0), stable as A -> 0.
double largest_root(double A, double B, double C) {
  if (A <= 0.0 && B <= 0.0) return std::numeric_limits<double>::infinity();
  const double denominator = B + std::sqrt(B * B - 4.0 * A * C);
  return denominator > 0.0 ? -2.0 * C / denominator : 0.0;
}

}  // namespace

double braking_speed_bound(const Barrier& b, double v0, double /*u_upper*/, const BrakingModel& m) {
  const double a = m.deceleration;
  const double T = m.period;
  const double tau = m.velocity_lag;
  // Worst approach cosine -n.e(psi') over the headings the plan can reach.
  const double off_axis = std::max(0.0, std::abs(b.bearing) - plan_heading_change(m));
  const double c = off_axis >= 0.5 * std::numbers::pi ? 0.0 : std::cos(off_axis);
  const double w = std::max(b.closing_speed, 0.0);
  const double s0 = std::max(v0, 0.0);
  // Allowed loss of clearance: down to the margin, or none at all once inside it.
  const double slack = b.h - std::min(b.h, m.margin);
  // Path of the plan (reachable box: |u - s0| <= a T):
  //   u >= s0: at most T u (the ramp ends early at u) + u^2/(2a) braking + tau u (lag),
  //   u <= s0: T (s0 + u)/2 (the ramp down is at least that fast) + u^2/(2a) + tau s0.
  // The obstacle closes in at w over the stop time T + tau + u/a. Safe iff A u^2 + B u + C <= 0.
  const double A = c / (2.0 * a);
  const double C_up = w * (T + tau) - slack;
  if (C_up > 0.0) return -1.0;
  const double up = largest_root(A, c * (T + tau) + w / a, C_up);
  if (up >= s0) return up;
  const double C_down = c * (0.5 * T + tau) * s0 + w * (T + tau) - slack;
  if (C_down > 0.0) return -1.0;
  return largest_root(A, 0.5 * c * T + w / a, C_down);
}

}  // namespace safenav::controller
