#pragma once
// Configuration of the simulated Segway RMP 200 + planar laser world (docs/hardware.md
// § "Simulator"). Every field is SI; validate() throws std::invalid_argument naming the field.

#include <cstdint>
#include <vector>

#include "controller/pose.hpp"
#include "controller/unicycle_model.hpp"
#include "maps/laser_simulator.hpp"

namespace safenav::hardware::sim {

/// RMP 200 hardware top speed: 1176 counts / 332 counts per (m/s) ≈ 3.54 m/s (devices.md §1.8).
inline constexpr double kRmp200MaxSpeed = 3.54;  // [m/s]
/// The RMP's own command timeout: commands are held ~0.4 s, then speed ramps to zero (§1.7).
inline constexpr double kRmp200CommandTimeout = 0.4;  // [s]

/// A planar point in the map frame.
struct Point2 {
  double x{0.0};  ///< [m]
  double y{0.0};  ///< [m]
};

/// A person modelled as a moving circle that the laser sees and the robot can hit.
struct PersonConfig {
  enum class Motion : std::uint8_t {
    Waypoints,  ///< walks at `speed` towards each waypoint in turn, cycling (A,B = back and forth)
    Bounce,     ///< moves at `velocity`, reflecting off blocking cells and the map edge
    Still,      ///< stands at `start`
  };
  Motion motion{Motion::Waypoints};
  double radius{0.25};            ///< [m] body radius
  Point2 start;                   ///< [m] initial position (map frame)
  double speed{1.0};              ///< [m/s] walking speed (Waypoints)
  std::vector<Point2> waypoints;  ///< visited after `start`, then cycled (Waypoints)
  Point2 velocity;                ///< [m/s] initial velocity (Bounce)
};

/// How the base answers a velocity command: the host→wheel transport delay, then a first-order
/// velocity lag, then the acceleration limits (docs/hardware.md § Simulator, parameter table).
/// Defaults are the worst realistic values for an RMP 200 over USB in tractor mode.
struct BaseResponse {
  /// [s] from set_command() to the command reaching the base's velocity loop: USB transfer and
  /// the FTDI latency timer, waiting for the next 100 Hz servo frame, the motor drives. Commands
  /// wait in a FIFO and apply this much later; the 0.4 s command timeout counts from arrival.
  double command_delay{0.05};
  /// [s] time constant of each axis' velocity loop (dv/dt = (target - v) / τ, clipped by the
  /// acceleration limits); 0 = the velocity slews at the acceleration limit only.
  double velocity_time_constant{0.15};
};

/// Wheel odometry as the base reports it, drifting from the true pose the laser sees. Seeded
/// from SimulationConfig::seed, deterministic. All zero (ideal()) = odometry is the true pose.
struct OdometryNoise {
  double linear_stddev{0.0};   ///< [-] relative error of each travelled distance increment
  double angular_stddev{0.0};  ///< [-] relative error of each heading increment
  /// [-] reported / true travel of each wheel, minus 1 (tyre radius, pressure, load). Their mean
  /// scales distance and yaw; their difference curves a straight path: Δyaw = (e_r − e_l) s / b.
  double left_wheel_scale_error{-0.02};
  double right_wheel_scale_error{-0.015};
  /// [m] wheel separation b the odometry divides by (RMP 200: 0.54 m, devices.md §1.5).
  double wheel_separation{0.54};
  /// [-] effective / nominal wheel separation, minus 1 (tyre contact patch, caster scrub):
  /// scales the yaw of turns only.
  double wheel_separation_error{0.02};
  /// [rad/s] yaw bias added to the odometry's heading at all times (gyro bias, moving or not).
  double yaw_drift_rate{1e-4};
  /// [1/m] mean rate of wheel-slip events per metre of wheel travel (Poisson in distance).
  double slip_rate{0.05};
  double slip_yaw_stddev{0.01};       ///< [rad] heading error of one slip event
  double slip_distance_stddev{0.01};  ///< [m] distance error of one slip event
};

/// When and from where the laser sees the world, and when a scan reaches its reader. A scan's
/// LaserScan::stamp is the world time of its first beam (ranges[0]); beam i is measured at
/// stamp + i × laser.time_increment() (SCIP: 60 / (SCAN × ARES) per step) from the robot's true
/// pose at that instant; the scan becomes latest_scan() at
/// stamp + (beams − 1) × time_increment + delivery_latency.
struct LaserTiming {
  /// true: each beam from the true pose at its own time (motion distortion, like the sensor);
  /// false: the whole scan from the pose at its stamp in one instant (faster, no distortion).
  bool sweep{true};
  /// [s] from the last beam to the scan being available to a reader (the sensor's processing,
  /// USB/Ethernet transfer, driver parsing).
  double delivery_latency{0.01};
};

/// Conservative indoor operating limits: 1.0 m/s forward, 0.3 m/s reverse, 1.5 rad/s,
/// 1.0 m/s² (accelerating and braking), 3 rad/s² (the hardware allows far more).
controller::UnicycleLimits default_operating_limits();

struct SimulationConfig {
  /// Operating limits of the simulated base (kRmp200MaxSpeed caps both speeds).
  controller::UnicycleLimits limits{default_operating_limits()};
  double command_timeout{kRmp200CommandTimeout};  ///< [s] without set_command → target 0
  double physics_step{0.01};       ///< [s] integration step (the RMP's 100 Hz servo frame)
  double robot_radius{0.40};       ///< [m] collision disc of the base (RMP 200 is ~0.63 m wide)
  bool unknown_cells_block{true};  ///< unknown cells collide like occupied ones (maps' policy)
  Pose2 laser_mount{.x = 0.25, .y = 0.0, .yaw = 0.0};  ///< laser frame in base_link
  maps::LaserGeometry laser{maps::LaserGeometry::utm_30lx()};
  maps::LaserNoise laser_noise{};
  OdometryNoise odometry_noise{};
  BaseResponse response{};
  LaserTiming laser_timing{};
  std::uint64_t seed{1};  ///< seeds laser and odometry noise
  std::vector<PersonConfig> people;

  /// Throws std::invalid_argument naming the first invalid field, its value, unit and rule.
  void validate() const;

  /// The simulator as it was before the realistic models: commands act at once with no lag,
  /// odometry is the true pose, scans are instantaneous and available at their stamp. Fields
  /// other than response, laser_timing and odometry_noise keep their defaults.
  static SimulationConfig ideal();
};

}  // namespace safenav::hardware::sim
