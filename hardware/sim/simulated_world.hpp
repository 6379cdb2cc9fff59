#pragma once
// A deterministic world: one simulated RMP 200 (acceleration-limited unicycle with the base's
// own command timeout), a laser on it, people as moving circles, and collision detection.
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
#include "hardware/sim/simulation_config.hpp"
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
  /// The velocity the base should hold; non-finite values are rejected (base keeps stopping).
  void set_command(const Twist2& cmd);
  /// Places the robot (map frame), at rest; resets odometry to the same pose; clears collisions.
  void set_pose(const Pose2& pose);
  /// Replaces the static world by `map` (which must outlive the world; the old one may go once
  /// this returns) and places the robot at `pose` as set_pose() does: the laser and the
  /// collision check see the new map from now on. People keep their positions.
  void set_map(const maps::OccupancyMap& map, const Pose2& pose);
  void clear_collision();

  double time() const { return time_; }  ///< [s] since construction
  const Pose2& true_pose() const { return model_.pose(); }
  Pose2 laser_pose() const;  ///< laser frame in the map frame
  const Twist2& true_velocity() const { return model_.velocity(); }
  /// Base state as a driver would report it (stamp = world time, mode "simulated").
  BaseState base_state() const;
  /// True when no command arrived within command_timeout and the base is ramping to zero.
  bool command_timed_out() const;
  const std::optional<Collision>& collision() const { return collision_; }
  std::span<const maps::MovingCircle> people() const { return people_; }

  /// The newest scan published by advance() (stamp = world time of its first step).
  const std::optional<LaserScan>& latest_scan() const { return latest_scan_; }
  /// Casts a scan now into `out` (resized once to the beam count; stamp = time()).
  void scan_now(LaserScan& out);
  const SimulationConfig& config() const { return config_; }
  const maps::OccupancyMap& map() const { return *map_; }

 private:
  void step(double dt);
  void move_people(double dt);
  void integrate_odometry(const Pose2& before, const Pose2& after);
  void check_collision();
  bool disc_blocked(double x, double y, double radius, int* col, int* row) const;

  const maps::OccupancyMap* map_;  // never null
  SimulationConfig config_;
  controller::UnicycleModel model_;
  maps::LaserSimulator laser_;
  std::mt19937_64 odom_rng_;
  std::vector<maps::MovingCircle> people_;
  std::vector<std::size_t> next_waypoint_;
  double time_{0.0};
  Twist2 command_;
  double command_time_{-1e9};  // [s] no command yet: the base starts stopped
  Pose2 odom_pose_;
  std::optional<Collision> collision_;
  double next_scan_time_{0.0};
  std::uint64_t scan_sequence_{0};
  std::optional<LaserScan> latest_scan_;
};

}  // namespace safenav::hardware::sim
