#pragma once
// MobileBase and RangeScanner adapters over one SimulatedWorld, shared under a mutex so that a
// control loop, a web thread and RealTimeSimulation can use it at once. Each call copies what
// it returns; none waits for the simulation beyond the mutex (held for one physics step).

#include <memory>
#include <mutex>
#include <optional>
#include <utility>

#include "hardware/mobile_base.hpp"
#include "hardware/priority_inheritance_mutex.hpp"
#include "hardware/range_scanner.hpp"
#include "hardware/sim/simulated_world.hpp"

namespace safenav::hardware::sim {

/// One world behind a mutex. Stamps handed out = world time + stamp_offset (so that in real
/// time they are on the host steady clock; 0 offline).
class SharedWorld {
 public:
  SharedWorld(const maps::OccupancyMap& map, SimulationConfig config)
      : world_(map, std::move(config)) {}

  /// Runs f(SimulatedWorld&) under the lock and returns its result.
  template <class F>
  decltype(auto) with(F&& f) {
    std::lock_guard lock(mutex_);
    return std::forward<F>(f)(world_);
  }
  template <class F>
  decltype(auto) with(F&& f) const {
    std::lock_guard lock(mutex_);
    return std::forward<F>(f)(static_cast<const SimulatedWorld&>(world_));
  }

  void advance(double dt) {
    std::lock_guard lock(mutex_);
    world_.advance(dt);
  }
  /// [s] added to world time in every stamp handed out.
  void set_stamp_offset(double offset) {
    std::lock_guard lock(mutex_);
    stamp_offset_ = offset;
  }
  double stamp_offset() const {
    std::lock_guard lock(mutex_);
    return stamp_offset_;
  }
  /// The world's base state with the stamp offset applied.
  BaseState base_state() const;
  /// The world's newest published scan with the stamp offset applied.
  std::optional<LaserScan> latest_scan() const;
  /// The same copied into *out (no allocation once out->ranges has the capacity).
  bool copy_latest_scan(LaserScan* out) const;

 private:
  mutable PriorityInheritanceMutex mutex_;
  SimulatedWorld world_;
  double stamp_offset_{0.0};
};

/// The simulated RMP 200 seen through the MobileBase seam.
class SimulatedBase final : public MobileBase {
 public:
  explicit SimulatedBase(std::shared_ptr<SharedWorld> world);
  void command(const Twist2& cmd) override;
  void stop() override;
  BaseState state() const override;

 private:
  std::shared_ptr<SharedWorld> world_;
};

/// The simulated laser seen through the RangeScanner seam (scans published by advance()).
class SimulatedLaser final : public RangeScanner {
 public:
  explicit SimulatedLaser(std::shared_ptr<SharedWorld> world);
  std::optional<LaserScan> latest_scan() const override;
  bool copy_latest_scan(LaserScan* out) const override;
  ScannerStatus status() const override;

 private:
  std::shared_ptr<SharedWorld> world_;
};

}  // namespace safenav::hardware::sim
