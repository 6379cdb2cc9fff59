#include "localization/motion_model.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace safenav::localization {
namespace {

/// Distance of an angle from 0 or pi, whichever is nearer [rad].
double turn_magnitude(double a) {
  return std::min(std::abs(wrap_angle(a)), std::abs(wrap_angle(a - std::numbers::pi)));
}

}  // namespace

MotionIncrement decompose(const Pose2& before, const Pose2& after, const MotionNoise& noise) {
  MotionIncrement inc;
  const double dx = after.x - before.x;
  const double dy = after.y - before.y;
  inc.trans = std::hypot(dx, dy);
  inc.rot1 = inc.trans < 0.01 ? 0.0 : wrap_angle(std::atan2(dy, dx) - before.yaw);
  inc.rot2 = wrap_angle(after.yaw - before.yaw - inc.rot1);
  const double r1 = turn_magnitude(inc.rot1);
  const double r2 = turn_magnitude(inc.rot2);
  const double t2 = inc.trans * inc.trans;
  inc.sigma_rot1 = std::sqrt(noise.alpha1 * r1 * r1 + noise.alpha2 * t2);
  inc.sigma_trans = std::sqrt(noise.alpha3 * t2 + noise.alpha4 * (r1 * r1 + r2 * r2));
  inc.sigma_rot2 = std::sqrt(noise.alpha1 * r2 * r2 + noise.alpha2 * t2);
  return inc;
}

}  // namespace safenav::localization
