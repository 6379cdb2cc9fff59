#pragma once
// Which waypoint of a route the robot is driving to, and whether it is still making progress.
// Intermediate waypoints are passed without stopping: the target moves on when the robot is
// within the pass radius of it or has crossed the line through it perpendicular to the route.
// StallRecovery is what happens when that progress stops (the CLF-CBF local minimum: the CBF
// holds the robot at an obstacle's barrier while the CLF pushes into it): re-plan from the
// current pose, then turn in place toward the new route, then resume; a bounded number of
// times, then give up. Pure computation, time passed in, no allocation.

#include <array>
#include <cmath>
#include <cstdint>

#include "controller/pose.hpp"
#include "server/protocol/telemetry.hpp"

namespace safenav::server {

class RouteProgress {
 public:
  /// Starts following `count` waypoints (last = goal pose) from `pose` at time t. Legs longer
  /// than `max_leg` [m] are split evenly (capacity permitting), so the target stays near the
  /// route line: a robot pushed off a long leg is pulled back to it instead of cutting the
  /// corner toward a far waypoint, past whatever lies between.
  void reset(const Pose2* waypoints, int count, const Pose2& pose, double t,
             double max_leg = INFINITY);
  void clear() { count_ = 0; }

  /// Advances the target for the robot at `pose`; returns the target index.
  int update(const Pose2& pose, double pass_radius);
  /// Notes progress at time t; true when no progress of `min_progress` [m] for `timeout` [s].
  /// Within reach of the goal the progress asked for is at most half of what is left to the
  /// `arrival` radius [m]: the final approach slows as v <= k3 r, and its last centimetres
  /// are not a stall (issue 19, D5).
  bool stuck(const Pose2& pose, double t, double min_progress, double timeout,
             double arrival = 0.0);
  /// Restarts the stuck timer (e.g. while turning in place at the goal, or paused).
  void hold(const Pose2& pose, double t);

  int count() const { return count_; }
  int index() const { return index_; }
  bool final_target() const { return count_ > 0 && index_ == count_ - 1; }
  const Pose2& target() const { return route_[static_cast<std::size_t>(index_)]; }
  const Pose2& at(int i) const { return route_[static_cast<std::size_t>(i)]; }
  /// Distance [m] still to drive along the route from `pose`.
  double remaining(const Pose2& pose) const;
  /// The look-ahead target: the point `lookahead` [m] along the route beyond the robot's
  /// projection onto the leg it is driving (or the one before), heading along the route
  /// there. Returns false (and leaves *out alone) when less than `lookahead` of the route is
  /// left: then the final pose is the target.
  bool carrot(const Pose2& pose, double lookahead, Pose2* out) const;

 private:
  std::array<Pose2, kMaxTelemetryRoute> route_{};
  int count_{0};
  int index_{0};
  double best_remaining_{0.0};
  double progress_time_{0.0};
};

enum class RecoveryPhase : std::uint8_t {
  Idle,        ///< normal driving
  BackingOff,  ///< reversing along the path just driven (escalation steps 2 and 3)
  Replanning,  ///< waiting for a route from the current pose (robot stopped)
  Stopping,    ///< route in hand, braking to a stand-still before the turn
  Rotating,    ///< turning in place toward the new route (v = 0 keeps every disc barrier)
};
const char* to_string(RecoveryPhase phase);

/// The escalation ladder (issue #15 item 3): a recovery that failed at one spot is not tried
/// again the same way. Attempt 1 at a spot re-plans from where the robot stands; attempt 2
/// backs off along the path just driven and re-plans with the stall spot's roadmap edges
/// cost-raised; attempt 3 (and any later) backs off again and re-plans with them left out, so
/// the route goes round the other side of whatever holds the robot if there is one.
enum class RecoveryStep : std::uint8_t { None, Replan, BackOffAvoid, OtherSide };
const char* to_string(RecoveryStep step);
inline constexpr int kRecoverySteps = 3;  ///< Replan, BackOffAvoid, OtherSide

struct RecoveryConfig {
  int max_attempts{3};           ///< consecutive recoveries at one place before the goal fails
  int max_total{12};             ///< recoveries per goal anywhere before it fails (a time bound)
  double lookahead{0.5};         ///< [m] turn toward the first route point at least this far
  double stop_speed{0.02};       ///< [m/s] |v| below this counts as standing (turn may start)
  double rotate_timeout{10.0};   ///< [s] a turn not done by then is abandoned (driving resumes)
  double reset_distance{1.0};    ///< [m] a stall this far from the last one starts a new count
  double backoff_distance{0.5};  ///< [m] reversed along the path just driven (steps 2, 3)
  double backoff_speed{0.10};    ///< [m/s] reversing speed (the laser does not see behind)
  double backoff_timeout{8.0};   ///< [s] a back-off not done by then ends where it is
  double avoid_radius{0.5};      ///< [m] around the stall spot, for the re-plan's cost
  double avoid_penalty{5.0};     ///< [-] length factor of roadmap edges there (step 2)
};

/// The deadlock-recovery state machine (Nav2's recovery behaviours, restricted to what is safe
/// for a disc robot: re-plan, turn in place, and reverse only along the path just driven).
class StallRecovery {
 public:
  /// Throws std::invalid_argument naming the field if `config` is invalid.
  explicit StallRecovery(RecoveryConfig config = {});

  /// A stall at `pose`, time t: true if a recovery starts (phase BackingOff or Replanning,
  /// per step()), false if the attempts are used up (the caller fails the goal).
  bool begin(const Pose2& pose, double t);
  /// The back-off ended (distance reached, the way behind not clear, or nothing known to be
  /// clear): re-plan now.
  void backed_off();
  /// True when a back-off begun at begin() has run longer than backoff_timeout.
  bool backoff_overdue(double t) const {
    return phase_ == RecoveryPhase::BackingOff && t - phase_start_ > config_.backoff_timeout;
  }
  /// The re-planned route arrived: stop, then turn toward it (or Idle if already facing it).
  void route_ready(const RouteProgress& route, const Pose2& pose, double t);
  /// The heading [rad] to turn to while Stopping/Rotating, and the phase after this cycle:
  /// `speed` is the measured forward speed [m/s], `aligned` whether the controller reports
  /// the heading reached. Returns true when the turn ends (done or timed out) this cycle.
  bool advance(const Pose2& pose, double speed, bool aligned, double t);
  /// Forgets everything (new goal, stop).
  void reset();

  RecoveryPhase phase() const { return phase_; }
  /// The step of the recovery in progress (or of the last one).
  RecoveryStep step() const { return step_; }
  bool turning() const {
    return phase_ == RecoveryPhase::Stopping || phase_ == RecoveryPhase::Rotating;
  }
  /// The heading to hold now: the current yaw while Stopping, the route's while Rotating.
  double heading(const Pose2& pose) const {
    return phase_ == RecoveryPhase::Rotating ? heading_ : pose.yaw;
  }
  /// Where the robot stalled (valid after begin()).
  const Pose2& stall_pose() const { return stall_pose_; }
  /// The re-plan's cost factor for roadmap edges near the stall spot: 1 (none) for Replan,
  /// avoid_penalty for BackOffAvoid, infinite (left out) for OtherSide.
  double avoid_penalty() const;
  const RecoveryConfig& config() const { return config_; }
  int attempts() const { return attempts_; }
  int total() const { return total_; }
  int max_attempts() const { return config_.max_attempts; }
  bool timed_out() const { return timed_out_; }

 private:
  RecoveryConfig config_;
  RecoveryPhase phase_{RecoveryPhase::Idle};
  RecoveryStep step_{RecoveryStep::None};
  int attempts_{0};
  int total_{0};
  bool have_stall_{false};
  Pose2 stall_pose_;
  double heading_{0.0};
  double phase_start_{0.0};
  bool timed_out_{false};
};

}  // namespace safenav::server
