#pragma once
// The timing of the simulated laser: a scan is measured beam by beam along its sweep, each beam
// from the laser pose at its own instant, then waits `delivery_latency` before a reader sees it
// (the sensor's processing and the transfer). Holds the scans in flight in a fixed ring, so that
// stepping the world never allocates once constructed.

#include <cstdint>
#include <optional>
#include <random>
#include <span>
#include <vector>

#include "hardware/range_scanner.hpp"
#include "hardware/sim/simulation_config.hpp"
#include "maps/laser_simulator.hpp"

namespace safenav::hardware::sim {

class LaserSweep {
 public:
  LaserSweep(const maps::LaserGeometry& geometry, const maps::LaserNoise& noise,
             const LaserTiming& timing, std::uint64_t seed);

  /// Starts measuring a scan whose first beam is at `t` [s] (a scan still being measured is
  /// dropped). Beam i is measured at t + i × geometry.time_increment().
  void begin(double t, std::uint64_t sequence);
  bool measuring() const { return measuring_; }
  /// [s] instant of the last beam of the scan being measured.
  double sweep_end() const { return scan_end_; }
  /// Measures, each once, the beams whose instants lie in [t0, t1], from the laser pose and the
  /// people interpolated linearly between their states at t0 and t1 (one physics step: the
  /// chord of a 10 ms arc is within 20 µm of it at 1 m/s and 1.5 rad/s). The last beam queues
  /// the scan for delivery at sweep_end() + delivery_latency.
  void measure(const maps::LaserSimulator& laser, double t0, const Pose2& laser0,
               std::span<const maps::MovingCircle> people0, double t1, const Pose2& laser1,
               std::span<const maps::MovingCircle> people1);

  /// The slot the next scan cast in one instant goes to (for LaserTiming::sweep = false);
  /// queue it with commit().
  LaserScan& next_slot() { return ring_[(head_ + size_) % ring_.size()]; }
  /// Queues next_slot() for delivery at `ready` [s].
  void commit(double ready);

  /// [s] when the oldest queued scan becomes available; +infinity if none is queued.
  double next_delivery() const;
  /// Copies the newest scan available by `t` into *latest and drops it and all older ones from
  /// the queue; false if none was due. No allocation once *latest holds a scan.
  bool deliver(double t, std::optional<LaserScan>& latest);
  /// Drops the scan being measured and every queued one (a teleport: set_pose, set_map).
  void clear();

 private:
  maps::LaserGeometry geometry_;
  maps::LaserNoise noise_;
  LaserTiming timing_;
  std::vector<double> beam_angle_;  // [rad] in the laser frame
  double dt_beam_;                  // [s] between beams
  std::mt19937_64 rng_;
  std::normal_distribution<double> gaussian_{0.0, 1.0};
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};
  std::vector<LaserScan> ring_;
  std::vector<double> ready_;
  std::size_t head_{0}, size_{0};
  bool measuring_{false};
  int next_beam_{0};
  double scan_start_{0.0}, scan_end_{0.0};
};

}  // namespace safenav::hardware::sim
