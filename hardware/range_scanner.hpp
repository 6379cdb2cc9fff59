#pragma once
// The seam between the control loop and a planar laser scanner: the Hokuyo SCIP 2.0 driver
// and the simulated laser both implement it. Contract: non-blocking and thread safe; the
// implementation owns its own I/O thread.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "hardware/mobile_base.hpp"

namespace safenav::hardware {

/// One scan in the laser frame (REP-103: x forward, angles counter-clockwise), like
/// sensor_msgs/LaserScan. Invalid returns (sensor error codes, out of range) are +infinity.
///
/// Time: `stamp` is when ranges[0] was measured (the first requested step; for a cluster, its
/// first step), on the host steady clock (the simulator: world time + SharedWorld's offset);
/// ranges[i] was measured at stamp + i × time_increment, so the sweep ends at
/// stamp + (ranges.size() − 1) × time_increment. A scan reaches its reader later than that (the
/// rest of the revolution, transfer, parsing: a UTM-30LX scan is ≥ 28.75 ms old when the
/// simulator delivers it); its age is the reader's clock minus `stamp`.
struct LaserScan {
  std::uint64_t sequence{0};    ///< increments by one per scan delivered
  double stamp{0.0};            ///< [s] host steady clock when ranges[0] was measured
  double angle_min{0.0};        ///< [rad] angle of ranges[0]
  double angle_increment{0.0};  ///< [rad] between consecutive ranges (cluster included)
  double scan_period{0.0};      ///< [s] between scans
  double range_min{0.0};        ///< [m]
  double range_max{0.0};        ///< [m]
  std::vector<float> ranges;    ///< [m]
  /// [s] between the measurements of consecutive ranges (cluster included); 0 = every range
  /// at `stamp` (an instantaneous simulated scan). Last so that existing initialisers hold.
  double time_increment{0.0};
};

struct ScannerStatus {
  LinkState link{LinkState::Connecting};
  std::string model;  ///< e.g. "UTM-30LX"
  std::vector<std::string> faults;
};

class RangeScanner {
 public:
  virtual ~RangeScanner() = default;

  /// The newest complete scan, or nothing if none has arrived yet.
  virtual std::optional<LaserScan> latest_scan() const = 0;

  /// Copies the newest scan into *out, reusing out->ranges' storage, so that a caller with a
  /// buffer of the beam count's capacity never allocates (the control loop, every cycle);
  /// false (and *out unchanged) if none has arrived yet. The default goes through
  /// latest_scan(), which allocates: drivers override it.
  virtual bool copy_latest_scan(LaserScan* out) const {
    const std::optional<LaserScan> scan = latest_scan();
    if (!scan) return false;
    *out = *scan;
    return true;
  }

  virtual ScannerStatus status() const = 0;
};

}  // namespace safenav::hardware
