#include "hardware/sim/simulated_devices.hpp"

namespace safenav::hardware::sim {

BaseState SharedWorld::base_state() const {
  std::lock_guard lock(mutex_);
  BaseState s = world_.base_state();
  s.stamp += stamp_offset_;
  return s;
}

std::optional<LaserScan> SharedWorld::latest_scan() const {
  std::lock_guard lock(mutex_);
  std::optional<LaserScan> scan = world_.latest_scan();
  if (scan) scan->stamp += stamp_offset_;
  return scan;
}

bool SharedWorld::copy_latest_scan(LaserScan* out) const {
  std::lock_guard lock(mutex_);
  const std::optional<LaserScan>& scan = world_.latest_scan();
  if (!scan) return false;
  out->sequence = scan->sequence;
  out->stamp = scan->stamp + stamp_offset_;
  out->angle_min = scan->angle_min;
  out->angle_increment = scan->angle_increment;
  out->scan_period = scan->scan_period;
  out->time_increment = scan->time_increment;
  out->range_min = scan->range_min;
  out->range_max = scan->range_max;
  out->ranges.assign(scan->ranges.begin(), scan->ranges.end());  // within capacity: no allocation
  return true;
}

SimulatedBase::SimulatedBase(std::shared_ptr<SharedWorld> world) : world_(std::move(world)) {}

void SimulatedBase::command(const Twist2& cmd) {
  world_->with([&](SimulatedWorld& w) { w.set_command(cmd); });
}

void SimulatedBase::stop() { command(Twist2{}); }

BaseState SimulatedBase::state() const { return world_->base_state(); }

SimulatedLaser::SimulatedLaser(std::shared_ptr<SharedWorld> world) : world_(std::move(world)) {}

std::optional<LaserScan> SimulatedLaser::latest_scan() const { return world_->latest_scan(); }

bool SimulatedLaser::copy_latest_scan(LaserScan* out) const {
  return world_->copy_latest_scan(out);
}

ScannerStatus SimulatedLaser::status() const {
  ScannerStatus s;
  world_->with([&](const SimulatedWorld& w) {
    s.model = w.config().laser.model + " (simulated)";
    s.link = w.latest_scan() ? LinkState::Ok : LinkState::Connecting;
  });
  return s;
}

}  // namespace safenav::hardware::sim
