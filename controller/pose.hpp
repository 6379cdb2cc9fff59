#pragma once
// Planar poses and velocities shared by every layer. Frames follow REP-103/105: x forward,
// y left, z up, yaw counter-clockwise from x; metres, radians, seconds.

#include <cmath>
#include <numbers>

namespace safenav {

/// A planar pose: position [m] and heading [rad] in some frame (map, odom or base_link).
struct Pose2 {
  double x{0.0};    ///< [m]
  double y{0.0};    ///< [m]
  double yaw{0.0};  ///< [rad], counter-clockwise from the frame's x axis
};

/// Body-frame velocity of a unicycle.
struct Twist2 {
  double v{0.0};      ///< forward speed [m/s]
  double omega{0.0};  ///< yaw rate [rad/s], positive turns left
};

/// Wraps an angle to (-pi, pi].
inline double wrap_angle(double a) {
  a = std::remainder(a, 2.0 * std::numbers::pi);
  return a <= -std::numbers::pi ? a + 2.0 * std::numbers::pi : a;
}

/// The composition a * b of planar transforms: b given in a's frame, expressed in a's parent.
inline Pose2 compose(const Pose2& a, const Pose2& b) {
  const double c = std::cos(a.yaw);
  const double s = std::sin(a.yaw);
  return {a.x + c * b.x - s * b.y, a.y + s * b.x + c * b.y, wrap_angle(a.yaw + b.yaw)};
}

/// The inverse of a planar transform.
inline Pose2 inverse(const Pose2& a) {
  const double c = std::cos(a.yaw);
  const double s = std::sin(a.yaw);
  return {-c * a.x - s * a.y, s * a.x - c * a.y, wrap_angle(-a.yaw)};
}

}  // namespace safenav
