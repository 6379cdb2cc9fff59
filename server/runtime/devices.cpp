#include "server/runtime/devices.hpp"

#include <stdexcept>

#include "hardware/rmp/rmp_driver.hpp"
#include "hardware/rmp/transport.hpp"
#include "hardware/scip/scip_driver.hpp"
#include "hardware/sim/real_time_simulation.hpp"
#include "hardware/sim/simulated_devices.hpp"
#include "maps/clearance_map.hpp"

namespace safenav::server {
namespace {

/// The RMP transport spec make_rmp_transport() understands, from the parsed --base option.
std::string rmp_transport_spec(const BaseSpec& base) {
  if (base.device.empty()) {
    throw std::invalid_argument("base device is empty: must name a serial device or CAN interface");
  }
  return (base.kind == BaseSpec::Kind::RmpCan ? "socketcan:" : "serial:") + base.device;
}

/// The SCIP driver endpoint ("tcp:HOST:PORT" or a device path) from the parsed --laser option.
std::string scip_endpoint(const LaserSpec& laser) {
  if (laser.kind == LaserSpec::Kind::ScipTcp) {
    if (laser.host.empty() || laser.port < 1 || laser.port > 65535) {
      throw std::invalid_argument("laser scip-tcp:" + laser.host + ":" +
                                  std::to_string(laser.port) +
                                  " is invalid: host must be non-empty and port 1..65535");
    }
    return "tcp:" + laser.host + ":" + std::to_string(laser.port);
  }
  if (laser.device.empty()) {
    throw std::invalid_argument("laser device is empty: must name a serial device");
  }
  return laser.device;
}

}  // namespace

Devices::~Devices() {
  if (clock) clock->stop();
}

maps::LaserGeometry laser_geometry(const std::string& model) {
  if (model == "URG-04LX") return maps::LaserGeometry::urg_04lx();
  if (model == "UTM-30LX") return maps::LaserGeometry::utm_30lx();
  if (model == "UST-10LX") return maps::LaserGeometry::ust_10lx();
  throw std::invalid_argument("laser_model = '" + model +
                              "' is invalid: must be URG-04LX, UTM-30LX or UST-10LX");
}

Pose2 most_open_pose(const maps::OccupancyMap& map) {
  return most_open_pose(maps::ClearanceMap(map));
}

Pose2 most_open_pose(const maps::ClearanceMap& clearance) {
  const maps::GridFrame& frame = clearance.frame();
  const auto& cells = clearance.cells();
  std::size_t best = 0;
  for (std::size_t i = 1; i < cells.size(); ++i) {
    if (cells[i] > cells[best]) best = i;
  }
  const int col = static_cast<int>(best % static_cast<std::size_t>(frame.width));
  const int row = static_cast<int>(best / static_cast<std::size_t>(frame.width));
  const auto c = frame.grid_to_world(col + 0.5, row + 0.5);
  return {c.x, c.y, 0.0};
}

std::unique_ptr<Devices> open_devices(const RuntimeConfig& config, const maps::OccupancyMap& map,
                                      const Pose2& start_pose) {
  auto devices = std::make_unique<Devices>();
  Devices& d = *devices;
  d.laser_mount = config.laser_mount;
  const bool sim_base = config.base.kind == BaseSpec::Kind::Sim;
  const bool sim_laser = config.laser.kind == LaserSpec::Kind::Sim;
  if (sim_base != sim_laser) {
    throw std::invalid_argument(
        "base and laser must both be sim or both be real devices: a simulated laser sees the "
        "simulated world, which a real base does not move");
  }
  if (sim_base) {
    hardware::sim::SimulationConfig sim;
    sim.robot_radius = config.params.controller.robot_radius;
    sim.laser_mount = config.laser_mount;
    sim.laser = laser_geometry(config.laser_model);
    sim.seed = config.seed;
    sim.validate();
    d.world = std::make_shared<hardware::sim::SharedWorld>(map, sim);
    d.world->with([&](hardware::sim::SimulatedWorld& w) { w.set_pose(start_pose); });
    d.base = std::make_unique<hardware::sim::SimulatedBase>(d.world);
    d.laser = std::make_unique<hardware::sim::SimulatedLaser>(d.world);
    d.clock = std::make_unique<hardware::sim::RealTimeSimulation>(d.world, 100.0);
    d.clock->start();
    return devices;
  }
  // Real devices. The drivers open their links on their own I/O threads and reconnect with
  // backoff, so an absent device shows up as a Lost link in the status (robot held stopped),
  // not as a start-up failure; only malformed specs and configs throw here. The SCIP driver
  // reads the sensor's geometry from PP, so laser_model only matters for the simulator.
  try {
    d.base = std::make_unique<hardware::rmp::RmpDriver>(
        hardware::rmp::make_rmp_transport(rmp_transport_spec(config.base)));
  } catch (const std::exception& e) {
    throw std::runtime_error("base '" + config.base.device + "' (RMP 200): " + e.what());
  }
  try {
    hardware::scip::ScipDriverConfig laser;
    laser.endpoint = scip_endpoint(config.laser);
    d.laser = std::make_unique<hardware::scip::ScipDriver>(std::move(laser));
  } catch (const std::exception& e) {
    d.base->stop();
    throw std::runtime_error("laser (SCIP 2.0): " + std::string(e.what()));
  }
  return devices;
}

}  // namespace safenav::server
