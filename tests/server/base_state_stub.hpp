#pragma once
// What a Navigator test feeds in place of the drivers: a base state (link ok, stamped `t`) and
// an open-field scan.

#include <cstdint>
#include <limits>

#include "controller/pose.hpp"
#include "hardware/mobile_base.hpp"
#include "hardware/range_scanner.hpp"

namespace safenav::server::testing {

/// A base at `pose` moving at `velocity` (at rest by default), link ok, stamped `t` [s].
inline hardware::BaseState base_at(const Pose2& pose, double t, Twist2 velocity = {}) {
  hardware::BaseState b;
  b.stamp = t;
  b.odom_pose = pose;
  b.velocity = velocity;
  b.link = hardware::LinkState::Ok;
  b.mode = "test";
  return b;
}

/// A scan with no return at all (an open field) of 401 beams over 4 rad, stamped one 40 Hz
/// period before `t`.
inline hardware::LaserScan open_field_scan(double t, std::uint64_t seq) {
  hardware::LaserScan s;
  s.sequence = seq;
  s.stamp = t - 0.025;
  s.scan_period = 0.025;
  s.angle_min = -2.0;
  s.angle_increment = 4.0 / 400;
  s.range_min = 0.02;
  s.range_max = 30.0;
  s.ranges.assign(401, std::numeric_limits<float>::infinity());
  return s;
}

}  // namespace safenav::server::testing
