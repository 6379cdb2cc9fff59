// One-off check of the sensor model on real scans: a CARMEN "corrected" log (SLAM-corrected
// poses, 180-beam SICK-type scans) such as the Radish "intel-corrected.log" (its license is
// unclear: read it where you have it, never copy it into the repo; no test reads it).
//   build/release/bench/localization_carmen_check PATH/TO/intel-corrected.log
// 1. A map (0.05 m) from the even-numbered scans at their corrected poses: a cell is occupied
//    if at least 2 endpoints and at least 30 % of the rays that reach it end there, free if a ray
//    passed, unknown otherwise.
// 2. Sensor model: for the odd-numbered scans at their corrected poses, each usable endpoint's
//    distance to the nearest surface of that map (the likelihood field), as shares within
//    0.05 / 0.1 / 0.2 / 0.5 m and the RMS of those within 0.5 m, against the model's sigma_hit.
// 3. Tracking on the real scans: every k-th scan (second argument, default 2: the odd ones)
//    with the corrected poses as truth and odometry made from their increments with the
//    default simulated errors (the logs' own odometry fields hold the corrected poses too, so
//    raw odometry is not available): RMS / max error.

#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "localization/monte_carlo_localizer.hpp"
#include "tests/localization/drive_scenario.hpp"

namespace {

using safenav::Pose2;
namespace loc = safenav::localization;
namespace maps = safenav::maps;

struct Scan {
  Pose2 pose;
  std::vector<float> ranges;
};

std::vector<Scan> read_log(const char* path) {
  std::ifstream in(path);
  std::vector<Scan> out;
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("FLASER ", 0) != 0) continue;
    std::istringstream s(line.substr(7));
    int n = 0;
    s >> n;
    Scan scan;
    scan.ranges.resize(static_cast<std::size_t>(n));
    for (float& r : scan.ranges) s >> r;
    s >> scan.pose.x >> scan.pose.y >> scan.pose.yaw;
    if (s) out.push_back(std::move(scan));
  }
  return out;
}

constexpr double kMaxUsable = 40.0;  // [m] beyond: max-range "no return" codes (81.8 m)

double beam_angle(std::size_t i, std::size_t n) {
  return -M_PI / 2 + static_cast<double>(i) * M_PI / static_cast<double>(n);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s <carmen corrected log>\n", argv[0]);
    return 2;
  }
  const std::vector<Scan> scans = read_log(argv[1]);
  if (scans.size() < 10) {
    std::fprintf(stderr, "%s: %zu FLASER lines\n", argv[1], scans.size());
    return 1;
  }
  // 1. Map from the even scans.
  double minx = 1e9, miny = 1e9, maxx = -1e9, maxy = -1e9;
  for (const Scan& s : scans)
    for (std::size_t i = 0; i < s.ranges.size(); ++i) {
      if (!(s.ranges[i] < kMaxUsable)) continue;
      const double a = s.pose.yaw + beam_angle(i, s.ranges.size());
      const double x = s.pose.x + s.ranges[i] * std::cos(a),
                   y = s.pose.y + s.ranges[i] * std::sin(a);
      minx = std::min(minx, x), maxx = std::max(maxx, x), miny = std::min(miny, y),
      maxy = std::max(maxy, y);
    }
  const double res = 0.05;
  const Pose2 origin{minx - 1.0, miny - 1.0, 0.0};
  const int w = static_cast<int>((maxx - minx + 2.0) / res) + 1;
  const int h = static_cast<int>((maxy - miny + 2.0) / res) + 1;
  std::vector<int> hits(static_cast<std::size_t>(w * h), 0), passes(hits.size(), 0);
  auto cell = [&](double x, double y) {
    const int c = static_cast<int>((x - origin.x) / res),
              r = static_cast<int>((y - origin.y) / res);
    return (c < 0 || r < 0 || c >= w || r >= h) ? -1 : r * w + c;
  };
  for (std::size_t k = 0; k < scans.size(); k += 2) {
    const Scan& s = scans[k];
    for (std::size_t i = 0; i < s.ranges.size(); ++i) {
      const double r = s.ranges[i];
      const bool hit = r < kMaxUsable;
      const double len = hit ? r : 8.0;  // free space along no-return beams: 8 m
      const double a = s.pose.yaw + beam_angle(i, s.ranges.size());
      for (double t = 0.0; t < len - res; t += 0.5 * res) {
        const int c = cell(s.pose.x + t * std::cos(a), s.pose.y + t * std::sin(a));
        if (c >= 0) ++passes[static_cast<std::size_t>(c)];
      }
      if (hit) {
        const int c = cell(s.pose.x + r * std::cos(a), s.pose.y + r * std::sin(a));
        if (c >= 0) ++hits[static_cast<std::size_t>(c)];
      }
    }
  }
  std::vector<maps::CellState> cells(hits.size(), maps::CellState::Unknown);
  for (std::size_t i = 0; i < cells.size(); ++i) {
    if (hits[i] >= 2 && hits[i] >= 0.3 * (hits[i] + passes[i] / 2.0))
      cells[i] = maps::CellState::Occupied;
    else if (passes[i] > 0)
      cells[i] = maps::CellState::Free;
  }
  const maps::OccupancyMap map = maps::OccupancyMap::from_cells(cells, w, h, res, origin);
  const auto field =
      std::make_shared<const loc::LikelihoodField>(map, 2.0, maps::UnknownPolicy::Blocking, 0.2);
  const maps::CellCounts counts = map.counts();
  std::printf("%zu scans; map from the %zu even ones: %d x %d cells, %zu occupied, %zu free\n",
              scans.size(), (scans.size() + 1) / 2, w, h, counts.occupied, counts.free);

  // 2. Endpoint distances of the odd scans.
  std::size_t n = 0, within[4] = {0, 0, 0, 0};
  double sum2 = 0.0;
  std::size_t n_near = 0;
  const double edges[4] = {0.05, 0.1, 0.2, 0.5};
  for (std::size_t k = 1; k < scans.size(); k += 2) {
    const Scan& s = scans[k];
    for (std::size_t i = 0; i < s.ranges.size(); ++i) {
      if (!(s.ranges[i] < kMaxUsable)) continue;
      const double a = s.pose.yaw + beam_angle(i, s.ranges.size());
      const double d = field->distance(s.pose.x + s.ranges[i] * std::cos(a),
                                       s.pose.y + s.ranges[i] * std::sin(a));
      ++n;
      for (int e = 0; e < 4; ++e) within[e] += d <= edges[e] ? 1 : 0;
      if (d <= 0.5) {
        sum2 += d * d;
        ++n_near;
      }
    }
  }
  std::printf(
      "sensor model, %zu endpoints of the odd scans: within 0.05 m %.1f %%, 0.1 m %.1f %%, "
      "0.2 m %.1f %%, 0.5 m %.1f %%; RMS of those within 0.5 m %.3f m (model sigma_hit 0.2)\n",
      n, 100.0 * within[0] / n, 100.0 * within[1] / n, 100.0 * within[2] / n, 100.0 * within[3] / n,
      std::sqrt(sum2 / std::max<std::size_t>(n_near, 1)));

  // 3. Tracking with simulated odometry errors, on every kTrackStride-th scan from the second.
  const std::size_t kTrackStride = argc > 2 ? std::stoul(argv[2]) : 2;
  loc::MonteCarloLocalizer mcl(field, {}, 1);
  loc::test::OdometrySimulator odo(loc::test::OdometryErrors{}, 1);
  Pose2 prev = scans[1].pose;
  mcl.set_pose(prev, odo.odom(), 0.05, 0.03);
  double sum_p = 0.0, sum_y = 0.0, max_p = 0.0, max_y = 0.0, odo_max = 0.0;
  int m = 0, updates = 0;
  for (std::size_t k = 1; k < scans.size(); k += kTrackStride) {
    const Scan& s = scans[k];
    const Pose2& o = odo.advance(prev, s.pose);
    prev = s.pose;
    const safenav::controller::ScanView view{s.ranges, -M_PI / 2,  M_PI / s.ranges.size(),
                                             0.1,      kMaxUsable, Pose2{}};
    updates += mcl.update(o, view) ? 1 : 0;
    const Pose2 e = mcl.map_pose(o);
    const double dp = std::hypot(e.x - s.pose.x, e.y - s.pose.y);
    const double dy = std::abs(safenav::wrap_angle(e.yaw - s.pose.yaw));
    const Pose2 only = safenav::compose(scans[1].pose, o);
    odo_max = std::max(odo_max, std::hypot(only.x - s.pose.x, only.y - s.pose.y));
    sum_p += dp * dp, sum_y += dy * dy, max_p = std::max(max_p, dp), max_y = std::max(max_y, dy);
    ++m;
  }
  std::printf(
      "tracking on every %zu-th scan (%d scans, %d filter updates): RMS %.3f m / %.2f deg, max "
      "%.3f m / "
      "%.2f deg against the corrected poses; odometry alone max %.2f m\n",
      kTrackStride, m, updates, std::sqrt(sum_p / m), std::sqrt(sum_y / m) * 180 / M_PI, max_p,
      max_y * 180 / M_PI, odo_max);
  return 0;
}
