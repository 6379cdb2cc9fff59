#pragma once
// The control loop's side of localization, once per cycle: hands the newest scan (with the
// odometry at its time) to the localization port when the filter would use it, or now and then
// while the pose is not trusted and the robot stands still; reads the newest estimate; judges
// it (LocalizationGuard); and fills the frame's localization fields. Used by the ControlLoop
// (LocalizationWorker behind the port) and the offline runner (InlineLocalization). Allocates
// only at construction.

#include <memory>

#include "controller/pose.hpp"
#include "hardware/mobile_base.hpp"
#include "hardware/range_scanner.hpp"
#include "server/nav/localization_guard.hpp"
#include "server/nav/localization_port.hpp"
#include "server/protocol/telemetry.hpp"

namespace safenav::server {

class LocalizationLink {
 public:
  /// `port` must outlive the link. `laser_mount`: laser in base_link.
  LocalizationLink(LocalizationPort& port, const Pose2& laser_mount,
                   LocalizationGuardConfig config = {});

  /// One control cycle at time t [s] (the clock of the stamps); `scan` may be null.
  const LocalizationVerdict& cycle(double t, const hardware::BaseState& base,
                                   const hardware::LaserScan* scan);
  /// The frame's localization fields from the last cycle.
  void fill(TelemetryFrame* frame) const;

  const LocalizationVerdict& verdict() const { return guard_.verdict(); }
  const LocalizationOutput& output() const { return *last_; }
  std::uint64_t offered() const { return offered_; }

 private:
  LocalizationPort& port_;
  Pose2 laser_mount_;
  LocalizationGuard guard_;
  std::unique_ptr<LocalizationOutput> last_;  // ~0.3 KB, read each cycle
  std::unique_ptr<LocalizationInput> input_;  // ~6 KB, filled when a scan is offered
  std::uint64_t seen_{0};
  std::uint64_t last_scan_{0};  ///< sequence + 1 of the last scan offered (0: none)
  double last_stationary_{-1e300};
  std::uint64_t offered_{0};
};

}  // namespace safenav::server
