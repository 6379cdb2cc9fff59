#pragma once
// The control loop's published view of itself: one fixed-capacity TelemetryFrame per cycle
// (no heap, so the control thread can fill it without allocating), serialised to the API v1
// "state" message by the lws thread.

#include <array>
#include <cmath>
#include <cstdint>
#include <nlohmann/json.hpp>

#include "controller/pose.hpp"

namespace safenav::server {

inline constexpr int kMaxTelemetryObstacles = 32;
inline constexpr int kMaxTelemetryBeams = 1441;
inline constexpr int kMaxTelemetryRoute = 256;
inline constexpr int kMaxTextLength = 160;
inline constexpr int kMaxTelemetryTracks = 16;

enum class NavState : std::uint8_t {
  Idle,
  Planning,
  Driving,
  Paused,
  Reached,
  Failed,
  EStop,
  Teleop,  ///< an operator drives by hand (a goal, if any, is paused meanwhile)
};
const char* to_string(NavState state);

/// A fixed-capacity, NUL-terminated string for frames and events.
struct FixedText {
  std::array<char, kMaxTextLength> text{};
  void assign(const char* s);
  const char* c_str() const { return text.data(); }
  bool empty() const { return text[0] == '\0'; }
};

struct ObstacleRow {
  double x{0.0};       ///< [m] map frame
  double y{0.0};       ///< [m] map frame
  double radius{0.0};  ///< [m]
  double vx{0.0};      ///< [m/s] velocity the QP used (tracked, after the policy), map axes
  double vy{0.0};      ///< [m/s]
};

/// A confirmed person track of the obstacle tracker (Foxglove and recordings; not in v1 state).
struct PersonTrack {
  std::uint32_t id{0};  ///< the tracker's id, stable while the track lives
  double x{0.0};        ///< [m] map frame
  double y{0.0};        ///< [m]
  double vx{0.0};       ///< [m/s] filtered velocity, map axes
  double vy{0.0};       ///< [m/s]
};

/// Where the robot believes it is (issue #17; "off" = odometry from the initial pose only).
struct LocalizationTelemetry {
  const char* state{"off"};  ///< static string: off | converging | ok | lost
  bool degraded{false};      ///< trusted, last update below par: driving slowly
  double confidence{0.0};    ///< [-] 0..1
  double cov_xx{0.0};        ///< [m^2] pose covariance in the map frame
  double cov_xy{0.0};        ///< [m^2]
  double cov_yy{0.0};        ///< [m^2]
  double cov_yaw{0.0};       ///< [rad^2]
  Pose2 map_to_odom;         ///< REP-105 map -> odom
  int particles{0};
  FixedText reason;  ///< why not trusted ("" when ok)
};

struct TelemetryFrame {
  std::uint64_t seq{0};
  double t{0.0};  ///< [s] since server start
  Pose2 pose;     ///< base_link in map
  Twist2 velocity;
  Twist2 command;
  NavState nav{NavState::Idle};
  bool mode_z2{false};                 ///< steering objective: false = z1 (go), true = z2 (avoid)
  const char* qp_status{"none"};       ///< static string from to_string(QpStatus)
  const char* control_status{"none"};  ///< static string from the controller status
  double qp_solve_us{0.0};             ///< [us]
  double V1{0.0};
  double V2{0.0};  ///< steering CLF of the active mode (Foxglove and recordings; not in v1 state)
  double min_clearance{0.0};  ///< [m] +inf when no obstacle row
  /// [s] actuation delay fitted on line from commanded vs reported velocity; NaN until the
  /// commands have changed enough to measure it
  double measured_delay{NAN};
  double z_safe{0.0};        ///< [m]
  double robot_radius{0.0};  ///< [m]
  int obstacle_count{0};
  std::array<ObstacleRow, kMaxTelemetryObstacles> obstacles{};
  int track_count{0};  ///< confirmed tracks (the first kMaxTelemetryTracks)
  std::array<PersonTrack, kMaxTelemetryTracks> tracks{};
  std::uint64_t scan_seq{0};  ///< 0 = no scan yet
  double scan_angle_min{0.0};
  double scan_angle_increment{0.0};
  double scan_range_max{0.0};
  Pose2 laser_pose;  ///< laser in map at the scan
  int beam_count{0};
  std::array<float, kMaxTelemetryBeams> ranges{};
  bool has_goal{false};
  Pose2 goal;
  int route_count{0};
  std::array<Pose2, kMaxTelemetryRoute> route{};
  int mission_index{0};
  int mission_count{0};
  bool estop{false};
  FixedText estop_reason;
  FixedText fault;  ///< device fault that paused navigation until an operator resumes ("" none)
  double loop_period_ms{0.0};  ///< configured period [ms]
  std::uint64_t overruns{0};
  double last_cycle_ms{0.0};  ///< [ms] duration of the last step
  // Progress of the active goal (sent as "progress" while has_goal; issue 19 item 5).
  double remaining{0.0};     ///< [m] still to drive along the route (straight line if none yet)
  double goal_elapsed{0.0};  ///< [s] since the goal started
  int recoveries{0};         ///< stall recoveries of this goal so far
  int route_index{0};        ///< target point of the followed route (0 = first)
  int route_targets{0};      ///< points of the followed route (legs split, 0 = no route yet)
  const char* recovery_phase{"idle"};  ///< static string from to_string(RecoveryPhase)
  LocalizationTelemetry localization;  ///< filled by the control loop's LocalizationLink
  /// Escalation step of the current (or last) recovery: "none", "replan", "back_off_avoid",
  /// "other_side" (static string from to_string(RecoveryStep)).
  const char* recovery_step{"none"};
  bool has_target{false};        ///< driving a route: `target` is what the controller steers to
  Pose2 target;                  ///< the controller's target (map frame): a waypoint or the carrot
  bool target_is_carrot{false};  ///< the target is the look-ahead point on the route
  // Teleop (sent as "teleop" while active; issue 19 item 1). The command sent is `command`.
  bool teleop{false};
  Twist2 teleop_request;             ///< what the operator asked for
  const char* teleop_limit{"none"};  ///< static string from to_string(FilterLimit)
  bool teleop_has_obstacle{false};   ///< the limit came from one obstacle, at teleop_obstacle
  double teleop_obstacle_x{0.0};     ///< [m] map frame
  double teleop_obstacle_y{0.0};     ///< [m] map frame
  double teleop_expires_in{0.0};     ///< [s] until the robot stops unless a command renews it
};

/// The "state" message; the scan is included only when `with_scan`.
nlohmann::json state_message(const TelemetryFrame& frame, bool with_scan);

}  // namespace safenav::server
