#pragma once
// The loop as it really runs (docs/controller.md §3.3): a command reaches the base D seconds
// after it is computed, and the scan the obstacles come from is some milliseconds old. Before
// the QP is built, the controller moves itself to the instant its new command takes effect:
// it predicts its state over D from the commands already sent (still in flight), and brings
// the obstacle points from the scan's time stamp into the frame of that predicted pose.

#include <array>
#include <span>

#include "controller/obstacles.hpp"
#include "controller/pose.hpp"
#include "controller/unicycle_model.hpp"

namespace safenav::controller {

/// The last commands the controller returned, newest last (fixed capacity, no heap).
class CommandHistory {
 public:
  static constexpr int kCapacity = 32;
  void push(const Twist2& command);
  void clear() { size_ = 0; }
  int size() const { return size_; }
  /// The command sent k periods ago, k >= 1 (k = 1 is the newest). k must be <= size().
  const Twist2& ago(int k) const;

 private:
  std::array<Twist2, kCapacity> items_{};
  int head_{0};  ///< where the next command goes
  int size_{0};
};

/// State of the base when the next command takes effect, relative to now.
struct Prediction {
  Pose2 pose;       ///< base_link at t + D, expressed in base_link at t
  Twist2 velocity;  ///< body velocity at t + D
};

/// Predicts the rate-limited unicycle (`limits`) from `velocity` over `delay` [s] >= 0. The
/// command sent k periods ago reaches the base at t - k T + delay; `sent` lists the commands of
/// the last periods, oldest first (sent.back() was sent one period ago). Before the oldest
/// listed command arrives the base is assumed to hold `velocity` (its previous command).
Prediction predict_over_delay(const Twist2& velocity, std::span<const Twist2> sent, double delay,
                              double period, const UnicycleLimits& limits);

/// Same, reading the commands from `history`.
Prediction predict_over_delay(const Twist2& velocity, const CommandHistory& history, double delay,
                              double period, const UnicycleLimits& limits);

/// Brings obstacles seen in base_link at `scan_pose` (base_link at the scan's stamp, expressed
/// in base_link now) into base_link at `predicted` (also expressed in base_link now), moving
/// each by its own velocity over `elapsed` [s] (scan age + delay), and grows each radius by
/// `position_error` + distance * `yaw_error` (what the odometry and the prediction can be off).
ObstacleSet compensate_obstacles(const ObstacleSet& at_scan, const Pose2& scan_pose,
                                 const Pose2& predicted, double elapsed, double position_error,
                                 double yaw_error);

}  // namespace safenav::controller
