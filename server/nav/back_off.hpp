#pragma once
// Reversing along the path just driven (the stall recovery's back-off, issue #15 item 3). The
// laser sits at the front and does not see straight behind: the robot reverses only over its
// own trail (cells it stood on seconds ago, so free of the map's obstacles), slowly, and stops
// as soon as reversing would bring a laser return nearer than robot_radius + z_safe (or, if
// one already is, nearer than it is now). Pure computation, no allocation.

#include <array>
#include <span>

#include "controller/obstacles.hpp"
#include "controller/pose.hpp"

namespace safenav::server {

/// The last poses driven through (odom frame, where short paths are exact), one every
/// kTrailSpacing of travel, oldest dropped first.
class Trail {
 public:
  static constexpr int kCapacity = 64;
  static constexpr double kSpacing = 0.05;  ///< [m]
  /// Notes the robot at `odom_pose` (kept if kSpacing from the newest point).
  void record(const Pose2& odom_pose);
  /// Drops the newest point (the back-off has reached it).
  void pop() { count_ = count_ > 0 ? count_ - 1 : 0; }
  void clear() { count_ = 0; }
  int size() const { return count_; }
  /// i = 0 the oldest, size() - 1 the newest.
  const Pose2& at(int i) const;

 private:
  std::array<Pose2, kCapacity> ring_{};
  int head_{0};  ///< index of the oldest point
  int count_{0};
};

struct BackOffLimits {
  double speed{0.10};         ///< [m/s] reversing speed
  double max_yaw_rate{1.0};   ///< [rad/s]
  double clearance{0.70};     ///< [m] robot_radius + z_safe: kept to every laser return
  double check_length{0.30};  ///< [m] of reversing ahead of the robot checked for returns
};

struct BackOffStep {
  Twist2 command;         ///< to send (zero once done or blocked)
  bool blocked{false};    ///< a laser return lies in the band behind: stop here
  bool trail_end{false};  ///< no trail point left behind the robot
};

/// One cycle of reversing toward the trail's newest point not yet reached (points within
/// 0.08 m are popped). `obstacles` are in base_link. The command turns the robot's back
/// toward the target (in place while it points more than 0.5 rad off) and reverses at `speed`
/// scaled by how well it points there; the laser check is along that reverse motion.
BackOffStep back_off_step(const Pose2& odom_pose, Trail* trail,
                          const controller::ObstacleSet& obstacles, const BackOffLimits& limits);

}  // namespace safenav::server
