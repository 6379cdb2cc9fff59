#include "controller/controller_params.hpp"

#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>

namespace safenav::controller {
namespace {

using P = ControllerParams;
constexpr double kPi = std::numbers::pi;

constexpr ParamField real(const char* name, double P::*field, double min, double max,
                          const char* unit, const char* doc) {
  return {name, field, nullptr, min, max, unit, doc};
}
constexpr ParamField integer(const char* name, int P::*field, double min, double max,
                             const char* unit, const char* doc) {
  return {name, nullptr, field, min, max, unit, doc};
}

const ParamField kFields[] = {
    real("z_safe", &P::z_safe, 0.0, 2.0, "m", "clearance every barrier keeps (paper eq. 16)"),
    real("robot_radius", &P::robot_radius, 0.05, 2.0, "m",
         "radius of the disc enclosing the robot footprint"),
    real("safety_margin", &P::safety_margin, 0.0, 0.5, "m",
         "extra clearance for odometry and latency error"),
    real("point_radius", &P::point_radius, 0.0, 0.5, "m", "radius given to each laser point"),
    real("z_safe_person", &P::z_safe_person, 0.0, 3.0, "m",
         "clearance kept to people (confirmed tracker tracks); never less than z_safe"),
    real("person_speed_bound", &P::person_speed_bound, 0.0, 3.0, "m/s",
         "people may walk toward the robot at up to this at any moment: the braking bound keeps "
         "the stopping distance to that"),
    real("k1", &P::k1, 0.01, 20.0, "", "virtual steering gain, delta* = atan(-k1 theta) (eq. 6)"),
    real("k2", &P::k2, 0.0, 50.0, "", "steering convergence z1' = -k2 (v/r) z1 (eq. 11)"),
    real("k3", &P::k3, 0.01, 10.0, "1/s", "slow-down zone speed v <= k3 r"),
    real("clf_alpha_min", &P::clf_alpha_min, 0.0, 100.0, "1/s", "smallest CLF decay rate"),
    real("clf_alpha_max", &P::clf_alpha_max, 0.001, 100.0, "1/s", "largest CLF decay rate"),
    real("alpha1_cost", &P::alpha1_cost, 0.0, 1000.0, "", "linear cost F(5) on alpha1"),
    real("alpha2_cost", &P::alpha2_cost, 0.0, 1000.0, "", "linear cost F(6) on alpha2"),
    real("alpha_regularisation", &P::alpha_regularisation, 1e-9, 1e-2, "",
         "H(5,5) = H(6,6); makes the QP strictly convex"),
    real("clf_row_scale", &P::clf_row_scale, 0.01, 1000.0, "",
         "CLF rows are scaled by this; equivalent to a slack weight of its square"),
    real("cbf_alpha", &P::cbf_alpha, 0.01, 100.0, "1/s", "zeroing barrier h' >= -alpha_h h"),
    real("cbf_gamma", &P::cbf_gamma, 0.01, 1000.0, "1/(m^2 s)",
         "reciprocal barrier B' <= gamma / B, i.e. h' >= -gamma h^3"),
    integer("cbf_reciprocal", &P::cbf_reciprocal, 0, 1, "",
            "1: add the paper's reciprocal rows (their gamma h^3 cap crawls in corridors); "
            "0: zeroing rows only"),
    real("max_speed", &P::max_speed, 0.01, 3.5, "m/s", "forward speed limit"),
    real("max_reverse_speed", &P::max_reverse_speed, 0.0, 0.5, "m/s",
         "reverse speed limit; 0 keeps the robot out of the laser's blind spot"),
    real("max_yaw_rate", &P::max_yaw_rate, 0.01, 3.0, "rad/s", "yaw rate limit"),
    real("max_linear_acceleration", &P::max_linear_acceleration, 0.05, 5.0, "m/s^2",
         "acceleration and braking limit of the base"),
    real("max_angular_acceleration", &P::max_angular_acceleration, 0.05, 20.0, "rad/s^2",
         "yaw acceleration limit of the base"),
    real("control_period", &P::control_period, 0.001, 0.5, "s", "control step period"),
    real("actuation_delay", &P::actuation_delay, 0.0, 0.5, "s",
         "command-to-base delay assumed when the input carries no measured one"),
    real("max_actuation_delay", &P::max_actuation_delay, 0.0, 0.5, "s",
         "delay bound D of the guarantee: a larger (measured) delay stops the robot"),
    real("max_scan_age", &P::max_scan_age, 0.0, 0.5, "s",
         "obstacles from an older scan stop the robot (unless within max_scan_age_periods)"),
    real("max_scan_age_periods", &P::max_scan_age_periods, 0.0, 10.0, "",
         "a scan at most this many of the laser's own scan periods old is accepted too (10 Hz "
         "lasers)"),
    real("velocity_lag", &P::velocity_lag, 0.0, 0.5, "s",
         "bound on the first-order lag of the base's velocity response"),
    real("speed_measurement_error", &P::speed_measurement_error, 0.0, 0.5, "",
         "bound on the relative error of the measured speed"),
    real("recovery_speed", &P::recovery_speed, 0.01, 1.0, "m/s",
         "speed cap while backing out of a violated clearance (e.g. z_safe raised)"),
    real("equilibrium_timeout", &P::equilibrium_timeout, 0.1, 60.0, "s",
         "neither 0.25 m moved nor 0.05 m nearer the goal for this long: status Stuck and the "
         "deadlock rule"),
    real("goal_position_tolerance", &P::goal_position_tolerance, 0.005, 1.0, "m", "arrival radius"),
    real("goal_heading_tolerance", &P::goal_heading_tolerance, 0.005, kPi, "rad",
         "arrival heading error"),
    real("slowdown_radius", &P::slowdown_radius, 0.0, 10.0, "m",
         "v <= k3 r inside this radius of a final goal"),
    real("align_gain", &P::align_gain, 0.1, 10.0, "1/s", "yaw gain of the final in-place turn"),
    real("avoid_enter_clearance", &P::avoid_enter_clearance, 0.0, 5.0, "m",
         "switch to the avoid objective z2 when the smallest h drops below this"),
    real("avoid_exit_clearance", &P::avoid_exit_clearance, 0.0, 5.0, "m",
         "switch back to z1 when the smallest h exceeds this (hysteresis)"),
    real("avoid_cone", &P::avoid_cone, 0.1, kPi, "rad",
         "only obstacles within this angle of the heading trigger z2"),
    real("avoid_speed", &P::avoid_speed, 0.0, 3.5, "m/s", "cruise speed while in z2"),
    real("avoid_tangent_angle", &P::avoid_tangent_angle, 0.5, 0.5 * kPi, "rad",
         "Tangent heading: angle from the away direction; pi/2 is the pure tangent, less "
         "spirals outward so the clearance grows and z2 ends"),
    integer("avoid_heading", &P::avoid_heading, 0, 1, "",
            "z2 target heading: 0 straight away from the obstacle, 1 tangent nearer the target"),
    integer("scan_sectors", &P::scan_sectors, 1, 32, "",
            "angular sectors of the scan, "
            "one obstacle row each"),
    real("scan_influence_range", &P::scan_influence_range, 0.1, 30.0, "m",
         "laser points farther than this are ignored"),
    integer("track_obstacles", &P::track_obstacles, 0, 1, "",
            "1: track small moving clusters of the scan and give their barrier rows the "
            "velocity (0: every obstacle is static)"),
    real("track_cluster_gap", &P::track_cluster_gap, 0.01, 2.0, "m",
         "consecutive laser returns farther apart than this start a new cluster"),
    real("track_max_cluster_width", &P::track_max_cluster_width, 0.05, 5.0, "m",
         "wider clusters are static structure (walls) and are not tracked"),
    real("track_range", &P::track_range, 0.1, 60.0, "m",
         "clusters farther than this are not tracked"),
    real("track_gate", &P::track_gate, 0.01, 5.0, "m",
         "a cluster farther than this from a track's prediction cannot update it"),
    real("track_acceleration_noise", &P::track_acceleration_noise, 0.001, 50.0, "m/s^2",
         "process noise of the constant-velocity filter (std of the acceleration)"),
    real("track_measurement_noise", &P::track_measurement_noise, 0.001, 1.0, "m",
         "std of a cluster centre estimate"),
    integer("track_confirm_hits", &P::track_confirm_hits, 1, 32, "",
            "a track is confirmed after this many matches ..."),
    integer("track_confirm_window", &P::track_confirm_window, 1, 32, "",
            "... within this many consecutive scans"),
    integer("track_max_misses", &P::track_max_misses, 0, 1000, "",
            "a track is deleted after more consecutive scans without a match"),
    real("track_min_speed", &P::track_min_speed, 0.0, 5.0, "m/s",
         "noise floor: tracks slower than this give velocity 0"),
    integer("track_velocity_policy", &P::track_velocity_policy, 0, 1, "",
            "0: rows get the full estimated velocity; 1: only its component toward the robot "
            "(a wrong 'moving away' estimate cannot remove caution)"),
    real("waypoint_pass_radius", &P::waypoint_pass_radius, 0.05, 5.0, "m",
         "an intermediate waypoint counts as passed within this radius"),
    real("stuck_timeout", &P::stuck_timeout, 0.5, 120.0, "s",
         "no progress for this long reports Stuck"),
    real("stuck_min_progress", &P::stuck_min_progress, 0.01, 5.0, "m",
         "progress toward the goal that resets the stuck timer"),
};

std::string format_number(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.6g", value);
  return buffer;
}

std::string describe(const ParamField& field, double value) {
  std::string text = std::string(field.name) + " = " + format_number(value);
  if (field.unit[0] != '\0') text += std::string(" ") + field.unit;
  return text + " is invalid: ";
}

}  // namespace

void ParamField::set(ControllerParams& p, double value) const {
  if (real) {
    p.*real = value;
  } else {
    p.*integer = std::isfinite(value) ? static_cast<int>(std::lround(value)) : -1;
  }
}

std::span<const ParamField> param_fields() { return kFields; }

std::vector<std::string> validation_errors(const ControllerParams& p) {
  std::vector<std::string> errors;
  for (const ParamField& field : param_fields()) {
    const double value = field.get(p);
    const std::string unit = field.unit[0] != '\0' ? std::string(" ") + field.unit : "";
    if (!std::isfinite(value)) {
      errors.push_back(describe(field, value) + "must be finite");
    } else if (value < field.min) {
      errors.push_back(describe(field, value) + "must be >= " + format_number(field.min) + unit);
    } else if (value > field.max) {
      errors.push_back(describe(field, value) + "must be <= " + format_number(field.max) + unit);
    }
  }
  if (p.avoid_exit_clearance <= p.avoid_enter_clearance) {
    errors.push_back("avoid_exit_clearance = " + format_number(p.avoid_exit_clearance) +
                     " m is invalid: must be > avoid_enter_clearance = " +
                     format_number(p.avoid_enter_clearance) + " m (hysteresis)");
  }
  if (p.actuation_delay > p.max_actuation_delay) {
    errors.push_back("actuation_delay = " + format_number(p.actuation_delay) +
                     " s is invalid: must be <= max_actuation_delay = " +
                     format_number(p.max_actuation_delay) + " s");
  }
  if (p.clf_alpha_min > p.clf_alpha_max) {
    errors.push_back(
        "clf_alpha_min = " + format_number(p.clf_alpha_min) +
        " 1/s is invalid: must be <= clf_alpha_max = " + format_number(p.clf_alpha_max) + " 1/s");
  }
  if (p.track_confirm_hits > p.track_confirm_window) {
    errors.push_back(
        "track_confirm_hits = " + format_number(p.track_confirm_hits) +
        " is invalid: must be <= track_confirm_window = " + format_number(p.track_confirm_window));
  }
  if (p.waypoint_pass_radius <= p.goal_position_tolerance) {
    errors.push_back("waypoint_pass_radius = " + format_number(p.waypoint_pass_radius) +
                     " m is invalid: must be > goal_position_tolerance = " +
                     format_number(p.goal_position_tolerance) + " m");
  }
  return errors;
}

void validate(const ControllerParams& p) {
  const std::vector<std::string> errors = validation_errors(p);
  if (errors.empty()) return;
  std::string message;
  for (const std::string& e : errors) message += (message.empty() ? "" : "; ") + e;
  throw std::invalid_argument(message);
}

}  // namespace safenav::controller
