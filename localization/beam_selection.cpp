#include "localization/beam_selection.hpp"

#include <algorithm>
#include <cmath>

namespace safenav::localization {
namespace {

bool usable(float r, const controller::ScanView& scan) {
  return std::isfinite(r) && r >= scan.range_min && r < scan.range_max;
}

}  // namespace

int select_beams(const controller::ScanView& scan, int max_beams, std::span<double> ex,
                 std::span<double> ey) {
  if (!std::isfinite(scan.angle_min) || !std::isfinite(scan.angle_increment) ||
      !std::isfinite(scan.sensor_pose.x) || !std::isfinite(scan.sensor_pose.y) ||
      !std::isfinite(scan.sensor_pose.yaw))
    return 0;
  const int capacity = static_cast<int>(
      std::min({static_cast<std::size_t>(std::max(max_beams, 0)), ex.size(), ey.size()}));
  long valid = 0;
  for (float r : scan.ranges) valid += usable(r, scan) ? 1 : 0;
  if (valid == 0 || capacity == 0) return 0;
  const long m = std::min<long>(capacity, valid);
  const double cs = std::cos(scan.sensor_pose.yaw);
  const double sn = std::sin(scan.sensor_pose.yaw);
  // The j-th selected beam is the floor((j + 1/2) valid / m)-th usable one: evenly spread,
  // centred in its share of the scan.
  int out = 0;
  long seen = 0;
  long next = valid / (2 * m);
  for (std::size_t i = 0; i < scan.ranges.size() && out < m; ++i) {
    const float r = scan.ranges[i];
    if (!usable(r, scan)) continue;
    if (seen++ != next) continue;
    const double a = scan.angle_min + static_cast<double>(i) * scan.angle_increment;
    const double lx = r * std::cos(a);
    const double ly = r * std::sin(a);
    ex[out] = scan.sensor_pose.x + cs * lx - sn * ly;
    ey[out] = scan.sensor_pose.y + sn * lx + cs * ly;
    ++out;
    next = ((2 * out + 1) * valid) / (2 * m);
  }
  return out;
}

}  // namespace safenav::localization
