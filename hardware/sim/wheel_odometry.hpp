#pragma once
// The odometry the simulated base reports: each true motion increment is turned into left and
// right wheel travel over the true (effective) wheel separation, read through each wheel's scale
// error, and integrated over the nominal separation, plus a yaw bias, random slip events and the
// optional multiplicative noise. The true pose (which the laser sees) is not touched.

#include <cstdint>
#include <random>

#include "controller/pose.hpp"
#include "hardware/sim/simulation_config.hpp"

namespace safenav::hardware::sim {

class WheelOdometry {
 public:
  WheelOdometry(const OdometryNoise& noise, std::uint64_t seed);

  /// Places the odometry at `pose` (the set_pose() convention: odom = map there).
  void reset(const Pose2& pose) { pose_ = pose; }
  /// What the base measures for one true motion increment.
  struct Increment {
    double distance{0.0};  ///< [m] forward travel (mean of the wheels)
    double yaw{0.0};       ///< [rad] heading change
  };
  /// The measured increment of the true motion from `before` to `after` over dt [s]; advances
  /// the noise and slip state but not pose() (the RMP model keeps its own integrators).
  Increment measure(const Pose2& before, const Pose2& after, double dt);
  /// measure(), then integrates the increment into pose() (midpoint heading).
  void integrate(const Pose2& before, const Pose2& after, double dt);
  /// The velocity the wheel encoders report for a true velocity (scale errors applied).
  Twist2 reported_velocity(const Twist2& truth) const;

  const Pose2& pose() const { return pose_; }
  std::uint64_t slip_events() const { return slip_events_; }
  /// True when any systematic error (wheel scales, separation, drift, slip) is configured.
  bool systematic() const { return systematic_; }

 private:
  double draw_slip_distance();

  OdometryNoise noise_;
  bool systematic_;
  std::mt19937_64 rng_;       // multiplicative noise (the simulator's original draws)
  std::mt19937_64 slip_rng_;  // slip events: a separate stream, so the first stays as it was
  double to_next_slip_;       // [m] of wheel travel until the next slip event
  std::uint64_t slip_events_{0};
  Pose2 pose_;
};

}  // namespace safenav::hardware::sim
