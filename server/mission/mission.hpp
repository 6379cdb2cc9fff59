#pragma once
// Headless missions: a mission file (YAML or JSON: goals, waits, parameter changes, timeouts)
// and the offline runner that steps the Navigator and a SimulatedWorld as fast as the CPU
// allows, producing the per-goal report (reached, time, path length, clearance, violations).

#include <array>
#include <cmath>
#include <filesystem>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "controller/pose.hpp"
#include "maps/occupancy_map.hpp"
#include "maps/zone_mask.hpp"
#include "server/params/server_params.hpp"

namespace safenav::recording {
class Recorder;
}
namespace safenav::hardware::sim {
class SimulatedWorld;
}
namespace safenav::maps {
class ClearanceMap;
class RoadmapPlanner;
}  // namespace safenav::maps

namespace safenav::server {

struct MissionStep {
  enum class Kind { Goal, Wait, Params } kind{Kind::Goal};
  Pose2 goal;             ///< Goal (map frame)
  double timeout{120.0};  ///< [s] Goal: fail if not reached within this
  double wait{0.0};       ///< [s] Wait
  nlohmann::json values;  ///< Params: {name: value}
};

struct Mission {
  std::vector<MissionStep> steps;
  std::optional<Pose2> initial_pose;         ///< offline start pose (default: most open point)
  std::optional<std::filesystem::path> map;  ///< offline map (relative to the mission file)
  double timeout{600.0};                     ///< [s] whole mission
};

/// Bounds of a mission file (issue #16: 10^6 goals took 3.5 GB, `wait: 1e308` never ended).
/// Beyond them the file is bad input (std::invalid_argument: safenav-mission exits 2).
inline constexpr std::size_t kMaxMissionFileBytes = 1u << 20;  ///< [bytes]
inline constexpr std::size_t kMaxMissionSteps = 1000;          ///< goals + waits + params steps
inline constexpr double kMaxMissionSeconds = 86400.0;          ///< [s] any timeout or wait: one day
inline constexpr double kMaxMissionCoordinate = 1e5;           ///< [m] |x|, |y| of a pose
inline constexpr double kMaxMissionYaw = 100.0;  ///< [rad] |yaw| (wrapped to (-pi, pi])

/// Parses a mission file; throws std::invalid_argument naming the file, step and field.
Mission load_mission(const std::filesystem::path& file);
/// Parses mission text (YAML or JSON); `where` names the source in messages.
Mission parse_mission(const std::string& text, const std::string& where);

struct GoalReport {
  Pose2 goal;
  std::string result;  ///< reached | failed | timeout | cancelled
  double time_s{0.0};
  double path_length_m{0.0};
  /// [m] The safety figure: offline the TRUE clearance (the simulator's robot disc at its true
  /// pose to the nearest map cell or person); live the perceived one (the only one a client
  /// sees). `clearance_source` says which.
  double min_clearance_m{0.0};
  int violations{0};  ///< cycles (live: frames) with min_clearance_m < z_safe - 1 mm
  std::string clearance_source{"true"};   ///< "true" (offline) | "perceived" (live)
  double perceived_min_clearance_m{0.0};  ///< [m] smallest clearance the controller saw (laser)
  int perceived_violations{0};            ///< cycles with the perceived clearance < z_safe - 1 mm
  double min_map_clearance_m{0.0};        ///< [m] true disc to the map only (offline; NaN live)
  int recoveries{0};  ///< stall recoveries (re-plan + turn in place) while active
  /// [m], [rad] Offline: the Navigator's map pose against the true pose while active, RMS and
  /// max (the localization error, or odometry's without localization). NaN live.
  double pose_error_rms_m{NAN};
  double pose_error_max_m{NAN};
  double heading_error_rms_rad{NAN};
  /// Recoveries after which the robot got past the stall, by step: re-plan, back-off + re-plan
  /// avoiding the spot, back-off + the other side (docs/architecture.md "Stall recovery").
  std::array<int, 3> recoveries_helped{};
  /// [m] Offline: the simulator's TRUE position's distance from the goal when the goal ended
  /// (the Navigator judges arrival on its own estimate, which drifts on the real base).
  double true_goal_error_m{NAN};
  std::string message;
};

/// One control cycle of an offline run (recorded only with OfflineOptions::record_trace).
struct TraceSample {
  double t{0.0};                      ///< [s] simulated time
  Pose2 pose;                         ///< true pose (map frame)
  double map_clearance_m{0.0};        ///< [m] true distance from the robot's disc to the map
  double true_clearance_m{0.0};       ///< [m] true distance from the disc to the map or a person
  int goal{-1};                       ///< index into MissionReport::goals being driven to, else -1
  Twist2 command;                     ///< what the Navigator commanded this cycle
  int route_index{0};                 ///< target waypoint of the current route
  bool avoiding{false};               ///< controller in steering mode z2 (Avoid)
  int active_rows{0};                 ///< barrier rows active at the QP optimum
  double perceived_clearance_m{0.0};  ///< [m] smallest clearance the controller saw (laser)
  bool recovering{false};             ///< a stall recovery (re-plan, stop, turn) is under way
};

/// What an offline run drove, for figures: every cycle's pose and each goal's planned route.
struct OfflineTrace {
  std::vector<TraceSample> samples;
  std::vector<std::vector<Pose2>> routes;  ///< every route the planner returned, in order
  std::vector<double> route_times;         ///< [s] when each route arrived
};

/// How a mission run ended (the first reason it stopped).
enum class MissionEnd {
  Completed,       ///< every step done (ok also needs every goal reached without violation)
  GoalFailed,      ///< a goal failed, timed out, was cancelled or had clearance violations
  Refused,         ///< the server (or the parameter table offline) refused a command
  EmergencyStop,   ///< the emergency stop was engaged during the mission
  ConnectionLost,  ///< live: the connection to the server failed or was lost
  Timeout,         ///< the whole mission's timeout (or the roadmap wait) ran out
};
const char* to_string(MissionEnd end);
/// The process exit code: 0 Completed, 3 ConnectionLost, 1 otherwise (2 is bad input).
int exit_code(MissionEnd end);

struct MissionReport {
  bool ok{false};
  MissionEnd end{MissionEnd::Completed};
  std::vector<GoalReport> goals;
  double sim_time_s{0.0};
  double wall_time_s{0.0};
  double cpu_time_s{0.0};  ///< offline: CPU time of the run's thread [s] (load-independent)
  std::string collision;   ///< empty if none
  std::string message;
  std::vector<std::string> events;  ///< offline: the Navigator's events, "t=12.3 s warn: ..."
  std::string localization{"off"};  ///< offline: "on" (laser localization in the loop) | "off"
  OfflineTrace trace;               ///< empty unless OfflineOptions::record_trace
};

nlohmann::json to_json(const MissionReport& report);

struct OfflineOptions {
  ServerParams params;
  double period{0.025};  ///< [s] control period
  unsigned seed{1};
  std::string laser_model{"UTM-30LX"};
  Pose2 laser_mount{.x = 0.25, .y = 0.0, .yaw = 0.0};
  bool record_trace{false};  ///< fill MissionReport::trace (allocates per cycle)
  /// The simulated base and laser: false = the real base's worst realistic delay, lag,
  /// odometry errors and laser timing (hardware::sim::SimulationConfig's defaults, the ones
  /// every safety figure is stated for); true = SimulationConfig::ideal() (no delay, exact
  /// odometry, instantaneous scans), for comparisons.
  bool ideal_sim{false};
  /// The real base's delay, lag and laser timing, but odometry that is the true pose (what a
  /// working localization would give the Navigator): separates drift from the rest when
  /// measuring arrival. Ignored with ideal_sim.
  bool exact_odometry{false};
  /// MCAP recording of the run (every cycle's frame, the map, events, goals and parameter
  /// steps), time stamped `record_epoch_ns` + simulated time. Null = none.
  recording::Recorder* recorder{nullptr};
  std::uint64_t record_epoch_ns{0};
  /// Many runs on one map (the arrival benchmark): the clearance field of `map` and a roadmap
  /// built over it for `params` and `seed` (planner_config), shared instead of built per run.
  /// Null: built here. A params step that changes the route clearance still builds a new one.
  std::shared_ptr<const maps::ClearanceMap> clearance;
  std::shared_ptr<const maps::RoadmapPlanner> planner;
  /// [m] NavigatorConfig::carrot_lookahead; NaN: the Navigator's default.
  double carrot_lookahead{NAN};
  /// Keepout / speed zones (docs/maps.md "Zones"): routes are planned on the map with the
  /// keepout cells made obstacles and the Navigator caps the speed in speed zones. Null: none.
  std::shared_ptr<const maps::ZoneSet> zones;
  /// Laser localization in the loop (the filter run synchronously each cycle, seeded with
  /// `seed`): the Navigator drives on its map<-odom, and the mission's initial_pose (or the
  /// most open point) is its initial estimate with the default spread. false: odometry from
  /// the true start (drifting on the realistic base).
  bool localization{false};
  /// Without localization: the Navigator's initial map pose is the true start composed with
  /// this (map<-odom wrong by it). Identity: the true start. Tests drive on a wrong pose with it.
  Pose2 initial_pose_error{};
  /// Called after every cycle with the simulated time [s] and the world (tests: a kidnap).
  std::function<void(double, hardware::sim::SimulatedWorld&)> on_cycle;
};

/// Runs the mission on `map` in simulated time.
MissionReport run_offline(const Mission& mission, const maps::OccupancyMap& map,
                          const OfflineOptions& options);

}  // namespace safenav::server
