#pragma once
// The robot's navigation state machine: goals and missions, routes from the planner, the
// route follower + CLF-CBF-QP controller, the emergency stop, and every reason to stop (stale
// laser, lost base link, QP failure, non-finite values). A plain class stepped with explicit
// time and no threads inside: the control loop steps it against the steady clock, the offline
// mission runner and the tests against simulated time. step() does not allocate.

#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <span>

#include "controller/pose.hpp"
#include "hardware/mobile_base.hpp"
#include "hardware/range_scanner.hpp"
#include "maps/zone_mask.hpp"
#include "server/nav/localization_guard.hpp"
#include "server/nav/nav_types.hpp"
#include "server/nav/route_progress.hpp"
#include "server/params/server_params.hpp"
#include "server/protocol/telemetry.hpp"

namespace safenav::server {

struct NavigatorConfig {
  Pose2 laser_mount{.x = 0.25, .y = 0.0, .yaw = 0.0};  ///< laser frame in base_link
  double stale_scan_periods{2.0};  ///< scans older than this many laser periods stop the robot
  double base_state_timeout{0.3};  ///< [s] base state older than this stops the robot
  /// [s] A device fault (stale laser, lost base link) lasting this long pauses the goal until an
  /// operator resumes; shorter gaps (a loaded host's scheduling jitter) only hold the robot.
  double fault_latch_after{0.5};
  /// Stall recovery (re-plan from here, turn in place toward the route, resume); its
  /// max_attempts consecutive recoveries at one place, then the goal fails.
  RecoveryConfig recovery{};
  /// [m] If > 0, the controller's target is the point this far along the route ahead of the
  /// robot (a carrot on the route, not stopping at corners sharper than 0.6 rad), and the final
  /// pose once less than this is left. 0 (default): the next waypoint, as before issue #15.
  /// Off by default because it measured worse with today's controller: 20 of 33 arrival pairs
  /// reached at 1.2 m against 27 of 33 without (tuning seeds; docs/benchmarks.md "Arrival").
  double carrot_lookahead{0.0};
};

/// What the controller and route follower did in the last step (for traces and diagnosis).
struct NavDiagnostics {
  int route_index{0};                    ///< target waypoint of the route being followed
  bool avoiding{false};                  ///< steering mode z2 (Avoid) in the last step
  int active_rows{0};                    ///< barrier rows active at the last QP optimum
  double perceived_clearance{INFINITY};  ///< [m] smallest clearance the controller saw (laser)
  RecoveryPhase recovery{RecoveryPhase::Idle};  ///< stall recovery in progress, if any
  int recoveries{0};                            ///< recoveries of the current goal so far
  double recovery_heading{0.0};  ///< [rad] map-frame heading the recovery turns to (Rotating)
  RecoveryStep recovery_step{RecoveryStep::None};  ///< escalation step of the recovery
  bool has_carrot{false};  ///< the controller's target was a look-ahead point
  Pose2 target;            ///< the controller's target in the last step (map frame)
};

class Navigator {
 public:
  Navigator(const ServerParams& params, NavigatorConfig config);
  ~Navigator();
  Navigator(const Navigator&) = delete;
  Navigator& operator=(const Navigator&) = delete;

  /// Applies one command at time t [s].
  void handle(const NavCommand& cmd, double t);
  /// Swaps in a new parameter snapshot (validated by the caller).
  void set_params(const ServerParams& params);

  /// One control cycle at time t [s]: returns the velocity to command. `scan` is the newest
  /// scan (nullptr if none yet); both inputs are on the same clock as t. Fills *frame.
  Twist2 step(double t, const hardware::BaseState& base, const hardware::LaserScan* scan,
              TelemetryFrame* frame);

  /// The keepout and speed zones to honour (nullptr or empty: none). Not owned: the caller keeps
  /// them alive and unchanged until the next call (the control loop calls this every cycle).
  void set_zones(const maps::ZoneSet* zones) { zones_ = zones; }
  /// [m/s] The speed zones' limit in the last driving step (+inf: none).
  double zone_speed_limit() const { return zone_speed_limit_; }

  /// A route query to run, if one is wanted (taken once).
  bool take_plan_request(PlanRequest* out);
  /// The answer to a plan request; outcomes for superseded requests are ignored.
  void on_plan_outcome(const PlanOutcome& outcome, double t);

  /// Localization's verdict, each cycle before step() (never called: odometry only). The map
  /// pose becomes map_to_odom * odometry; a pose not trusted pauses navigation until it is
  /// again (then re-plans from it); degraded caps the speed. Barriers never use it.
  void set_localization(const LocalizationVerdict& verdict, double t);

  /// The oldest undelivered event (a bounded ring: the oldest are dropped on overflow).
  bool take_event(NavEvent* out);

  NavState state() const { return state_; }
  /// True while a teleop command drives the robot (until kTeleopValidity after the last one).
  bool teleop_active() const { return teleop_until_ > -1e300; }
  bool estop_engaged() const { return estop_; }
  /// The pose estimate in the map frame (odometry composed with the initial pose).
  Pose2 pose() const { return pose_; }
  /// The last step's controller and route state.
  NavDiagnostics diagnostics() const;
  /// Records of the current (or last) mission, one per goal.
  std::span<const GoalRecord> goal_records() const;
  int mission_index() const { return mission_index_; }
  /// True when no goal is pending or active (mission finished, failed or cancelled).
  bool mission_done() const;

 private:
  struct Impl;
  void emit(EventLevel level, double t, const char* fmt, ...);
  /// [s] the actuation delay the controller is told: the configured one, or the measured one
  /// when that is larger.
  double actuation_delay() const;
  void start_goal(int index, double t);
  void finish_goal(GoalResult result, double t, const char* why);
  void request_plan(double t);
  void halt(NavState state);
  /// One cycle of a recovery's back-off: the reversing command, or zero and a re-plan once it
  /// ends.
  Twist2 back_off(double t, const hardware::BaseState& base);
  /// A device fault while navigating: pause until the operator resumes (see the .cpp).
  void latch_fault(double t, const char* what);
  /// The speed zones' limit for this step [m/s] (+inf: none): see the .cpp.
  double speed_zone_limit(const Twist2& velocity, double t);
  /// Takes a teleop command: pauses a goal being driven, (re)starts the validity window.
  void start_teleop(const Twist2& twist, double t);
  /// Ends teleop (expired, or another command took over); `why` is the event, nullptr: none.
  void end_teleop(double t, const char* why);
  /// One teleop cycle: the operator's command through the controller's safety filter.
  Twist2 teleop_step(const hardware::BaseState& base, bool inputs_ok, double t);

  std::unique_ptr<Impl> impl_;  // controller and route follower (allocated once, here)
  ServerParams params_;
  NavigatorConfig config_;
  NavState state_{NavState::Idle};
  bool estop_{false};
  FixedText estop_reason_;
  Pose2 pose_;
  Pose2 map_from_odom_;  ///< map_T_odom: pose_ = map_from_odom_ * odom
  bool initial_pose_pending_{false};
  Pose2 initial_pose_;
  Twist2 last_command_;
  Pose2 last_pose_;
  bool have_last_pose_{false};

  std::array<GoalRecord, protocol::kMaxMissionGoals> goals_{};
  int goal_count_{0};
  int mission_index_{0};
  int recoveries_{0};  ///< recoveries started for the current goal (for the report)

  const maps::ZoneSet* zones_{nullptr};
  double zone_speed_limit_{INFINITY};  ///< last known limit (kept over unknown mask cells)

  std::uint64_t next_plan_id_{1};
  std::uint64_t awaited_plan_{0};
  bool plan_wanted_{false};
  PlanRequest plan_request_;
  int route_count_{0};
  std::array<Pose2, kMaxTelemetryRoute> route_{};

  std::array<NavEvent, 32> events_{};
  std::size_t event_head_{0};
  std::size_t event_count_{0};

  std::uint64_t last_scan_seq_{0};
  bool stale_reported_{false};
  bool base_lost_reported_{false};
  // Teleop: the operator's command and until when it is valid (-inf: not driving by hand).
  double teleop_until_{-1e308};
  Twist2 teleop_request_;
  const char* teleop_limit_{"none"};  ///< what the filter changed the last command for
  bool teleop_has_obstacle_{false};
  Pose2 teleop_obstacle_;     ///< map frame
  FixedText fault_;           ///< device fault that paused navigation; cleared by the next command
  double fault_since_{-1.0};  ///< [s] start of the current device fault (< 0: none)

  LocalizationVerdict localization_;  ///< the last set_localization() (Off: never called)
  bool localization_paused_{false};   ///< navigation paused because the pose is not trusted
};

}  // namespace safenav::server
