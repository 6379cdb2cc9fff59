#pragma once
// Every tunable of the CLF-CBF-QP controller, declared once. `visit` lists each field with its
// name, range, unit and documentation; validation, JSON load/save, the server's parameter API
// and the web UI's form are all generated from that one list (style.md habit 5).

#include <span>
#include <string>
#include <vector>

#include "controller/unicycle_model.hpp"

namespace safenav::controller {

/// Steering target of the avoid mode (objective z2 = wrap(psi - psi_avoid), notes §3).
enum class AvoidHeading : int {
  Away = 0,     ///< straight away from the obstacle
  Tangent = 1,  ///< tangent to the obstacle, on the side nearer the target
};

/// Controller parameters, SI units. Defaults suit a Segway RMP 200 with a Hokuyo UTM-30LX.
struct ControllerParams {
  // Safety geometry.
  double z_safe{0.30};         ///< [m] clearance every barrier keeps (paper eq. 16)
  double robot_radius{0.40};   ///< [m] radius of the disc enclosing the footprint
  double safety_margin{0.02};  ///< [m] extra clearance for odometry/latency error
  double point_radius{0.02};   ///< [m] radius given to each laser obstacle point
  double z_safe_person{0.50};  ///< [m] clearance kept to people (confirmed tracks)
  /// [m/s] people are assumed to be able to walk toward the robot at up to this at any moment:
  /// the braking bound keeps the stopping distance to that (docs/controller.md §3.2, §7)
  double person_speed_bound{1.0};
  // Control law gains (paper eqs. 6-11).
  double k1{1.0};                     ///< [-] virtual-steering gain, delta* = atan(-k1 theta)
  double k2{3.0};                     ///< [-] steering convergence, z1' = -k2 (v/r) z1 (eq. 11)
  double k3{0.5};                     ///< [1/s] slow-down zone speed v <= k3 r (paper §II-A)
  double clf_alpha_min{0.1};          ///< [1/s] smallest CLF decay rate the QP may pick
  double clf_alpha_max{2.0};          ///< [1/s] largest CLF decay rate the QP may pick
  double alpha1_cost{10.0};           ///< [-] F(5), linear cost on alpha1 (paper §II-C)
  double alpha2_cost{1.0};            ///< [-] F(6), linear cost on alpha2 (paper §II-C)
  double alpha_regularisation{1e-6};  ///< [-] H(5,5) = H(6,6), makes the QP strictly convex
  double clf_row_scale{10.0};         ///< [-] CLF rows scaled by this (= slack weight squared)
  double cbf_alpha{2.0};              ///< [1/s] zeroing barrier h' >= -alpha_h h
  double cbf_gamma{20.0};             ///< [1/(m^2 s)] reciprocal barrier h' >= -gamma h^3
  int cbf_reciprocal{0};  ///< [-] 1: add the paper's reciprocal rows (they crawl in corridors)
  // Base limits (the command is rate-limited by them).
  double max_speed{0.8};                 ///< [m/s] forward speed limit
  double max_reverse_speed{0.0};         ///< [m/s] 0: never back into the laser's blind spot
  double max_yaw_rate{1.0};              ///< [rad/s]
  double max_linear_acceleration{0.5};   ///< [m/s^2] also the braking deceleration
  double max_angular_acceleration{2.0};  ///< [rad/s^2]
  double control_period{0.025};          ///< [s] one control step (Hokuyo at 40 Hz)
  // The loop as it runs (docs/controller.md §3.3): the bounds the guarantee is stated for.
  double actuation_delay{0.0};       ///< [s] command -> base delay when none is measured
  double max_actuation_delay{0.10};  ///< [s] bound D: a larger measured delay stops the robot
  double max_scan_age{0.075};        ///< [s] older obstacle data stops the robot
  /// [-] ... unless it is at most this many of the laser's own scan periods old (a 10 Hz laser
  /// delivers every scan older than max_scan_age)
  double max_scan_age_periods{2.0};
  double velocity_lag{0.05};            ///< [s] bound on the base's first-order velocity lag
  double speed_measurement_error{0.1};  ///< [-] bound on |measured - true| / true speed
  double recovery_speed{0.10};          ///< [m/s] speed cap while outside the safe set
  double equilibrium_timeout{3.0};      ///< [s] no progress this long, not at the goal: Stuck
  // Goal handling.
  double goal_position_tolerance{0.05};  ///< [m] arrival radius
  double goal_heading_tolerance{0.05};   ///< [rad] arrival heading error
  double slowdown_radius{1.0};           ///< [m] v <= k3 r inside this radius (final goal)
  double align_gain{1.5};                ///< [1/s] yaw-rate gain of the final in-place turn
  // Mode toggle z1 <-> z2 (hysteresis on the smallest barrier value h).
  double avoid_enter_clearance{0.40};  ///< [m] switch to z2 when min h drops below this
  double avoid_exit_clearance{0.70};   ///< [m] back to z1 when min h exceeds this
  double avoid_cone{1.6};              ///< [rad] only obstacles within +- this of the heading
  double avoid_speed{0.4};             ///< [m/s] cruise speed while steering around (z2)
  double avoid_tangent_angle{1.2};  ///< [rad] Tangent: angle of psi_avoid from the away direction
  int avoid_heading{static_cast<int>(AvoidHeading::Tangent)};  ///< AvoidHeading as int
  // Obstacle extraction from the laser scan.
  int scan_sectors{32};              ///< [-] angular sectors, one obstacle row each
  double scan_influence_range{4.0};  ///< [m] points farther than this are ignored
  // Moving-obstacle tracker (obstacle_tracker.hpp; docs/controller.md §3.2).
  int track_obstacles{1};                ///< [-] 1: tracked velocities enter the barrier rows
  double track_cluster_gap{0.20};        ///< [m] gap between returns that splits clusters
  double track_max_cluster_width{0.80};  ///< [m] wider clusters are static (walls)
  double track_range{8.0};               ///< [m] clusters farther than this are not tracked
  double track_gate{0.50};               ///< [m] association gate around a prediction
  double track_acceleration_noise{2.0};  ///< [m/s^2] process noise of the CV filter
  double track_measurement_noise{0.05};  ///< [m] std of a cluster centre
  int track_confirm_hits{3};             ///< [-] M hits ...
  int track_confirm_window{5};           ///< [-] ... in N scans confirm a track
  int track_max_misses{4};               ///< [-] consecutive misses before deletion
  double track_min_speed{0.15};          ///< [m/s] slower tracks report velocity 0
  int track_velocity_policy{1};          ///< [-] 0 full velocity, 1 approach component only
  // Route following.
  double waypoint_pass_radius{0.5};  ///< [m] an intermediate waypoint counts as passed here
  double stuck_timeout{6.0};         ///< [s] no progress for this long reports Stuck
  double stuck_min_progress{0.10};   ///< [m] progress that resets the stuck timer

  /// The base limits these parameters imply (for UnicycleModel and the command limiter).
  UnicycleLimits limits() const {
    return {max_speed, max_reverse_speed, max_yaw_rate, max_linear_acceleration,
            max_angular_acceleration};
  }
};

/// One field of ControllerParams, for generic code (validation, JSON, UI forms).
/// Exactly one of `real` / `integer` is non-null.
struct ParamField {
  const char* name;
  double ControllerParams::*real;
  int ControllerParams::*integer;
  double min;  ///< inclusive
  double max;  ///< inclusive
  const char* unit;
  const char* doc;

  double get(const ControllerParams& p) const { return real ? p.*real : p.*integer; }
  /// Sets the field; integer fields take the value rounded to nearest.
  void set(ControllerParams& p, double value) const;
};

/// All fields, in declaration order.
std::span<const ParamField> param_fields();

/// Calls f(const ParamField&) for every field.
template <class F>
void visit(F&& f) {
  for (const ParamField& field : param_fields()) f(field);
}

/// Every problem with `p` (ranges, non-finite values, cross-field rules), one message each,
/// e.g. "z_safe = -0.1 m is invalid: must be >= 0". Empty means valid.
std::vector<std::string> validation_errors(const ControllerParams& p);

/// Throws std::invalid_argument carrying all validation_errors(p), joined by "; ".
void validate(const ControllerParams& p);

}  // namespace safenav::controller
