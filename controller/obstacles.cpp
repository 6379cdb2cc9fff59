#include "controller/obstacles.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace safenav::controller {

ObstacleSet extract_obstacles(const ScanView& scan, const ExtractionSettings& settings,
                              RowBeams* beams) {
  ObstacleSet out;
  if (beams != nullptr) beams->fill(-1);
  const std::size_t n = scan.ranges.size();
  const int sectors = std::clamp(settings.sectors, 1, kMaxObstacles);
  if (n == 0 || !std::isfinite(scan.angle_min) || !std::isfinite(scan.angle_increment) ||
      scan.angle_increment == 0.0 || !std::isfinite(scan.range_min) ||
      !std::isfinite(settings.influence_range) || !std::isfinite(settings.point_radius) ||
      !std::isfinite(scan.sensor_pose.x) || !std::isfinite(scan.sensor_pose.y) ||
      !std::isfinite(scan.sensor_pose.yaw)) {
    return out;
  }
  const double max_range =
      std::min(std::isnan(scan.range_max) ? 0.0 : scan.range_max, settings.influence_range);

  // Nearest valid beam per sector; beams are split by index so sectors are equal angles.
  std::array<float, kMaxObstacles> best_range;
  std::array<std::size_t, kMaxObstacles> best_index{};
  best_range.fill(std::numeric_limits<float>::infinity());
  for (std::size_t i = 0; i < n; ++i) {
    const float range = scan.ranges[i];
    if (!std::isfinite(range) || range < scan.range_min || range > max_range) continue;
    const std::size_t sector = std::min<std::size_t>(i * static_cast<std::size_t>(sectors) / n,
                                                     static_cast<std::size_t>(sectors - 1));
    if (range < best_range[sector]) {
      best_range[sector] = range;
      best_index[sector] = i;
    }
  }
  const double cs = std::cos(scan.sensor_pose.yaw);
  const double sn = std::sin(scan.sensor_pose.yaw);
  for (int s = 0; s < sectors; ++s) {
    const auto k = static_cast<std::size_t>(s);
    if (!std::isfinite(best_range[k])) continue;
    const double angle = scan.angle_min + scan.angle_increment * static_cast<double>(best_index[k]);
    const double sx = best_range[k] * std::cos(angle);
    const double sy = best_range[k] * std::sin(angle);
    if (beams != nullptr && out.size < kMaxObstacles) {
      (*beams)[static_cast<std::size_t>(out.size)] = static_cast<int>(best_index[k]);
    }
    out.push({scan.sensor_pose.x + cs * sx - sn * sy, scan.sensor_pose.y + sn * sx + cs * sy,
              settings.point_radius, 0.0, 0.0});
  }
  return out;
}

}  // namespace safenav::controller
