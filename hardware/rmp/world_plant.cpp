#include "hardware/rmp/world_plant.hpp"

#include <stdexcept>

namespace safenav::hardware::rmp {

WorldPlant::WorldPlant(std::shared_ptr<sim::SharedWorld> world) : world_(std::move(world)) {
  if (!world_) throw std::invalid_argument("WorldPlant world is null: must be a shared world");
}

void WorldPlant::step(const Twist2& target, double dt) {
  world_->with([&](sim::SimulatedWorld& w) {
    w.set_command(target);
    w.advance(dt);
  });
}

Pose2 WorldPlant::pose() const {
  return world_->with([](const sim::SimulatedWorld& w) { return w.true_pose(); });
}

Twist2 WorldPlant::velocity() const {
  return world_->with([](const sim::SimulatedWorld& w) { return w.true_velocity(); });
}

sim::SimulationConfig world_config_for_plant(const RmpModelParams& params,
                                             sim::SimulationConfig base) {
  const sim::SimulationConfig ideal = sim::SimulationConfig::ideal();
  base.limits = rmp200_hardware_limits(params);
  base.response = ideal.response;
  base.odometry_noise = ideal.odometry_noise;
  base.laser_timing = ideal.laser_timing;
  return base;
}

controller::UnicycleLimits rmp200_hardware_limits(const RmpModelParams& params) {
  controller::UnicycleLimits l;
  // 1176 / 332 = 3.542 m/s; the simulator caps at its rounded kRmp200MaxSpeed = 3.54 m/s.
  l.max_forward_speed = sim::kRmp200MaxSpeed;
  l.max_reverse_speed = l.max_forward_speed;
  l.max_yaw_rate = rmp200::kMaxTurnCounts / rmp200::kTurnCountsPerRadPerSec;
  l.max_linear_acceleration = params.linear_acceleration;
  l.max_angular_acceleration = params.angular_acceleration;
  return l;
}

}  // namespace safenav::hardware::rmp
