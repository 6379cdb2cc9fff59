#pragma once
// The odometry motion model for a differential-drive base (Thrun et al., Probabilistic
// Robotics, table 5.6, as in nav2_amcl's DifferentialMotionModel): the odometry increment is
// split into a first rotation, a translation and a second rotation, each perturbed by a
// zero-mean Gaussian whose variance grows with the rotation and the translation.

#include "controller/pose.hpp"
#include "maps/laser_random.hpp"

namespace safenav::localization {

/// Noise coefficients: variances [rad^2] and [m^2] per squared rotation [rad^2] or squared
/// translation [m^2] of the increment.
struct MotionNoise {
  double alpha1{0.2};  ///< rotation from rotation
  double alpha2{0.2};  ///< rotation from translation
  double alpha3{0.2};  ///< translation from translation
  double alpha4{0.2};  ///< translation from rotation
};

/// One odometry increment decomposed; the noise standard deviations of its three parts.
struct MotionIncrement {
  double rot1{0.0};         ///< [rad] turn toward the direction of travel
  double trans{0.0};        ///< [m] distance travelled
  double rot2{0.0};         ///< [rad] turn after the translation
  double sigma_rot1{0.0};   ///< [rad]
  double sigma_trans{0.0};  ///< [m]
  double sigma_rot2{0.0};   ///< [rad]
};

/// Decomposes the odometry motion from `before` to `after` (both in the odom frame). A
/// translation under 1 cm has no meaningful direction: rot1 is then 0 (nav2 does the same).
/// Rotations enter the noise as their distance from 0 or pi, whichever is nearer, so that
/// driving backwards is not taken for a half turn.
MotionIncrement decompose(const Pose2& before, const Pose2& after, const MotionNoise& noise);

/// Applies `inc` with sampled noise to a particle's pose (map frame).
inline Pose2 sample_motion(const Pose2& pose, const MotionIncrement& inc, maps::Xoshiro256pp& rng,
                           const maps::ZigguratNormal& normal) {
  const double rot1 = inc.rot1 - inc.sigma_rot1 * normal(rng);
  const double trans = inc.trans - inc.sigma_trans * normal(rng);
  const double rot2 = inc.rot2 - inc.sigma_rot2 * normal(rng);
  const double heading = pose.yaw + rot1;
  return {pose.x + trans * std::cos(heading), pose.y + trans * std::sin(heading),
          wrap_angle(heading + rot2)};
}

}  // namespace safenav::localization
