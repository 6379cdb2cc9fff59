#pragma once
// Control barrier functions per obstacle (paper eqs. 16-23, 27-28, read as in
// controller-notes.md §4) and the braking-distance bound that makes the guarantee hold for the
// loop as it runs: sampled at the control period, with the speed rate-limited by the base's
// acceleration (notes §6). Everything is in base_link: robot at the origin, heading 0.

#include "controller/obstacles.hpp"
#include "controller/polar_state.hpp"

namespace safenav::controller {

/// h = d - R - rho - z_safe and its derivative h' = n . (v e(psi) - w), n = (p - p_o)/d.
struct Barrier {
  double h{0.0};   ///< [m] barrier value; the safe set is h >= 0
  double d{0.0};   ///< [m] centre distance
  double nx{0.0};  ///< unit vector obstacle -> robot, base_link
  double ny{0.0};
  double bearing{0.0};        ///< [rad] direction robot -> obstacle, base_link
  double closing_speed{0.0};  ///< [m/s] n . w: how fast the obstacle itself approaches
  Rate rate;                  ///< h' (affine in v only: relative degree one in v, zero in omega)
};
Barrier barrier(const Obstacle& o, double robot_radius, double z_safe);

/// A QP row in v alone: v_coef * v <= rhs.
struct SpeedRow {
  double v_coef{0.0};
  double rhs{0.0};
};

/// Zeroing barrier (ref. [4]): h' >= -alpha_h h  <=>  -n_x v <= alpha_h h - n.w.
SpeedRow zeroing_row(const Barrier& b, double alpha_h);

/// Reciprocal barrier (ref. [2]) B = 1/h: B' <= gamma / B  <=>  h' >= -gamma h^3. Only meaningful
/// inside the safe set (h > 0); callers skip it otherwise.
SpeedRow reciprocal_row(const Barrier& b, double gamma);

/// B = 1/h and B' = -h'/h^2 (eqs. 22-23; for tests and telemetry).
struct ValueRateB {
  double value{0.0};
  Rate rate;
};
ValueRateB reciprocal_barrier(const Barrier& b);

/// What the base can do in the time left before it must stop.
struct BrakingModel {
  double period{0.025};              ///< [s] control period T
  double deceleration{0.5};          ///< [m/s^2] guaranteed braking a
  double yaw_rate{0.0};              ///< [rad/s] current yaw rate
  double max_yaw_rate{1.0};          ///< [rad/s]
  double max_yaw_acceleration{2.0};  ///< [rad/s^2]
  double margin{0.0};                ///< [m] kept on top of h >= 0
  double velocity_lag{0.0};          ///< [s] first-order lag of the base's velocity response
  /// true: the yaw-rate command of this period is no larger in magnitude than yaw_rate (the
  /// plan turns no faster than now); false: any command within the acceleration limit.
  bool yaw_rate_held{false};
};

/// The largest forward speed command u [m/s] such that: the base (speed v0 when u takes
/// effect) ramps to u over one period, then the fallback command v = 0 (and the yaw rate
/// braked toward 0) stops it, and over all of that the clearance stays at least
/// min(h, margin) — for any heading the robot can reach meanwhile and with the obstacle
/// keeping its velocity. Inside the margin (h < margin) the level is h itself: the robot may
/// move but never closer. Uses the convexity of the distance, d(p + dp) >= d + n.dp, so the
/// bound holds in the worst heading, not only to first order. Returns a negative value if even
/// u = 0 is not safe, +infinity if the obstacle cannot be approached. `u_upper` is unused since
/// the heading cone no longer depends on the command (kept for source compatibility).
double braking_speed_bound(const Barrier& b, double v0, double u_upper, const BrakingModel& m);

/// Largest heading change [rad] the plan of braking_speed_bound can make: the yaw rate moves
/// toward any command for one period, then is braked to 0 (with the lag's overshoot).
double plan_heading_change(const BrakingModel& m);

}  // namespace safenav::controller
