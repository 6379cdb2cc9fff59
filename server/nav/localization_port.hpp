#pragma once
// What the control loop sees of the localization thread (server/runtime/localization_worker
// implements it): hand a scan over and read the newest estimate, both without waiting. Here in
// nav, because the ControlLoop may not include server/runtime. The offline mission runner and
// the tests use InlineLocalization (same contract, run synchronously).

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "controller/pose.hpp"
#include "localization/localization_params.hpp"
#include "localization/monte_carlo_localizer.hpp"

namespace safenav::server {

/// Beams a LocalizationInput holds (the telemetry frame's and the control loop's capacity).
inline constexpr std::size_t kMaxLocalizationBeams = 1441;

/// One scan with the odometry at its time: fixed size, so handing it over does not allocate.
struct LocalizationInput {
  Pose2 odom;                   ///< base_link in odom at the scan
  double stamp{0.0};            ///< [s] the scan's time stamp (steady clock)
  double angle_min{0.0};        ///< [rad]
  double angle_increment{0.0};  ///< [rad]
  double range_min{0.0};        ///< [m]
  double range_max{0.0};        ///< [m]
  Pose2 laser_mount;            ///< laser in base_link
  int beams{0};                 ///< used entries of `ranges` (excess beams are cut)
  /// Use this scan even without motion (MonteCarloLocalizer::request_update): the loop asks for
  /// it now and then while the pose is not trusted and the robot stands still.
  bool stationary{false};
  std::array<float, kMaxLocalizationBeams> ranges{};
};

/// What the localization thread publishes after every update or command.
struct LocalizationOutput {
  localization::PoseEstimate estimate;  ///< estimate.valid: a pose was set or spread
  Pose2 last_update_odom;               ///< odometry of the last filter update
  bool needs_scan{false};  ///< initialised, waiting for its first scan (use the next one)
  bool has_map{false};
  double last_update_cpu_s{0.0};  ///< [s] thread CPU time of the last update
  std::uint64_t inputs_used{0};   ///< inputs that ran the filter
  /// Counts set_map / set_pose / global_localization: a change means the estimate was started
  /// afresh (a jump from it is no sign of being lost).
  std::uint64_t resets{0};
  std::uint64_t sequence{0};  ///< increments with every publication
};

/// True if the filter would use a scan taken at `odom`, judged from the last output read.
inline bool localization_scan_due(const LocalizationOutput& last, const Pose2& odom,
                                  const localization::LocalizationParams& params) {
  if (!last.has_map || !last.estimate.valid) return false;
  if (last.needs_scan) return true;
  const double d = std::hypot(odom.x - last.last_update_odom.x, odom.y - last.last_update_odom.y);
  const double a = std::abs(wrap_angle(odom.yaw - last.last_update_odom.yaw));
  return d >= params.update_min_d || a >= params.update_min_a;
}

class LocalizationPort {
 public:
  virtual ~LocalizationPort() = default;
  /// Hands one input over without waiting; false (dropped) if the previous one is still queued
  /// or the lock is held right now.
  virtual bool offer(const LocalizationInput& input) = 0;
  /// Copies the newest output into *out if newer than *seen (updated), without waiting; false
  /// if none is newer or a publication is in progress.
  virtual bool try_latest(std::uint64_t* seen, LocalizationOutput* out) const = 0;
  virtual const localization::LocalizationParams& params() const = 0;
};

}  // namespace safenav::server
