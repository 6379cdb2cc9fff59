#pragma once
// A small closed-loop simulator for the controller's tests, Fig. 2, the Monte-Carlo runs and
// the benchmark: circular (optionally moving) obstacles, a ray-cast laser, the
// acceleration-limited unicycle, and an episode runner that checks the true clearance.

#include <cstdint>
#include <limits>
#include <vector>

#include "controller/controller.hpp"
#include "controller/unicycle_model.hpp"

namespace safenav::controller::sim {

/// A disc in the world frame moving at constant velocity.
struct Circle {
  double x{0.0}, y{0.0};    ///< [m]
  double radius{0.3};       ///< [m]
  double vx{0.0}, vy{0.0};  ///< [m/s]
  bool person{false};       ///< clearance judged against z_safe_person
  /// [m] invisible and intangible until the robot's gap to it first drops below this (an
  /// occluded pillar or person stepping out); +inf: always there
  double appear_within{std::numeric_limits<double>::infinity()};
};

/// A wall: the points within kWallHalfThickness of the segment between two points (a capsule;
/// a zero-thickness wall seen edge-on would be invisible to the laser).
struct Segment {
  double x0{0.0}, y0{0.0}, x1{0.0}, y1{0.0};  ///< [m]
};
inline constexpr double kWallHalfThickness = 0.05;  ///< [m]

/// How the simulated loop departs from the ideal one (the real base and laser).
struct LoopConditions {
  int delay_periods{0};          ///< each command reaches the base this many periods late
  double velocity_lag{0.0};      ///< [s] first-order lag after the base's rate limiter
  double speed_error{0.0};       ///< measured speed and yaw rate = true x (1 + this)
  int scan_age_periods{0};       ///< each scan shows the world this many periods ago
  bool inform_controller{true};  ///< pass the delay and scan age in ControlInput
  /// A new scan every this many control periods (1: every period, the UTM-30LX at 40 Hz; 4:
  /// 100 ms, the URG-04LX); in between the controller gets the last one, older each period.
  int scan_period_periods{1};
  /// [s] with inform_controller = false and this >= 0: the delay the controller is told
  /// instead of the true one (a configured delay that is wrong); < 0: it is told nothing.
  double assumed_delay{-1.0};
};

/// A planar laser like the Hokuyo UTM-30LX, at the base_link origin.
struct LaserSpec {
  int beams{1081};
  double angle_min{-2.35619449};          ///< [rad] -135 deg
  double angle_increment{0.00436332313};  ///< [rad] 0.25 deg
  double range_min{0.023};                ///< [m]
  double range_max{30.0};                 ///< [m]
};

/// The Hokuyo URG-04LX (PP: ARES 1024, AMIN 44, AMAX 725, AFRT 384, DMAX 5.6 m, 600 rpm):
/// 682 beams over 240 deg; the caller scans it every 100 ms (LoopConditions).
inline LaserSpec urg_04lx() { return {682, -340 * 0.00613592315, 0.00613592315, 0.02, 5.6}; }

/// Ranges [m] seen from `pose` (+infinity for no return). `ranges` is resized to spec.beams.
void simulate_scan(const Pose2& pose, const std::vector<Circle>& circles, const LaserSpec& spec,
                   std::vector<float>& ranges);

/// Same, with walls as well (circles given are all visible).
void simulate_scan(const Pose2& pose, const std::vector<Circle>& circles,
                   const std::vector<Segment>& walls, const LaserSpec& spec,
                   std::vector<float>& ranges);

/// Smallest surface-to-surface gap [m] between the robot disc and any circle (+inf if none).
double true_clearance(const Pose2& pose, double robot_radius, const std::vector<Circle>& circles);

/// Smallest gap [m] to the walls (+inf if none).
double wall_clearance(const Pose2& pose, double robot_radius, const std::vector<Segment>& walls);

struct Episode {
  Pose2 start;
  Pose2 goal;
  std::vector<Circle> circles;
  ControllerParams params;
  double time_limit{60.0};             ///< [s]
  bool give_obstacle_velocity{false};  ///< tag scan points with the true circle velocity
                                       ///< (overrides params.track_obstacles' estimates)
  bool record_path{false};
  std::vector<Segment> walls;
  LoopConditions loop;
  double z_safe_change_time{-1.0};  ///< [s] if >= 0, z_safe becomes z_safe_changed then
  double z_safe_changed{0.0};       ///< [m]
  bool baseline{false};  ///< drive with the baseline law (baseline.hpp) instead of Controller
  LaserSpec laser{};     ///< the simulated laser (default: UTM-30LX)
  /// [m/s] the people assumption (docs/controller.md §7, assumption 7): people walk at no more
  /// than this, and are in the laser's view from the gap person_sight_distance() on
  double person_speed_bound{1.0};
};

/// [m] gap to a person from which the people assumption needs it in view: what the robot needs
/// to stop from full speed (braking distance, travel over the worst delay, lag and scan age),
/// the person's travel over that stopping time plus the tracker's settling time, and
/// z_safe_person + safety_margin.
double person_sight_distance(const ControllerParams& p, double person_speed_bound,
                             double max_scan_age = -1.0);

struct EpisodeResult {
  bool reached{false};
  double time{0.0};                  ///< [s] until GoalReached, or the time limit
  double min_clearance{0.0};         ///< [m] smallest true gap over the run (checked 5x per period)
  double min_clearance_moving{0.0};  ///< [m] the same, only while the robot moves (|v| > 1 mm/s)
  /// min_clearance < z_safe - 1 mm (the smaller z_safe if it changed); walls and circles that
  /// are not people
  bool violated{false};
  double min_clearance_person{0.0};  ///< [m] smallest gap to a person, robot closing it itself
  bool violated_person{false};       ///< that gap < z_safe_person - 1 mm
  /// [m] the same, only while the robot closes it faster than kStoppedSpeed
  double min_clearance_person_moving{0.0};
  bool violated_person_moving{false};  ///< that gap < z_safe_person - 1 mm
  /// Every person walked at <= Episode::person_speed_bound and was in the laser's view (field
  /// of view, track_range) whenever its gap was below person_sight_distance()
  bool person_assumption_held{true};
  bool person_contact{false};  ///< some person's gap reached 0 (a collision)
  /// at the first contact the robot moved toward it faster than kStoppedSpeed
  bool person_contact_closing{false};
  double person_violation_speed{0.0};  ///< [m/s] robot speed at the first person violation
  double person_violation_time{-1.0};  ///< [s] its time
  /// [m] smallest gap to anything while the robot's own motion closes it (v toward it)
  double min_clearance_approaching{0.0};
  double z_reference{0.0};  ///< [m] the z_safe `violated` is judged against
  int refused_steps{0};     ///< DelayExceeded / ScanTooOld
  int stuck_steps{0};
  double mean_speed{0.0};  ///< [m/s] path length / time
  int infeasible_steps{0};
  int failed_steps{0};  ///< SolverFailed or InvalidInput
  int avoid_steps{0};
  double max_solve_us{0.0};
  std::vector<Pose2> path;  ///< if record_path
};

/// Runs one closed-loop episode: scan -> extract_obstacles -> Controller::step -> base.
EpisodeResult run_episode(const Episode& episode);

/// A random episode: start/goal in a square arena of side `arena` [m], 1-20 circles kept clear
/// of start and goal, z_safe uniform in [0.1, 0.5] m.
Episode random_episode(std::uint64_t seed, double arena = 10.0);

/// Kinds of the extended Monte-Carlo (scenario_episode).
enum class Scenario : int {
  Clutter = 0,  ///< random_episode
  Walls,        ///< a walled room with a few pillars
  Corridor,     ///< a corridor 0.1-0.5 m wider than 2 (R + z_safe), goal at the far end
  Doorway,      ///< a wall with a door 0.1-0.4 m wider than 2 (R + z_safe)
  Appearing,    ///< pillars appearing ahead of the robot, beyond its stopping distance
  People,       ///< 1-4 people (r = 0.25 m) walking at 0.3-2 m/s across the route
  ZSafeChange,  ///< z_safe raised (by up to 0.4 m) while driving
  kCount
};
const char* to_string(Scenario s);

/// One episode of the given kind from `seed` (reproducible); people walk at 0.3 m/s to
/// `max_person_speed`.
Episode scenario_episode(Scenario kind, std::uint64_t seed, double max_person_speed = 2.0);

/// Loop conditions drawn uniformly within the stated bounds (docs/controller.md §7):
/// delay 0..max_delay_periods, lag 0..max_lag, speed error +-max_speed_error, scan age
/// 0..max_age_periods.
LoopConditions random_conditions(std::uint64_t seed, int max_delay_periods, double max_lag,
                                 double max_speed_error, int max_age_periods);

/// Tolerance on clearance violations used everywhere [m].
inline constexpr double kClearanceTolerance = 1e-3;
/// [m/s] a robot closing on a person slower than this counts as stopped (passive safety): the
/// base's velocity loop settles to rest asymptotically, and a person walking into a robot
/// that turns in place or has just stopped leaves it creeping at a few mm/s.
inline constexpr double kStoppedSpeed = 0.02;

}  // namespace safenav::controller::sim
