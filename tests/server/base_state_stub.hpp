#pragma once
// The base state a Navigator test feeds in place of a driver: link ok, stamped `t`.

#include "controller/pose.hpp"
#include "hardware/mobile_base.hpp"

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

}  // namespace safenav::server::testing
