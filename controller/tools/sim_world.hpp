#pragma once
// A small closed-loop simulator for the controller's tests, Fig. 2, the Monte-Carlo runs and
// the benchmark: circular (optionally moving) obstacles, a ray-cast laser, the
// acceleration-limited unicycle, and an episode runner that checks the true clearance.

#include <cstdint>
#include <vector>

#include "controller/controller.hpp"
#include "controller/unicycle_model.hpp"

namespace safenav::controller::sim {

/// A disc in the world frame moving at constant velocity.
struct Circle {
  double x{0.0}, y{0.0};    ///< [m]
  double radius{0.3};       ///< [m]
  double vx{0.0}, vy{0.0};  ///< [m/s]
};

/// A planar laser like the Hokuyo UTM-30LX, at the base_link origin.
struct LaserSpec {
  int beams{1081};
  double angle_min{-2.35619449};          ///< [rad] -135 deg
  double angle_increment{0.00436332313};  ///< [rad] 0.25 deg
  double range_min{0.023};                ///< [m]
  double range_max{30.0};                 ///< [m]
};

/// Ranges [m] seen from `pose` (+infinity for no return). `ranges` is resized to spec.beams.
void simulate_scan(const Pose2& pose, const std::vector<Circle>& circles, const LaserSpec& spec,
                   std::vector<float>& ranges);

/// Smallest surface-to-surface gap [m] between the robot disc and any circle (+inf if none).
double true_clearance(const Pose2& pose, double robot_radius, const std::vector<Circle>& circles);

struct Episode {
  Pose2 start;
  Pose2 goal;
  std::vector<Circle> circles;
  ControllerParams params;
  double time_limit{60.0};             ///< [s]
  bool give_obstacle_velocity{false};  ///< tag scan points with the true circle velocity
                                       ///< (overrides params.track_obstacles' estimates)
  bool record_path{false};
};

struct EpisodeResult {
  bool reached{false};
  double time{0.0};                  ///< [s] until GoalReached, or the time limit
  double min_clearance{0.0};         ///< [m] smallest true gap over the run (checked 5x per period)
  double min_clearance_moving{0.0};  ///< [m] the same, only while the robot moves (|v| > 1 mm/s)
  bool violated{false};              ///< min_clearance < z_safe - 1 mm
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

/// Tolerance on clearance violations used everywhere [m].
inline constexpr double kClearanceTolerance = 1e-3;

}  // namespace safenav::controller::sim
