// Fuzzes the obstacle tracker: arbitrary bytes become a sequence of scans (geometry, ranges,
// robot pose, stamp). Whatever they are, it must not crash, must keep its capacity, must keep
// every track and every annotated row velocity finite, and with the approach-only policy a row
// velocity must never point away from the robot.

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "controller/obstacle_tracker.hpp"
#include "tests/fuzz/fuzz_input.hpp"

using namespace safenav::controller;
using safenav::Pose2;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  safenav::fuzz::FuzzInput in{data, size};
  ObstacleTracker tracker(TrackerSettings{});
  std::vector<float> ranges;
  for (int scan_index = 0; scan_index < 8 && in.size > 0; ++scan_index) {
    ScanView scan;
    scan.angle_min = in.take<double>();
    scan.angle_increment = in.take<double>();
    scan.range_min = in.take<double>();
    scan.range_max = in.take<double>();
    scan.sensor_pose = {in.take<double>(), in.take<double>(), in.take<double>()};
    const Pose2 pose{in.take<double>(), in.take<double>(), in.take<double>()};
    const double stamp = in.take<double>();
    // Ranges: a count, then that many floats, each optionally repeated to make clusters.
    const std::size_t count = in.take<std::uint16_t>() % 1500;
    ranges.clear();
    while (ranges.size() < count && in.size >= sizeof(float)) {
      const float r = in.take<float>();
      const int repeat = 1 + in.take<std::uint8_t>() % 16;
      for (int k = 0; k < repeat && ranges.size() < count; ++k) ranges.push_back(r);
    }
    scan.ranges = ranges;
    tracker.update(scan, pose, stamp);
    if (tracker.tracks().size() > static_cast<std::size_t>(kMaxTracks)) std::abort();
    if (tracker.clusters().size() > static_cast<std::size_t>(kMaxClusters)) std::abort();
    for (const Track& t : tracker.tracks()) {
      if (!std::isfinite(t.x) || !std::isfinite(t.y) || !std::isfinite(t.vx) ||
          !std::isfinite(t.vy) || !std::isfinite(t.speed_sigma)) {
        std::abort();
      }
    }
    const ObstacleSet rows_in = extract_obstacles(scan, {32, 8.0, 0.02}, nullptr);
    RowBeams beams;
    ObstacleSet rows = extract_obstacles(scan, {32, 8.0, 0.02}, &beams);
    if (rows.size != rows_in.size) std::abort();
    tracker.annotate(rows, beams);
    for (const Obstacle& o : rows.view()) {
      if (!std::isfinite(o.vx) || !std::isfinite(o.vy)) std::abort();
      // Approach only (default): n . v >= 0 with n = -(x, y) / |(x, y)|.
      if (-(o.x * o.vx + o.y * o.vy) < -1e-9 * (1.0 + std::abs(o.x) + std::abs(o.y))) std::abort();
    }
  }
  return 0;
}
