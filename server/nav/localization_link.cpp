#include "server/nav/localization_link.hpp"

#include <algorithm>
#include <cmath>

#include "controller/obstacle_tracker.hpp"

namespace safenav::server {

LocalizationLink::LocalizationLink(LocalizationPort& port, const Pose2& laser_mount,
                                   LocalizationGuardConfig config)
    : port_(port),
      laser_mount_(laser_mount),
      guard_(config),
      last_(std::make_unique<LocalizationOutput>()),
      input_(std::make_unique<LocalizationInput>()) {}

const LocalizationVerdict& LocalizationLink::cycle(double t, const hardware::BaseState& base,
                                                   const hardware::LaserScan* scan) {
  if (port_.try_latest(&seen_, last_.get())) guard_.on_output(*last_);

  const bool base_ok =
      (base.link == hardware::LinkState::Ok || base.link == hardware::LinkState::Degraded) &&
      std::isfinite(base.odom_pose.x) && std::isfinite(base.odom_pose.y) &&
      std::isfinite(base.odom_pose.yaw) && std::isfinite(base.velocity.v) &&
      std::isfinite(base.velocity.omega);
  const bool fresh_scan = scan != nullptr && scan->sequence + 1 != last_scan_ &&
                          std::isfinite(scan->stamp) && !scan->ranges.empty();
  if (base_ok && fresh_scan) {
    // The odometry when the middle beam was measured: the filter takes a scan as one instant.
    const double mid =
        scan->stamp + 0.5 * scan->time_increment * static_cast<double>(scan->ranges.size() - 1);
    const Pose2 odom =
        controller::extrapolate_pose(base.odom_pose, base.velocity, mid - base.stamp);
    const bool due = localization_scan_due(*last_, odom, port_.params());
    const bool untrusted = guard_.verdict().state != LocalizationState::Ok;
    const bool stationary = !due && untrusted && last_->estimate.valid &&
                            t - last_stationary_ >= guard_.config().stationary_update_period;
    if (due || stationary) {
      LocalizationInput& in = *input_;
      in.odom = odom;
      in.stamp = mid;
      in.angle_min = scan->angle_min;
      in.angle_increment = scan->angle_increment;
      in.range_min = scan->range_min;
      in.range_max = scan->range_max;
      in.laser_mount = laser_mount_;
      in.stationary = stationary;
      in.beams = static_cast<int>(std::min(scan->ranges.size(), in.ranges.size()));
      std::copy_n(scan->ranges.begin(), in.beams, in.ranges.begin());
      if (port_.offer(in)) ++offered_;
      if (stationary) last_stationary_ = t;
      last_scan_ = scan->sequence + 1;
      // A synchronous port has the answer already; a thread's comes in a later cycle.
      if (port_.try_latest(&seen_, last_.get())) guard_.on_output(*last_);
    }
  }
  return guard_.verdict();
}

void LocalizationLink::fill(TelemetryFrame* frame) const {
  LocalizationTelemetry& l = frame->localization;
  const LocalizationVerdict& v = guard_.verdict();
  const localization::PoseEstimate& e = last_->estimate;
  l.state = to_string(v.state);
  l.degraded = v.degraded;
  l.confidence = e.valid ? e.confidence : 0.0;
  l.cov_xx = e.covariance[0];
  l.cov_xy = e.covariance[1];
  l.cov_yy = e.covariance[4];
  l.cov_yaw = e.covariance[8];
  l.map_to_odom = v.map_to_odom;
  l.particles = e.particles;
  l.reason = v.reason;
}

}  // namespace safenav::server
