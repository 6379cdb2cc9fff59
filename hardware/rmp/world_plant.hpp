#pragma once
// Lets the emulated RMP move the robot of a shared simulated world, so that one world drives
// both the RMP emulator (odometry, on a pty) and the SCIP emulator (scans, on TCP/pty): the
// device emulator. The RMP emulator's 100 Hz servo tick is the world clock.

#include <memory>

#include "hardware/rmp/rmp_model.hpp"
#include "hardware/sim/simulated_devices.hpp"

namespace safenav::hardware::rmp {

class WorldPlant final : public RmpPlant {
 public:
  explicit WorldPlant(std::shared_ptr<sim::SharedWorld> world);

  /// Commands the world's base with `target` and advances the world (people, scans) by `dt`.
  void step(const Twist2& target, double dt) override;
  /// True pose in the map frame.
  Pose2 pose() const override;
  Twist2 velocity() const override;
  /// Ignored: the world's own acceleration limits stand for the hardware.
  void set_acceleration_scale(double) override {}

 private:
  std::shared_ptr<sim::SharedWorld> world_;
};

/// The RMP 200 hardware envelope (3.54 m/s both ways, 1024 turn counts) with the emulator's
/// accelerations, for a world that stands for the real base rather than for operating limits.
controller::UnicycleLimits rmp200_hardware_limits(const RmpModelParams& params);

/// A world config for a WorldPlant: the hardware envelope, and the world's own command delay,
/// velocity lag, odometry errors and laser timing off, because the RmpModel in front of the
/// plant delays, lags and mis-reads the motion itself (RmpModelParams) and the SCIP emulator
/// keeps the sensor's schedule. Everything else (laser, noise, people) as `base`.
sim::SimulationConfig world_config_for_plant(const RmpModelParams& params,
                                             sim::SimulationConfig base = {});

}  // namespace safenav::hardware::rmp
