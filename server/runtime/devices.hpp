#pragma once
// Builds the base and the laser the command line asks for: the simulator (one SimulatedWorld
// behind both, advanced in real time on its own thread) or the real drivers.

#include <memory>

#include "hardware/mobile_base.hpp"
#include "hardware/range_scanner.hpp"
#include "maps/laser_simulator.hpp"
#include "maps/occupancy_map.hpp"
#include "server/runtime/runtime_config.hpp"

namespace safenav::hardware::sim {
class SharedWorld;
class RealTimeSimulation;
}  // namespace safenav::hardware::sim

namespace safenav::maps {
class ClearanceMap;
}  // namespace safenav::maps

namespace safenav::server {

struct Devices {
  std::shared_ptr<hardware::sim::SharedWorld> world;         ///< null unless simulated
  std::unique_ptr<hardware::sim::RealTimeSimulation> clock;  ///< advances `world`
  std::unique_ptr<hardware::MobileBase> base;
  std::unique_ptr<hardware::RangeScanner> laser;
  Pose2 laser_mount;  ///< laser in base_link
  Devices() = default;
  ~Devices();
  Devices(const Devices&) = delete;
  Devices& operator=(const Devices&) = delete;
};

/// Opens the configured devices (throws std::runtime_error naming the device and problem).
/// `map` must outlive the result (the simulated world reads it). `start_pose` places a
/// simulated robot.
std::unique_ptr<Devices> open_devices(const RuntimeConfig& config, const maps::OccupancyMap& map,
                                      const Pose2& start_pose);

/// Laser geometry by model name ("URG-04LX", "UTM-30LX", "UST-10LX"); throws for others.
maps::LaserGeometry laser_geometry(const std::string& model);

/// The most open point of a map (largest clearance), heading 0: a safe default start.
Pose2 most_open_pose(const maps::OccupancyMap& map);
/// The same from an existing clearance field of the map.
Pose2 most_open_pose(const maps::ClearanceMap& clearance);

}  // namespace safenav::server
