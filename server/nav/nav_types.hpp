#pragma once
// Plain data the Navigator exchanges with its callers: commands in, plan requests out, plan
// outcomes in, events and per-goal records out. Fixed capacity throughout, so hand-off through
// the mailboxes never allocates on the control thread.

#include <array>
#include <cstdint>

#include "controller/pose.hpp"
#include "server/protocol/protocol.hpp"
#include "server/protocol/telemetry.hpp"

namespace safenav::server {

enum class NavOp : std::uint8_t {
  Goal,
  Mission,
  Cancel,
  Pause,
  Resume,
  Estop,
  Release,
  SetInitialPose,
  MapChanged,  ///< the planner has a new map or roadmap: routes must be re-planned
  Teleop,      ///< drive by hand: `twist` through the safety filter for kTeleopValidity
};

/// [s] A teleop command drives the robot this long unless renewed; then the robot stops.
inline constexpr double kTeleopValidity = 0.5;

/// One command for the control thread.
struct NavCommand {
  NavOp op{NavOp::Cancel};
  Pose2 pose;  ///< Goal, SetInitialPose (map frame)
  int goal_count{0};
  std::array<Pose2, protocol::kMaxMissionGoals> goals{};  ///< Mission
  FixedText reason;                                       ///< Estop
  Twist2 twist;  ///< Teleop: the operator's command (base_link) [m/s, rad/s]
};

/// A route query the Navigator wants answered (by the planner worker, or synchronously).
struct PlanRequest {
  std::uint64_t id{0};
  Pose2 start;
  Pose2 goal;
  /// A stall spot the route should keep away from (maps::AvoidZone): roadmap edges within
  /// avoid_radius [m] of (avoid_x, avoid_y) cost avoid_penalty times their length (infinite:
  /// left out). avoid_radius 0: none (every request but a recovery's escalation steps).
  double avoid_x{0.0}, avoid_y{0.0};
  double avoid_radius{0.0};
  double avoid_penalty{1.0};
};

enum class PlanOutcomeStatus : std::uint8_t { Ok, Failed, Cancelled };

/// A route (or why there is none) for PlanRequest `id`.
struct PlanOutcome {
  std::uint64_t id{0};
  PlanOutcomeStatus status{PlanOutcomeStatus::Failed};
  FixedText message;  ///< for the operator, e.g. "start is inside an obstacle"
  double plan_time_s{0.0};
  int count{0};
  std::array<Pose2, kMaxTelemetryRoute> waypoints{};  ///< last = goal pose
};

enum class EventLevel : std::uint8_t { Info, Warn, Error };
const char* to_string(EventLevel level);

/// Something the operator must see (goal reached, stop because the laser is silent, ...).
struct NavEvent {
  EventLevel level{EventLevel::Info};
  double t{0.0};  ///< [s]
  FixedText message;
};

enum class GoalResult : std::uint8_t { Pending, Active, Reached, Failed, Cancelled };
const char* to_string(GoalResult result);

/// What happened to one goal of the current mission (the mission report's rows).
struct GoalRecord {
  Pose2 goal;
  GoalResult result{GoalResult::Pending};
  double t_start{0.0};          ///< [s] when it became active
  double t_end{0.0};            ///< [s] when it was reached / failed
  double path_length{0.0};      ///< [m] travelled while active
  double min_clearance{1e300};  ///< [m] smallest clearance the controller saw while active
  int violations{0};            ///< control cycles with clearance < z_safe - 1 mm (perceived)
  int recoveries{0};            ///< stall recoveries started while active
  /// Recoveries after which the robot got past the stall spot, by step (RecoveryStep - 1:
  /// re-plan, back-off + re-plan avoiding the spot, back-off + the other side).
  std::array<int, 3> helped{};
  FixedText message;  ///< why it failed
};

}  // namespace safenav::server
