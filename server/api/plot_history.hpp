#pragma once
// The plotted signals kept by the server (issue 19 item 6), so a reloaded page gets the last
// minutes back: a fixed ring of samples taken on the lws thread from the frames it already
// reads (never on the control thread), served as columns by GET /api/v1/plots.

#include <cstddef>
#include <string>
#include <vector>

#include "server/protocol/telemetry.hpp"

namespace safenav::server {

class PlotHistory {
 public:
  /// [s] One sample per this much frame time (10 Hz: the plots of minutes need no more).
  static constexpr double kPeriod = 0.1;
  /// [s] History kept: the UI's longest window (10 min) and a margin.
  static constexpr double kSpan = 720.0;
  static constexpr std::size_t kCapacity = static_cast<std::size_t>(kSpan / kPeriod);

  PlotHistory();

  /// Takes `frame` if kPeriod has passed since the last sample (frame time); a frame time going
  /// backwards (a new server run's frames, a replay) starts afresh.
  void add(const TelemetryFrame& frame);

  std::size_t size() const { return size_; }
  void clear();

  /// {"period": s, "columns": [names], "t": [...], "v": [...], ...}: one array per column,
  /// oldest first; non-finite values (no obstacle: no clearance) are null.
  std::string to_json() const;

 private:
  struct Sample {
    double t, v, v_cmd, omega, omega_cmd, min_clearance, z_safe, V1, solve_us;
  };
  std::vector<Sample> ring_;  ///< kCapacity, allocated once
  std::size_t head_{0};       ///< index of the oldest sample
  std::size_t size_{0};
  double last_t_{-1e300};
};

}  // namespace safenav::server
