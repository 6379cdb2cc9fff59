#include "hardware/sim/wheel_odometry.hpp"

#include <cmath>
#include <limits>

namespace safenav::hardware::sim {

WheelOdometry::WheelOdometry(const OdometryNoise& noise, std::uint64_t seed)
    : noise_(noise),
      systematic_(noise.left_wheel_scale_error != 0.0 || noise.right_wheel_scale_error != 0.0 ||
                  noise.wheel_separation_error != 0.0 || noise.yaw_drift_rate != 0.0 ||
                  noise.slip_rate > 0.0),
      rng_(seed ^ 0x9e3779b97f4a7c15ULL),
      slip_rng_(seed ^ 0x5851f42d4c957f2dULL),
      to_next_slip_(draw_slip_distance()) {}

double WheelOdometry::draw_slip_distance() {
  if (!(noise_.slip_rate > 0.0)) return std::numeric_limits<double>::infinity();
  return std::exponential_distribution<double>(noise_.slip_rate)(slip_rng_);
}

WheelOdometry::Increment WheelOdometry::measure(const Pose2& before, const Pose2& after,
                                                double dt) {
  const OdometryNoise& n = noise_;
  const double c = std::cos(before.yaw), s = std::sin(before.yaw);
  double ds = c * (after.x - before.x) + s * (after.y - before.y);
  double dyaw = wrap_angle(after.yaw - before.yaw);
  double wheel_travel = 0.0;  // [m] mean absolute travel of the two wheels
  if (systematic_) {
    // The wheels roll over the effective separation; the odometry divides by the nominal one.
    const double half_true = 0.5 * n.wheel_separation * (1.0 + n.wheel_separation_error);
    const double left = (ds - dyaw * half_true) * (1.0 + n.left_wheel_scale_error);
    const double right = (ds + dyaw * half_true) * (1.0 + n.right_wheel_scale_error);
    ds = 0.5 * (left + right);
    dyaw = (right - left) / n.wheel_separation + n.yaw_drift_rate * dt;
    wheel_travel = 0.5 * (std::abs(left) + std::abs(right));
  }
  if (n.linear_stddev > 0.0) ds *= 1.0 + std::normal_distribution<double>(0, n.linear_stddev)(rng_);
  if (n.angular_stddev > 0.0)
    dyaw *= 1.0 + std::normal_distribution<double>(0, n.angular_stddev)(rng_);
  if (wheel_travel > 0.0 && (to_next_slip_ -= wheel_travel) <= 0.0) {
    // A slip: the wheels turned without the base following (or the reverse) for an instant.
    ++slip_events_;
    if (n.slip_distance_stddev > 0.0)
      ds += std::normal_distribution<double>(0, n.slip_distance_stddev)(slip_rng_);
    if (n.slip_yaw_stddev > 0.0)
      dyaw += std::normal_distribution<double>(0, n.slip_yaw_stddev)(slip_rng_);
    to_next_slip_ = draw_slip_distance();
  }
  return {ds, dyaw};
}

void WheelOdometry::integrate(const Pose2& before, const Pose2& after, double dt) {
  const auto [ds, dyaw] = measure(before, after, dt);
  const double mid = pose_.yaw + 0.5 * dyaw;
  pose_.x += ds * std::cos(mid);
  pose_.y += ds * std::sin(mid);
  pose_.yaw = wrap_angle(pose_.yaw + dyaw);
}

Twist2 WheelOdometry::reported_velocity(const Twist2& truth) const {
  if (!systematic_) return truth;
  const OdometryNoise& n = noise_;
  const double half_true = 0.5 * n.wheel_separation * (1.0 + n.wheel_separation_error);
  const double left = (truth.v - truth.omega * half_true) * (1.0 + n.left_wheel_scale_error);
  const double right = (truth.v + truth.omega * half_true) * (1.0 + n.right_wheel_scale_error);
  return {0.5 * (left + right), (right - left) / n.wheel_separation};
}

}  // namespace safenav::hardware::sim
