// Issue #15: the planner says "no route" only when no corridor of the route clearance exists.
// The oracle is independent of the planner's free space (runs + union-find): OpenCV's connected
// components (4-connectivity) of the mask "clearance >= required" at the map's resolution. On
// every test map (tests/data/maps/<folder>/*.yaml and maps/default/), on rooms joined by doors
// 0.1 m wider than the route needs, and on a 100 m floor of such rooms, random pairs of valid
// points must get a route exactly when the oracle connects them, and every route must keep the
// clearance (each point at res/4 steps in a valid cell of the oracle's mask).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <random>
#include <string>
#include <vector>

#include "maps/clearance_map.hpp"
#include "maps/roadmap_planner.hpp"

namespace safenav::maps {
namespace {

namespace fs = std::filesystem;

/// The server's defaults: robot_radius 0.4 + z_safe 0.3 + margin 0.02 + route_margin 0.05.
PlannerConfig server_config(int milestones) {
  PlannerConfig c;
  c.robot_radius = 0.40;
  c.z_safe = 0.30;
  c.margin = 0.07;
  c.milestones = milestones;
  c.query_time_limit = 60.0;  // a safety net only; the searches are bounded by the map
  c.preferred_clearance =
      1.22;  // the server's smoothing (planner_worker.cpp): routes checked smoothed
  return c;
}

struct Oracle {
  cv::Mat labels;  // CV_32S, 0 = not valid
  const ClearanceMap* field{nullptr};
  double required{0.0};
  int label(double x, double y) const {
    int c = 0, r = 0;
    if (!field->frame().world_to_cell(x, y, &c, &r)) return 0;
    return labels.at<int>(r, c);
  }
};

Oracle make_oracle(const ClearanceMap& field, double required) {
  const GridFrame& f = field.frame();
  cv::Mat mask(f.height, f.width, CV_8U);
  for (int r = 0; r < f.height; ++r) {
    for (int c = 0; c < f.width; ++c) {
      mask.at<std::uint8_t>(r, c) =
          static_cast<double>(field.cells()[f.index(c, r)]) >= required ? 1 : 0;
    }
  }
  Oracle o;
  cv::connectedComponents(mask, o.labels, 4, CV_32S);
  o.field = &field;
  o.required = required;
  return o;
}

/// Every point of the route at res/4 steps lies in a valid cell of the oracle.
void expect_route_valid(const Oracle& o, const std::vector<Pose2>& route, const std::string& what) {
  const double step = o.field->frame().resolution / 4.0;
  for (std::size_t i = 1; i < route.size(); ++i) {
    const double dx = route[i].x - route[i - 1].x, dy = route[i].y - route[i - 1].y;
    const int n = std::max(1, static_cast<int>(std::ceil(std::hypot(dx, dy) / step)));
    for (int k = 0; k <= n; ++k) {
      const double x = route[i - 1].x + dx * k / n, y = route[i - 1].y + dy * k / n;
      ASSERT_GT(o.label(x, y), 0) << what << ": route point (" << x << ", " << y
                                  << ") is closer than " << o.required << " m to a wall";
    }
  }
}

/// `pairs` random pairs of valid cells (half of them forced into one component, the rest
/// anywhere): Exact iff the oracle connects them, Unreachable otherwise.
void check_map(const std::shared_ptr<const ClearanceMap>& field, const PlannerConfig& config,
               int pairs, const std::string& name) {
  const Oracle oracle = make_oracle(*field, config.required_clearance());
  const GridFrame& f = field->frame();
  std::vector<std::pair<int, int>> valid;
  for (int r = 0; r < f.height; ++r)
    for (int c = 0; c < f.width; ++c)
      if (oracle.labels.at<int>(r, c) > 0) valid.emplace_back(c, r);
  if (valid.empty()) {  // turtlebot3_world: a small arena narrower than the Segway's route
    std::printf("%s: no cell keeps the route clearance %.2f m\n", name.c_str(),
                config.required_clearance());
    return;
  }
  const RoadmapPlanner planner(field, config);
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<std::size_t> pick(0, valid.size() - 1);
  int connected = 0, routed = 0, fallback = 0;
  for (int i = 0; i < pairs; ++i) {
    const auto [ac, ar] = valid[pick(rng)];
    auto [bc, br] = valid[pick(rng)];
    if (i % 2 == 0) {  // same component as a, far if possible: a few draws, keep the farthest
      double best = -1.0;
      for (int k = 0; k < 200; ++k) {
        const auto [c, r] = valid[pick(rng)];
        const double d = std::hypot(c - ac, r - ar);
        if (oracle.labels.at<int>(r, c) == oracle.labels.at<int>(ar, ac) && d > best) {
          best = d, bc = c, br = r;
        }
      }
    }
    const Point2 a = f.grid_to_world(ac + 0.5, ar + 0.5), b = f.grid_to_world(bc + 0.5, br + 0.5);
    const bool reachable = oracle.labels.at<int>(ar, ac) == oracle.labels.at<int>(br, bc);
    const PlanResult result = planner.plan({a.x, a.y, 0.0}, {b.x, b.y, 0.0});
    const std::string what = name + " (" + std::to_string(a.x) + ", " + std::to_string(a.y) +
                             ") -> (" + std::to_string(b.x) + ", " + std::to_string(b.y) + ")";
    connected += reachable ? 1 : 0;
    if (reachable) {
      ASSERT_EQ(result.status, PlanStatus::Exact) << what << ": " << result.message;
      expect_route_valid(oracle, result.waypoints, what);
      ++routed;
      fallback += result.used_grid_fallback ? 1 : 0;
    } else {
      EXPECT_EQ(result.status, PlanStatus::Unreachable) << what << ": " << result.message;
    }
  }
  std::printf("%s: %d of %d pairs connected, all routed (%d by the grid search)\n", name.c_str(),
              connected, pairs, fallback);
  EXPECT_EQ(routed, connected);
}

std::vector<fs::path> test_maps() {
  std::vector<fs::path> out{fs::path(SAFENAV_SOURCE_DIR) / "maps/default/depot.yaml"};
  const fs::path dir = fs::path(SAFENAV_SOURCE_DIR) / "tests/data/maps";
  if (fs::is_directory(dir)) {
    for (const auto& d : fs::directory_iterator(dir)) {
      if (!d.is_directory()) continue;
      for (const auto& file : fs::directory_iterator(d.path()))
        if (file.path().extension() == ".yaml") out.push_back(file.path());
    }
  }
  std::sort(out.begin() + 1, out.end());
  return out;
}

/// Rooms of `room` m in a grid of n x n, 0.15 m walls, one door per wall segment of width
/// `door` at a pseudo-random offset (never on the cell grid's symmetry lines); the last
/// room's doors are `closed_door` wide.
OccupancyMap rooms(int n, double room, double door, double closed_door, unsigned seed) {
  constexpr double res = 0.05, wall = 0.15;
  const int side = static_cast<int>(std::lround(n * room / res));
  std::vector<CellState> cells(static_cast<std::size_t>(side) * side, CellState::Free);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> at(1.0, room - 1.0 - door);
  const auto fill = [&](double x0, double y0, double x1, double y1, CellState s) {
    for (int r = std::max(0, int(y0 / res)); r < std::min(side, int(std::ceil(y1 / res))); ++r)
      for (int c = std::max(0, int(x0 / res)); c < std::min(side, int(std::ceil(x1 / res))); ++c)
        cells[static_cast<std::size_t>(r) * side + c] = s;
  };
  for (int i = 1; i < n; ++i) {
    fill(0, i * room, n * room, i * room + wall, CellState::Occupied);
    fill(i * room, 0, i * room + wall, n * room, CellState::Occupied);
    for (int j = 0; j < n; ++j) {
      const bool last = (i == n - 1 && j == n - 1);
      const double w = last ? closed_door : door;
      const double o1 = j * room + at(rng), o2 = j * room + at(rng);
      fill(o1, i * room, o1 + w, i * room + wall, CellState::Free);  // horizontal wall
      fill(i * room, o2, i * room + wall, o2 + w, CellState::Free);  // vertical wall
    }
  }
  return OccupancyMap::from_cells(std::move(cells), side, side, res);
}

TEST(RouteOracle, EveryTestMapRoutesExactlyTheConnectedPairs) {
  for (const fs::path& yaml : test_maps()) {
    SCOPED_TRACE(yaml.string());
    const auto field = std::make_shared<const ClearanceMap>(OccupancyMap::load(yaml));
    check_map(field, server_config(3000), 40, yaml.parent_path().filename().string());
    // A sparse roadmap leaves most passages to the grid search: the fallback must be complete.
    check_map(field, server_config(100), 20, yaml.parent_path().filename().string() + " (100)");
  }
}

TEST(RouteOracle, DoorsATenthWiderThanTheRouteNeedsAreFound) {
  const PlannerConfig config = server_config(3000);
  const double need = 2.0 * config.required_clearance();
  // 4 x 4 rooms of 8 m; doors need + 0.1 m; the last wall's doors need - 0.1 m (closed).
  const auto field = std::make_shared<const ClearanceMap>(rooms(4, 8.0, need + 0.1, need - 0.1, 3));
  check_map(field, config, 60, "rooms with doors of need + 0.1 m");
  // One milestone: the start's and goal's grid links (BFS to it) and, in the closed room that
  // holds none, the whole-region grid search carry the routes; none may give up.
  check_map(field, server_config(1), 30, "rooms, 1 milestone");
}

TEST(RouteOracle, AHundredMetreFloorOfNarrowDoors) {
  const PlannerConfig config = server_config(3000);
  const double need = 2.0 * config.required_clearance();
  const auto field =
      std::make_shared<const ClearanceMap>(rooms(10, 10.0, need + 0.1, need - 0.1, 11));
  check_map(field, config, 30, "100 m floor, doors of need + 0.1 m");
}

}  // namespace
}  // namespace safenav::maps
