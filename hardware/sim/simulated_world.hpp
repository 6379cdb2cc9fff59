#pragma once
// A deterministic world: one simulated RMP 200 (commands delayed in flight, a first-order
// velocity lag, acceleration limits, the base's own command timeout, drifting wheel odometry), a
// laser on it that sweeps its beams over time and delivers scans late, people as moving circles,
// and collision detection. SimulationConfig::ideal() turns every imperfection off.
// Not thread safe by itself: SharedWorld (simulated_devices.hpp) guards it with a mutex.

#include <cstdint>
#include <optional>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "controller/unicycle_model.hpp"
#include "hardware/mobile_base.hpp"
#include "hardware/range_scanner.hpp"
#include "hardware/sim/command_fifo.hpp"
#include "hardware/sim/laser_sweep.hpp"
#include "hardware/sim/simulation_config.hpp"
#include "hardware/sim/wheel_odometry.hpp"
#include "maps/laser_simulator.hpp"
#include "maps/occupancy_map.hpp"

namespace safenav::hardware::sim {

/// What the robot hit, latched until clear_collision() or set_pose().
struct Collision {
  double time{0.0};  ///< [s] world time of first contact
  Pose2 pose;        ///< true pose at contact (map frame)
  std::string what;  ///< e.g. "occupied cell at (3.02, 1.47) m" or "person 0 at (...)"
};

class SimulatedWorld {
 public:
  /// The map must outlive the world. Throws std::invalid_argument for an invalid config.
  SimulatedWorld(const maps::OccupancyMap& map, SimulationConfig config);

  /// Advances world time by dt [s] >= 0 in physics steps; publishes scans at the laser period.
  void advance(double dt);
  /// The velocity the base should hold, sent now: it reaches the base response.command_delay
  /// later. Non-finite values are rejected (the base receives a stop). Never allocates.
  void set_command(const Twist2& cmd);
  /// Places the robot (map frame), at rest; resets odometry to the same pose; clears collisions.
  void set_pose(const Pose2& pose);
  /// Carries the robot to `pose` without its odometry noticing (a kidnapped robot: the wheel
  /// odometry keeps counting from where it was). Throws std::invalid_argument if not finite.
  void kidnap(const Pose2& pose);
  /// Replaces the static world by `map` (which must outlive the world; the old one may go once
  /// this returns) and places the robot at `pose` as set_pose() does: the laser and the
  /// collision check see the new map from now on. People keep their positions.
  void set_map(const maps::OccupancyMap& map, const Pose2& pose);
  void clear_collision();

  double time() const { return time_; }  ///< [s] since construction
  const Pose2& true_pose() const { return model_.pose(); }
  Pose2 laser_pose() const;  ///< laser frame in the map frame
  const Twist2& true_velocity() const { return model_.velocity(); }
  /// Base state as a driver would report it (stamp = world time, mode "simulated"): odom_pose
  /// and velocity are the wheel odometry's (drifting from the truth), last_command is what the
  /// base has received (commands still in flight are not in it).
  BaseState base_state() const;
  /// True when no command arrived at the base within command_timeout and it ramps to zero.
  bool command_timed_out() const;
  /// Commands sent but not yet arrived at the base, oldest first (for controllers that predict
  /// over the delay, and tests). Valid until the next set_command/advance.
  std::size_t commands_in_flight() const { return in_flight_.size(); }
  const TimedCommand& command_in_flight(std::size_t i) const { return in_flight_.at(i); }
  /// Wheel-slip events of the odometry so far.
  std::uint64_t odometry_slip_events() const { return odometry_.slip_events(); }
  const std::optional<Collision>& collision() const { return collision_; }
  std::span<const maps::MovingCircle> people() const { return people_; }

  /// The newest scan delivered by advance(): stamp = world time of its first beam (ranges[0]),
  /// beam i measured at stamp + i × config().laser.time_increment() (laser_timing.sweep), and
  /// delivered at stamp + (beams − 1) × time_increment + laser_timing.delivery_latency, so its
  /// age time() − stamp is at least that when it appears. See LaserTiming.
  const std::optional<LaserScan>& latest_scan() const { return latest_scan_; }
  /// Casts a scan now, in one instant from the current true pose, into `out` (resized once to
  /// the beam count; stamp = time()), outside the laser's own schedule and timing.
  void scan_now(LaserScan& out);
  const SimulationConfig& config() const { return config_; }
  const maps::OccupancyMap& map() const { return *map_; }

 private:
  void step(double dt);
  void move_base(const Twist2& target, double dt);
  void begin_scan();
  void move_people(double dt);
  void check_collision();
  bool disc_blocked(double x, double y, double radius, int* col, int* row) const;

  const maps::OccupancyMap* map_;  // never null
  SimulationConfig config_;
  controller::UnicycleModel model_;
  maps::LaserSimulator laser_;
  WheelOdometry odometry_;
  CommandFifo in_flight_;
  LaserSweep sweep_;
  std::vector<maps::MovingCircle> people_;
  std::vector<maps::MovingCircle> people_before_;  // people at the start of a step (sweep)
  std::vector<std::size_t> next_waypoint_;
  double time_{0.0};
  Twist2 command_;             // the command the base has received
  double command_time_{-1e9};  // [s] its arrival; no command yet: the base starts stopped
  std::optional<Collision> collision_;
  double next_scan_time_{0.0};
  std::uint64_t scan_sequence_{0};
  std::optional<LaserScan> latest_scan_;
};

}  // namespace safenav::hardware::sim
