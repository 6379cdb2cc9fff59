// RoadmapPlanner: on every test map, routes between seeded random pairs are re-checked by code
// that shares nothing with the planner's checker (an inflated grid stamped from obstacle
// boundaries, segments rasterised at resolution/4, regions from a flood fill).

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <deque>
#include <thread>

#include "maps/roadmap_planner.hpp"
#include "test_support.hpp"

namespace safenav::maps {
namespace {

using testing::HasSubstr;

/// Independent collision model: a cell is blocked if its centre is closer than
/// required + resolution/2 to the centre of an occupied/unknown cell or of a cell just outside
/// the map (the documented contract of ClearanceMap and the planner).
class Oracle {
 public:
  Oracle(const OccupancyMap& map, double required) : map_(map) {
    const int w = map.width(), h = map.height();
    blocked_.assign(static_cast<std::size_t>(w) * h, 0);
    const double radius = (required + 0.5 * map.resolution()) / map.resolution();  // [cells]
    const int reach = static_cast<int>(std::ceil(radius));
    auto obstacle = [&](int c, int r) {
      return !map.contains(c, r) || map.at(c, r) != CellState::Free;
    };
    // Only obstacle cells next to a free cell can be nearest to a free cell: stamp from those.
    for (int r = -1; r <= h; ++r) {
      for (int c = -1; c <= w; ++c) {
        if (!obstacle(c, r)) continue;
        const bool boundary = (map.contains(c + 1, r) && !obstacle(c + 1, r)) ||
                              (map.contains(c - 1, r) && !obstacle(c - 1, r)) ||
                              (map.contains(c, r + 1) && !obstacle(c, r + 1)) ||
                              (map.contains(c, r - 1) && !obstacle(c, r - 1));
        if (map.contains(c, r)) blocked_[index(c, r)] = 1;
        if (!boundary) continue;
        for (int dr = -reach; dr <= reach; ++dr) {
          for (int dc = -reach; dc <= reach; ++dc) {
            if (dc * dc + dr * dr < radius * radius && map.contains(c + dc, r + dr)) {
              blocked_[index(c + dc, r + dr)] = 1;
            }
          }
        }
      }
    }
    // Regions: 4-connected flood fill of the unblocked cells.
    region_.assign(blocked_.size(), -1);
    int next = 0;
    for (int r = 0; r < h; ++r) {
      for (int c = 0; c < w; ++c) {
        if (blocked_[index(c, r)] || region_[index(c, r)] >= 0) continue;
        std::deque<std::pair<int, int>> todo{{c, r}};
        region_[index(c, r)] = next;
        while (!todo.empty()) {
          const auto [x, y] = todo.front();
          todo.pop_front();
          for (const auto& [nx, ny] : {std::pair{x + 1, y}, {x - 1, y}, {x, y + 1}, {x, y - 1}}) {
            if (map.contains(nx, ny) && !blocked_[index(nx, ny)] && region_[index(nx, ny)] < 0) {
              region_[index(nx, ny)] = next;
              todo.emplace_back(nx, ny);
            }
          }
        }
        ++next;
      }
    }
  }

  bool free_point(double x, double y) const {
    int c = 0, r = 0;
    return cell_of(x, y, &c, &r) && !blocked_[index(c, r)];
  }
  int region(double x, double y) const {
    int c = 0, r = 0;
    return cell_of(x, y, &c, &r) && !blocked_[index(c, r)] ? region_[index(c, r)] : -1;
  }
  /// Samples the segment every `step` [m] (resolution/4 by default); true if every sample is free.
  bool free_segment(Point2 a, Point2 b, Point2* bad, double step = 0.0) const {
    const double len = std::hypot(b.x - a.x, b.y - a.y);
    if (step <= 0.0) step = map_.resolution() / 4;
    const int steps = std::max(1, static_cast<int>(std::ceil(len / step)));
    for (int k = 0; k <= steps; ++k) {
      const double t = static_cast<double>(k) / steps;
      const Point2 p{a.x + t * (b.x - a.x), a.y + t * (b.y - a.y)};
      if (!free_point(p.x, p.y)) {
        *bad = p;
        return false;
      }
    }
    return true;
  }
  std::size_t free_cells() const {
    return static_cast<std::size_t>(std::count(blocked_.begin(), blocked_.end(), 0));
  }
  /// A random point in a random free cell.
  Point2 random_free(std::mt19937& rng) const {
    std::uniform_int_distribution<int> col(0, map_.width() - 1), row(0, map_.height() - 1);
    std::uniform_real_distribution<double> u(0.05, 0.95);
    for (;;) {
      const int c = col(rng), r = row(rng);
      if (!blocked_[index(c, r)]) {
        const Pose2 o = map_.origin();
        const double gx = (c + u(rng)) * map_.resolution(), gy = (r + u(rng)) * map_.resolution();
        return {o.x + std::cos(o.yaw) * gx - std::sin(o.yaw) * gy,
                o.y + std::sin(o.yaw) * gx + std::cos(o.yaw) * gy};
      }
    }
  }

 private:
  std::size_t index(int c, int r) const {
    return static_cast<std::size_t>(r) * static_cast<std::size_t>(map_.width()) +
           static_cast<std::size_t>(c);
  }
  bool cell_of(double x, double y, int* c, int* r) const {
    const Pose2 o = map_.origin();
    const double dx = x - o.x, dy = y - o.y;
    const double gx = (std::cos(o.yaw) * dx + std::sin(o.yaw) * dy) / map_.resolution();
    const double gy = (-std::sin(o.yaw) * dx + std::cos(o.yaw) * dy) / map_.resolution();
    if (!(gx >= 0 && gy >= 0 && gx < map_.width() && gy < map_.height())) return false;
    *c = static_cast<int>(gx);
    *r = static_cast<int>(gy);
    return true;
  }
  const OccupancyMap& map_;
  std::vector<std::uint8_t> blocked_;
  std::vector<int> region_;
};

/// Checks one Exact route against the oracle; returns a failure description or "".
std::string check_route(const Oracle& oracle, const PlanResult& res, Pose2 start, Pose2 goal) {
  if (res.waypoints.empty()) return "no waypoints";
  const Pose2 first = res.waypoints.front(), last = res.waypoints.back();
  if (std::hypot(first.x - start.x, first.y - start.y) > 1e-9) return "does not start at start";
  if (std::hypot(last.x - goal.x, last.y - goal.y) > 1e-9 || last.yaw != goal.yaw) {
    return "does not end at the goal pose";
  }
  double length = 0.0;
  for (std::size_t i = 0; i + 1 < res.waypoints.size(); ++i) {
    const Pose2 a = res.waypoints[i], b = res.waypoints[i + 1];
    Point2 bad;
    if (!oracle.free_segment({a.x, a.y}, {b.x, b.y}, &bad)) {
      return "segment " + std::to_string(i) + " collides at (" + std::to_string(bad.x) + ", " +
             std::to_string(bad.y) + ")";
    }
    if (std::abs(wrap_angle(a.yaw - std::atan2(b.y - a.y, b.x - a.x))) > 1e-9) {
      return "waypoint " + std::to_string(i) + " does not face the next one";
    }
    length += std::hypot(b.x - a.x, b.y - a.y);
  }
  if (std::abs(length - res.length) > 1e-6) return "reported length differs";
  return "";
}

PlannerConfig test_config(PlannerAlgorithm algorithm = PlannerAlgorithm::PRM) {
  PlannerConfig c;
  c.algorithm = algorithm;
  c.robot_radius = 0.20;  // TurtleBot-sized: the test maps are small indoor worlds
  c.z_safe = 0.10;
  c.margin = 0.03;
  c.milestones = 3000;
  c.query_time_limit = 30.0;  // generous: sanitizer builds are slow; never a timing assertion
  return c;
}

/// Plans between seeded random free pairs; every outcome must agree with the oracle.
void check_random_pairs(const OccupancyMap& map, const RoadmapPlanner& planner, unsigned seed,
                        int pairs, int* exact_out = nullptr, int* grid_out = nullptr) {
  const Oracle oracle(map, planner.config().required_clearance());
  if (oracle.free_cells() < 2) {
    GTEST_SKIP() << map.source() << ": no free cell keeps the required clearance";
  }
  std::mt19937 rng(seed);
  int exact = 0;
  for (int k = 0; k < pairs; ++k) {
    const Point2 s = oracle.random_free(rng), g = oracle.random_free(rng);
    const Pose2 start{s.x, s.y, 0.3}, goal{g.x, g.y, -1.2};
    SCOPED_TRACE(map.source().string() + " seed " + std::to_string(seed) + " pair " +
                 std::to_string(k) + ": (" + std::to_string(s.x) + ", " + std::to_string(s.y) +
                 ") -> (" + std::to_string(g.x) + ", " + std::to_string(g.y) + ")");
    const PlanResult res = planner.plan(start, goal);
    if (oracle.region(s.x, s.y) == oracle.region(g.x, g.y)) {
      ASSERT_EQ(res.status, PlanStatus::Exact) << res.message;
      ASSERT_EQ(check_route(oracle, res, start, goal), "");
      ++exact;
      if (grid_out) *grid_out += res.used_grid_fallback;
    } else {
      ASSERT_EQ(res.status, PlanStatus::Unreachable) << res.message;
      EXPECT_THAT(res.message, HasSubstr("not connected"));
      EXPECT_TRUE(res.waypoints.empty());
    }
  }
  if (exact_out) *exact_out = exact;
}

TEST(RoadmapPlannerShared, RoutesOnEveryMapAreCollisionFreeAndUnreachableIsDetected) {
  int maps_with_routes = 0;
  for (const auto& yaml : test::test_map_yamls()) {
    const OccupancyMap map = OccupancyMap::load(yaml);
    const RoadmapPlanner planner(map, test_config());
    ASSERT_EQ(planner.build_report().status, PlanStatus::Exact) << planner.build_report().message;
    int exact = 0;
    check_random_pairs(map, planner, 2026, 50, &exact);
    if (exact > 0) ++maps_with_routes;
  }
  EXPECT_GE(maps_with_routes, 7);
}

TEST(RoadmapPlannerShared, PrmStarAndLazyPrmRoutesAreCollisionFree) {
  // Willow's offices and the small house's rooms: many doors, narrow for a 0.33 m clearance.
  for (const char* name :
       {"willow_garage_2010/willow-2010-02-18-0.10.yaml", "aws_small_house/map.yaml"}) {
    const OccupancyMap map = OccupancyMap::load(test::test_map(name));
    for (const PlannerAlgorithm a : {PlannerAlgorithm::PRMstar, PlannerAlgorithm::LazyPRM}) {
      const RoadmapPlanner planner(map, test_config(a));
      check_random_pairs(map, planner, 99, 50);
    }
  }
}

/// 20 x 10 m map, res 0.1: a closed room (walls all round) in the right half.
OccupancyMap closed_room_map() {
  const int w = 200, h = 100;
  std::vector<CellState> cells(static_cast<std::size_t>(w) * h, CellState::Free);
  for (int r = 20; r <= 80; ++r) {
    for (int c = 120; c <= 180; ++c) {
      if (r == 20 || r == 80 || c == 120 || c == 180) {
        cells[static_cast<std::size_t>(r) * w + static_cast<std::size_t>(c)] = CellState::Occupied;
      }
    }
  }
  cells[static_cast<std::size_t>(50) * w + 50] = CellState::Unknown;
  cells[static_cast<std::size_t>(50) * w + 60] = CellState::Occupied;
  return OccupancyMap::from_cells(cells, w, h, 0.1);
}

TEST(RoadmapPlanner, StartInAClosedRoomIsUnreachable) {
  const OccupancyMap map = closed_room_map();
  const RoadmapPlanner planner(map, test_config());
  const PlanResult res = planner.plan({15.0, 5.0, 0.0}, {3.0, 8.0, 0.0});
  EXPECT_EQ(res.status, PlanStatus::Unreachable);
  EXPECT_THAT(res.message, HasSubstr("not connected"));
  // Inside the room itself routes work.
  const PlanResult inside = planner.plan({13.0, 3.0, 0.0}, {17.0, 7.0, 1.0});
  EXPECT_EQ(inside.status, PlanStatus::Exact) << inside.message;
}

TEST(RoadmapPlanner, InvalidStartAndGoalSayWhy) {
  const OccupancyMap map = closed_room_map();
  const RoadmapPlanner planner(map, test_config());
  const Pose2 ok{3.0, 3.0, 0.0};
  struct Case {
    Pose2 p;
    const char* why;
  };
  const Case cases[] = {
      {{6.05, 5.05, 0.0}, "inside an obstacle"},  // cell (60, 50)
      {{5.05, 5.05, 0.0}, "unknown"},             // cell (50, 50)
      {{-1.0, 5.0, 0.0}, "outside the map"},
      {{NAN, 5.0, 0.0}, "not a finite number"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.why);
    const PlanResult s = planner.plan(c.p, ok);
    EXPECT_EQ(s.status, PlanStatus::InvalidStart);
    EXPECT_THAT(s.message, HasSubstr("start"));
    EXPECT_THAT(s.message, HasSubstr(c.why));
    const PlanResult g = planner.plan(ok, c.p);
    EXPECT_EQ(g.status, PlanStatus::InvalidGoal);
    EXPECT_THAT(g.message, HasSubstr("goal"));
    EXPECT_THAT(g.message, HasSubstr(c.why));
  }
  // A goal closer to a wall than the route clearance is refused (a start there is planned
  // from: StartOffTheRouteCells... below).
  const PlanResult near_wall = planner.plan(ok, {12.15, 5.0, 0.0});  // cell next to the wall
  EXPECT_EQ(near_wall.status, PlanStatus::InvalidGoal);
  EXPECT_THAT(near_wall.message, HasSubstr("from the nearest obstacle"));
  EXPECT_THAT(near_wall.message, HasSubstr("needs 0.33 m"));
  EXPECT_EQ(planner.plan(ok, {4.0, 3.0, NAN}).status, PlanStatus::InvalidGoal);
}

TEST(RoadmapPlanner, StartInsideTheRouteMarginStepsStraightAwayFromTheObstacle) {
  // The controller keeps robot_radius + z_safe = 0.30 m, the route wants 0.33 m: a robot
  // 0.31 m from the room's wall (x = 12.05) must still get a route, starting where it stands.
  const OccupancyMap map = closed_room_map();
  const RoadmapPlanner planner(map, test_config());
  const Oracle oracle(map, planner.config().required_clearance());
  const Pose2 start{12.36, 5.0, 0.0}, goal{17.0, 7.0, 1.0};
  ASSERT_FALSE(oracle.free_point(start.x, start.y));  // inside the band: not route-valid itself
  const PlanResult res = planner.plan(start, goal);
  ASSERT_EQ(res.status, PlanStatus::Exact) << res.message;
  ASSERT_GE(res.waypoints.size(), 3u);
  EXPECT_DOUBLE_EQ(res.waypoints[0].x, start.x);
  EXPECT_DOUBLE_EQ(res.waypoints[0].y, start.y);
  // The first step is short and leads away from the wall, onto route-valid ground...
  const Pose2 step = res.waypoints[1];
  EXPECT_LE(std::hypot(step.x - start.x, step.y - start.y), 0.25);
  EXPECT_GT(step.x, start.x);
  EXPECT_TRUE(oracle.free_point(step.x, step.y));
  // ... from where the route is valid by the independent oracle.
  for (std::size_t i = 2; i < res.waypoints.size(); ++i) {
    Point2 bad{};
    const Pose2 a = res.waypoints[i - 1], b = res.waypoints[i];
    EXPECT_TRUE(oracle.free_segment({a.x, a.y}, {b.x, b.y}, &bad))
        << "segment " << i << " blocked at (" << bad.x << ", " << bad.y << ")";
  }
}

/// Distance [m] from (x, y) to the nearest blocking cell's centre, less half a cell, by brute
/// force over every cell (an oracle independent of the clearance field).
double brute_clearance(const OccupancyMap& map, double x, double y) {
  double best = INFINITY;
  const double h = map.resolution();
  for (int r = 0; r < map.height(); ++r) {
    for (int c = 0; c < map.width(); ++c) {
      if (map.at(c, r) == CellState::Free) continue;
      best = std::min(best, std::hypot((c + 0.5) * h - x, (r + 0.5) * h - y) - 0.5 * h);
    }
  }
  return best;
}

TEST(RoadmapPlanner, StartOffTheRouteCellsEscapesWithoutGettingNearerAnObstacle) {
  // On the real base the pose estimate drifts: a re-plan may start anywhere in free space,
  // even closer to a mapped wall than robot_radius + z_safe. It must be planned from (never
  // refused): the route starts where the robot stands and leads onto the route-valid cells
  // without getting nearer any obstacle than the start is.
  const OccupancyMap map = closed_room_map();
  const RoadmapPlanner planner(map, test_config());
  const Oracle oracle(map, planner.config().required_clearance());
  const double h = map.resolution();
  const Pose2 goal{17.0, 7.0, 1.0};
  for (const Pose2 start : {Pose2{12.15, 5.0, 0.0}, Pose2{12.2, 5.0, 0.0}, Pose2{12.25, 2.2, 0.0},
                            Pose2{17.85, 7.85, 0.0}}) {
    SCOPED_TRACE(::testing::Message() << "start " << start.x << ", " << start.y);
    ASSERT_FALSE(oracle.free_point(start.x, start.y));
    const PlanResult res = planner.plan(start, goal);
    ASSERT_EQ(res.status, PlanStatus::Exact) << res.message;
    EXPECT_DOUBLE_EQ(res.waypoints[0].x, start.x);
    EXPECT_DOUBLE_EQ(res.waypoints[0].y, start.y);
    const double floor = brute_clearance(map, start.x, start.y) - h;  // a cell of discretisation
    std::size_t first_valid = 0;
    while (first_valid < res.waypoints.size() &&
           !oracle.free_point(res.waypoints[first_valid].x, res.waypoints[first_valid].y)) {
      ++first_valid;
    }
    ASSERT_LT(first_valid, res.waypoints.size()) << "the route never reaches the route cells";
    double escape_length = 0.0;
    for (std::size_t i = 1; i <= first_valid; ++i) {
      const Pose2 a = res.waypoints[i - 1], b = res.waypoints[i];
      escape_length += std::hypot(b.x - a.x, b.y - a.y);
      for (int k = 0; k <= 20; ++k) {
        const double u = k / 20.0;
        EXPECT_GE(brute_clearance(map, a.x + u * (b.x - a.x), a.y + u * (b.y - a.y)), floor)
            << "escape segment " << i << " nears an obstacle";
      }
    }
    EXPECT_LE(escape_length, 0.6);  // 0.33 m of clearance to gain: a short way out
    for (std::size_t i = first_valid + 1; i < res.waypoints.size(); ++i) {
      Point2 bad{};
      const Pose2 a = res.waypoints[i - 1], b = res.waypoints[i];
      EXPECT_TRUE(oracle.free_segment({a.x, a.y}, {b.x, b.y}, &bad))
          << "segment " << i << " blocked at (" << bad.x << ", " << bad.y << ")";
    }
  }
  // Beside the room's wall but the goal outside: "not connected", not a bad start.
  EXPECT_EQ(planner.plan({12.15, 5.0, 0.0}, {3.0, 3.0, 0.0}).status, PlanStatus::Unreachable);
  // In a blocking cell it is still a fault.
  EXPECT_EQ(planner.plan({12.05, 5.0, 0.0}, goal).status, PlanStatus::InvalidStart);
}

TEST(RoadmapPlanner, ConfigErrorsNameTheField) {
  const OccupancyMap map = closed_room_map();
  PlannerConfig c = test_config();
  c.z_safe = -0.1;
  try {
    RoadmapPlanner p(map, c);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("z_safe = -0.1 m is invalid: must be finite and >= 0"));
  }
  c = test_config();
  c.milestones = 0;
  EXPECT_THROW(RoadmapPlanner(map, c), std::invalid_argument);
  c = test_config();
  c.robot_radius = NAN;
  EXPECT_THROW(RoadmapPlanner(map, c), std::invalid_argument);
  c = test_config();
  c.grid_search_cells = -1;  // 0 means "no bound" (the complete fallback)
  try {
    RoadmapPlanner p(map, c);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("grid_search_cells = -1 cells is invalid"));
  }
}

TEST(RoadmapPlanner, SameSeedSameRoadmap) {
  const OccupancyMap map = closed_room_map();
  PlannerConfig c = test_config();
  c.milestones = 500;
  const RoadmapPlanner a(map, c), b(map, c);
  c.seed = 2;
  const RoadmapPlanner other(map, c);
  const auto ma = a.milestones(), mb = b.milestones(), mo = other.milestones();
  ASSERT_EQ(ma.size(), 500u);
  ASSERT_EQ(ma.size(), mb.size());
  bool same = true, differs = false;
  for (std::size_t i = 0; i < ma.size(); ++i) {
    same = same && ma[i].x == mb[i].x && ma[i].y == mb[i].y;
    differs = differs || ma[i].x != mo[i].x;
  }
  EXPECT_TRUE(same);
  EXPECT_TRUE(differs);
  for (const Point2& m : ma) EXPECT_TRUE(a.is_valid(m.x, m.y));
}

TEST(RoadmapPlanner, StopTokenCancelsBuildAndQuery) {
  const OccupancyMap map = closed_room_map();
  std::stop_source stopped;
  stopped.request_stop();
  const RoadmapPlanner cancelled(map, test_config(), stopped.get_token());
  EXPECT_EQ(cancelled.build_report().status, PlanStatus::Cancelled);
  EXPECT_EQ(cancelled.plan({3.0, 3.0, 0.0}, {8.0, 8.0, 0.0}).status, PlanStatus::Cancelled);

  const RoadmapPlanner planner(map, test_config());
  EXPECT_EQ(planner.plan({3.0, 3.0, 0.0}, {8.0, 8.0, 0.0}, stopped.get_token()).status,
            PlanStatus::Cancelled);

  // Stop a build that would otherwise run for minutes, from another thread.
  PlannerConfig big = test_config();
  big.milestones = 5'000'000;
  big.build_time_limit = 600.0;
  std::stop_source source;
  std::atomic<bool> started{false};
  std::thread stopper([&] {
    while (!started.load()) std::this_thread::yield();
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    source.request_stop();
  });
  started = true;
  const RoadmapPlanner stopped_midway(map, big, source.get_token());
  stopper.join();
  EXPECT_EQ(stopped_midway.build_report().status, PlanStatus::Cancelled);
  EXPECT_LT(stopped_midway.build_report().milestones, 5'000'000u);
}

TEST(RoadmapPlanner, BuildTimeLimitGivesTimeoutAndAUsableRoadmap) {
  const OccupancyMap map = closed_room_map();
  PlannerConfig c = test_config();
  c.milestones = 5'000'000;
  c.build_time_limit = 0.05;
  const RoadmapPlanner planner(map, c);
  EXPECT_EQ(planner.build_report().status, PlanStatus::Timeout);
  EXPECT_THAT(planner.build_report().message, HasSubstr("build_time_limit"));
  EXPECT_EQ(planner.plan({3.0, 3.0, 0.0}, {9.0, 8.0, 0.0}).status, PlanStatus::Exact);
}

TEST(RoadmapPlanner, ConcurrentQueriesOnOnePlanner) {
  const OccupancyMap map =
      OccupancyMap::load(test::test_map("willow_garage_2010/willow-2010-02-18-0.10.yaml"));
  // LazyPRM: the threads check and cache edges concurrently.
  const PlannerConfig config = test_config(PlannerAlgorithm::LazyPRM);
  const RoadmapPlanner planner(map, config);
  const Oracle oracle(map, config.required_clearance());
  auto pairs_of = [&](int t) {
    std::mt19937 rng(100 + static_cast<unsigned>(t));
    std::vector<std::pair<Pose2, Pose2>> pairs;
    for (int k = 0; k < 25; ++k) {
      const Point2 s = oracle.random_free(rng), g = oracle.random_free(rng);
      pairs.push_back({{s.x, s.y, 0.0}, {g.x, g.y, 0.0}});
    }
    return pairs;
  };
  std::vector<std::thread> threads;
  std::vector<int> failures(4, 0);
  std::vector<std::vector<PlanResult>> results(4);
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      for (const auto& [s, g] : pairs_of(t)) {
        const PlanResult res = planner.plan(s, g);
        const bool same = oracle.region(s.x, s.y) == oracle.region(g.x, g.y);
        if (same ? (res.status != PlanStatus::Exact || !check_route(oracle, res, s, g).empty())
                 : res.status != PlanStatus::Unreachable) {
          ++failures[static_cast<std::size_t>(t)];
        }
        results[static_cast<std::size_t>(t)].push_back(res);
      }
    });
  }
  for (auto& th : threads) th.join();
  EXPECT_EQ(failures, std::vector<int>(4, 0));
  // The same routes as one planner answering alone, in sequence (repeatability under threads).
  const RoadmapPlanner alone(map, config);
  for (int t = 0; t < 4; ++t) {
    const auto pairs = pairs_of(t);
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      const PlanResult& got = results[static_cast<std::size_t>(t)][k];
      const PlanResult want = alone.plan(pairs[k].first, pairs[k].second);
      ASSERT_EQ(got.status, want.status) << "thread " << t << " query " << k;
      ASSERT_EQ(got.waypoints.size(), want.waypoints.size()) << "thread " << t << " query " << k;
      for (std::size_t i = 0; i < got.waypoints.size(); ++i) {
        EXPECT_EQ(got.waypoints[i].x, want.waypoints[i].x);
        EXPECT_EQ(got.waypoints[i].y, want.waypoints[i].y);
      }
    }
  }
}

TEST(RoadmapPlanner, NoFreeSpaceAtAllIsReported) {
  const OccupancyMap map =
      OccupancyMap::from_cells(std::vector<CellState>(100, CellState::Free), 10, 10, 0.05);
  const RoadmapPlanner planner(map, test_config());  // 0.5 m wide map, needs 0.33 m each side
  EXPECT_THAT(planner.build_report().message, HasSubstr("no free space"));
  EXPECT_EQ(planner.plan({0.25, 0.25, 0.0}, {0.3, 0.3, 0.0}).status, PlanStatus::InvalidStart);
}

/// 10 x 10 m, res 0.1: a U-shaped corridor 1.2 m wide (left leg, bottom, right leg) in rock.
/// No point sees both the top of the left leg and the top of the right leg.
OccupancyMap u_corridor_map() {
  const int w = 100, h = 100;
  std::vector<CellState> cells(static_cast<std::size_t>(w) * h, CellState::Occupied);
  auto open = [&](int c0, int c1, int r0, int r1) {
    for (int r = r0; r < r1; ++r) {
      for (int c = c0; c < c1; ++c) cells[static_cast<std::size_t>(r) * w + c] = CellState::Free;
    }
  };
  open(10, 22, 10, 90);  // left leg, x in [1.0, 2.2) m
  open(10, 90, 10, 22);  // bottom
  open(78, 90, 10, 90);  // right leg, x in [7.8, 9.0) m
  return OccupancyMap::from_cells(cells, w, h, 0.1);
}

TEST(RoadmapPlanner, SameSeedSameRoutesInAnyQueryOrder) {
  const OccupancyMap map =
      OccupancyMap::load(test::test_map("willow_garage_2010/willow-2010-02-18-0.10.yaml"));
  // LazyPRM too: b has learnt other edges first (its cache differs), and its queries run in the
  // opposite order, yet every route must be bit-identical.
  for (const PlannerAlgorithm algorithm :
       {PlannerAlgorithm::PRMstar, PlannerAlgorithm::PRM, PlannerAlgorithm::LazyPRM}) {
    const PlannerConfig c = test_config(algorithm);
    const RoadmapPlanner a(map, c), b(map, c);
    const Oracle oracle(map, c.required_clearance());
    std::mt19937 rng(31);
    std::vector<std::pair<Pose2, Pose2>> pairs;
    for (int k = 0; k < 30; ++k) {
      const Point2 s = oracle.random_free(rng), g = oracle.random_free(rng);
      pairs.push_back({{s.x, s.y, 0.0}, {g.x, g.y, 0.5}});
    }
    std::mt19937 other(32);
    for (int k = 0; k < 20; ++k) {
      const Point2 s = oracle.random_free(other), g = oracle.random_free(other);
      b.plan({s.x, s.y, 0.0}, {g.x, g.y, 0.0});
    }
    std::vector<PlanResult> from_a, from_b(pairs.size());
    for (const auto& [s, g] : pairs) from_a.push_back(a.plan(s, g));
    for (std::size_t k = pairs.size(); k-- > 0;)
      from_b[k] = b.plan(pairs[k].first, pairs[k].second);
    int routes = 0;
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      SCOPED_TRACE("algorithm " + std::to_string(static_cast<int>(algorithm)) + " pair " +
                   std::to_string(k));
      ASSERT_EQ(from_a[k].status, from_b[k].status);
      ASSERT_EQ(from_a[k].waypoints.size(), from_b[k].waypoints.size());
      for (std::size_t i = 0; i < from_a[k].waypoints.size(); ++i) {
        EXPECT_EQ(from_a[k].waypoints[i].x, from_b[k].waypoints[i].x);
        EXPECT_EQ(from_a[k].waypoints[i].y, from_b[k].waypoints[i].y);
        EXPECT_EQ(from_a[k].waypoints[i].yaw, from_b[k].waypoints[i].yaw);
      }
      routes += from_a[k].waypoints.size() > 2;  // went through the roadmap and the simplifier
    }
    EXPECT_GE(routes, 10);
  }
}

// LazyPRM's valid edges are PRM's (same samples, same k-nearest candidates; PRM keeps the valid
// ones), and its search ignores an edge known invalid whether it learnt that at build (such edges
// are left out of its search adjacency: those its build checked or found invalid at a glance) or
// in a query. So with the same seed its routes must be PRM's, bit for bit, cold and warm: an
// oracle for dropping edges from the search, built by a planner that checks every edge.
TEST(RoadmapPlanner, LazyPrmGivesPrmsRoutesWhateverItKnowsOfItsEdges) {
  const OccupancyMap map =
      OccupancyMap::load(test::test_map("willow_garage_2010/willow-2010-02-18-0.10.yaml"));
  const RoadmapPlanner prm(map, test_config(PlannerAlgorithm::PRM));
  const RoadmapPlanner lazy(map, test_config(PlannerAlgorithm::LazyPRM));
  const BuildReport& report = lazy.build_report();
  SCOPED_TRACE(report.message);
  // The build did drop edges from the search: some found invalid at a glance, and every edge it
  // reports invalid is invalid by the exact segment check.
  EXPECT_GT(report.build_sampled_invalid, 100u);
  std::size_t invalid = 0, unchecked = 0;
  for (const RoadmapEdge& e : lazy.edges()) {
    if (e.validity == EdgeValidity::Invalid) {
      ++invalid;
      ASSERT_FALSE(lazy.is_valid_segment(e.a, e.b));
    }
    unchecked += e.validity == EdgeValidity::Unchecked;
  }
  EXPECT_GE(invalid, report.build_sampled_invalid);
  EXPECT_EQ(unchecked, report.unchecked_edges);
  EXPECT_EQ(lazy.edges().size(), report.edges);  // dropped from the search, not from the roadmap
  EXPECT_GT(report.edges, prm.build_report().edges);

  const Oracle oracle(map, test_config().required_clearance());
  const unsigned seed = 41;
  std::mt19937 rng(seed);
  int through_roadmap = 0;
  for (int pass = 0; pass < 2; ++pass) {  // cold, then warm (the same pairs again)
    rng.seed(seed);
    for (int k = 0; k < 40; ++k) {
      const Point2 s = oracle.random_free(rng), g = oracle.random_free(rng);
      SCOPED_TRACE("seed " + std::to_string(seed) + " pass " + std::to_string(pass) + " pair " +
                   std::to_string(k));
      const PlanResult a = prm.plan({s.x, s.y, 0.0}, {g.x, g.y, 0.3});
      const PlanResult b = lazy.plan({s.x, s.y, 0.0}, {g.x, g.y, 0.3});
      ASSERT_EQ(a.status, b.status) << b.message;
      ASSERT_EQ(a.waypoints.size(), b.waypoints.size());
      for (std::size_t i = 0; i < a.waypoints.size(); ++i) {
        EXPECT_EQ(a.waypoints[i].x, b.waypoints[i].x);
        EXPECT_EQ(a.waypoints[i].y, b.waypoints[i].y);
        EXPECT_EQ(a.waypoints[i].yaw, b.waypoints[i].yaw);
      }
      through_roadmap += pass == 0 && a.waypoints.size() > 2 && !a.used_grid_fallback;
    }
  }
  EXPECT_GE(through_roadmap, 15);
}

/// What the edges' learnt states say, against the oracle: a valid edge must be free by it; an
/// invalid one must be invalid by the planner's own segment check (the cache stores that check's
/// answer) and is counted as `confirmed` if the oracle, sampling every res/64, also finds it
/// blocked (the planner's cell traversal also rejects segments that merely clip a blocked
/// cell's corner, which sampling can miss).
struct EdgeTally {
  std::size_t unchecked{0}, invalid{0}, confirmed{0};
};
void tally_edges(const Oracle& oracle, const RoadmapPlanner& planner, double resolution,
                 EdgeTally* tally) {
  for (const RoadmapEdge& e : planner.edges()) {
    Point2 bad{};
    if (e.validity == EdgeValidity::Valid) {
      ASSERT_TRUE(oracle.free_segment(e.a, e.b, &bad)) << "blocked at " << bad.x << ", " << bad.y;
    } else if (e.validity == EdgeValidity::Invalid) {
      ASSERT_FALSE(planner.is_valid_segment(e.a, e.b));
      ++tally->invalid;
      tally->confirmed += !oracle.free_segment(e.a, e.b, &bad, resolution / 64);
    } else {
      ++tally->unchecked;
    }
  }
}

TEST(RoadmapPlannerShared, LazyPrmOnEveryMapJoinsItsPiecesAndLearnsEdgesCorrectly) {
  EdgeTally before, after;
  int maps_with_routes = 0, routes = 0, grid = 0;
  for (const auto& yaml : test::test_map_yamls()) {
    const OccupancyMap map = OccupancyMap::load(yaml);
    const RoadmapPlanner planner(map, test_config(PlannerAlgorithm::LazyPRM));
    SCOPED_TRACE(yaml.string() + ": " + planner.build_report().message);
    ASSERT_EQ(planner.build_report().status, PlanStatus::Exact);
    EXPECT_EQ(planner.build_report().split_regions, 0u);
    const Oracle oracle(map, planner.config().required_clearance());
    for (const RoadmapEdge& e : planner.edges()) {
      before.unchecked += e.validity == EdgeValidity::Unchecked;
    }
    int exact = 0;
    check_random_pairs(map, planner, 2027, 50, &exact, &grid);
    maps_with_routes += exact > 0;
    routes += exact;
    tally_edges(oracle, planner, map.resolution(), &after);
  }
  EXPECT_GE(maps_with_routes, 7);
  // The roadmap answers, not the grid search (a split valid subgraph would leave it to the grid).
  EXPECT_LE(grid, routes / 100) << routes << " routes";
  // Lazy indeed: the build left edges unchecked, and the queries checked some of them.
  EXPECT_GT(before.unchecked, 1000u);
  EXPECT_LT(after.unchecked, before.unchecked);
  EXPECT_GE(after.confirmed, after.invalid * 99 / 100) << after.invalid << " invalid edges";
}

TEST(RoadmapPlanner, PiecesOfOneFreeRegionAreJoinedAtBuild) {
  for (const auto& yaml : test::test_map_yamls()) {
    const OccupancyMap map = OccupancyMap::load(yaml);
    const RoadmapPlanner planner(map, test_config());
    SCOPED_TRACE(yaml.string() + ": " + planner.build_report().message);
    EXPECT_EQ(planner.build_report().split_regions, 0u);
    for (const Point2& m : planner.milestones()) ASSERT_TRUE(planner.is_valid(m.x, m.y));
  }
}

TEST(RoadmapPlanner, GoalThatSeesNoMilestoneIsLinkedByTheGridWithinItsBudget) {
  const OccupancyMap map = u_corridor_map();
  PlannerConfig c = test_config();
  c.milestones = 1;  // one milestone cannot see both ends of the U
  const Pose2 start{1.6, 8.5, 0.0}, goal{8.4, 8.5, 1.0};
  const Oracle oracle(map, c.required_clearance());
  ASSERT_EQ(oracle.region(start.x, start.y), oracle.region(goal.x, goal.y));
  const RoadmapPlanner planner(map, c);
  const PlanResult res = planner.plan(start, goal);
  ASSERT_EQ(res.status, PlanStatus::Exact) << res.message;
  EXPECT_TRUE(res.used_grid_fallback);
  EXPECT_EQ(check_route(oracle, res, start, goal), "");

  c.grid_search_cells = 1;
  const RoadmapPlanner starved(map, c);
  const PlanResult out = starved.plan(start, goal);
  EXPECT_EQ(out.status, PlanStatus::Timeout);
  EXPECT_THAT(out.message, HasSubstr("grid_search_cells = 1"));
  EXPECT_TRUE(out.waypoints.empty());
}

/// 16 x 8 m, res 0.1: room A (x < 7.5 m) and room B (8.0 .. 12.0 m) split by a 0.5 m wall with a
/// 1 m door at y in [6, 7) m; room C (x > 12.2 m) is walled off from B without a door.
OccupancyMap three_rooms_map() {
  const int w = 160, h = 80;
  std::vector<CellState> cells(static_cast<std::size_t>(w) * h, CellState::Free);
  for (int r = 0; r < h; ++r) {
    for (int c = 0; c < w; ++c) {
      const bool wall_ab = c >= 75 && c < 80 && !(r >= 60 && r < 70);
      if (wall_ab || c == 120 || c == 121) {
        cells[static_cast<std::size_t>(r) * w + static_cast<std::size_t>(c)] = CellState::Occupied;
      }
    }
  }
  return OccupancyMap::from_cells(cells, w, h, 0.1);
}

TEST(RoadmapPlanner, LazyPrmJoinsRoomsWhoseUncheckedEdgesCrossTheWall) {
  const OccupancyMap map = three_rooms_map();
  const Pose2 start{2.0, 1.5, 0.0}, goal{10.0, 1.5, 0.5};
  int through_wall = 0, unchecked_through_wall = 0;
  for (unsigned seed = 1; seed <= 20; ++seed) {
    PlannerConfig c = test_config(PlannerAlgorithm::LazyPRM);
    c.seed = seed;
    c.milestones = 24;  // sparse: k-nearest edges reach across the wall, few pass the door
    // Far too few cells for a grid route from room to room: the roadmap must carry the query.
    c.grid_search_cells = 300;
    const Oracle oracle(map, c.required_clearance());
    ASSERT_EQ(oracle.region(start.x, start.y), oracle.region(goal.x, goal.y));
    const RoadmapPlanner planner(map, c);
    SCOPED_TRACE("seed " + std::to_string(seed) + ": " + planner.build_report().message);
    // The premise: the lazy roadmap's edges run straight through the wall.
    for (const RoadmapEdge& e : planner.edges()) {
      Point2 bad{};
      if (e.a.x < 12.0 && e.b.x < 12.0 && (e.a.x < 7.75) != (e.b.x < 7.75) &&
          !oracle.free_segment(e.a, e.b, &bad)) {
        ++through_wall;
        unchecked_through_wall += e.validity == EdgeValidity::Unchecked;
        EXPECT_NE(e.validity, EdgeValidity::Valid);
      }
    }
    EXPECT_EQ(planner.build_report().split_regions, 0u);
    const PlanResult res = planner.plan(start, goal);
    ASSERT_EQ(res.status, PlanStatus::Exact) << res.message;
    EXPECT_FALSE(res.used_grid_fallback);
    EXPECT_EQ(check_route(oracle, res, start, goal), "");
    // Room C has no door: unreachable, whatever the unchecked edges through its wall suggest.
    const PlanResult none = planner.plan(start, {14.0, 4.0, 0.0});
    EXPECT_EQ(none.status, PlanStatus::Unreachable);
    EXPECT_THAT(none.message, HasSubstr("not connected"));
  }
  EXPECT_GT(through_wall, 200);  // 20 roadmaps
  // The build's 7-cell look marks most through-wall edges invalid; those crossing the wall near
  // an end stay unchecked, for the queries to check (23 on these 20 roadmaps).
  EXPECT_GT(unchecked_through_wall, 10);
  EXPECT_LT(unchecked_through_wall, through_wall / 4);
}

/// 12 x 8 m room (res 0.1) with a 2 x 2 m box in the middle: two ways round it.
OccupancyMap box_room_map() {
  const int w = 120, h = 80;
  std::vector<CellState> cells(static_cast<std::size_t>(w) * h, CellState::Free);
  for (int r = 0; r < h; ++r) {
    for (int c = 0; c < w; ++c) {
      const bool wall = r == 0 || c == 0 || r == h - 1 || c == w - 1;
      const bool box = c >= 50 && c < 70 && r >= 30 && r < 50;
      if (wall || box) cells[static_cast<std::size_t>(r) * w + c] = CellState::Occupied;
    }
  }
  return OccupancyMap::from_cells(cells, w, h, 0.1);
}

/// Signed side [m] on which the route passes the box at x = 6 (> 0: above it).
double side_at_box(const PlanResult& res) {
  for (std::size_t i = 1; i < res.waypoints.size(); ++i) {
    const Pose2 a = res.waypoints[i - 1], b = res.waypoints[i];
    if ((a.x - 6.0) * (b.x - 6.0) <= 0.0 && a.x != b.x) {
      return a.y + (6.0 - a.x) / (b.x - a.x) * (b.y - a.y) - 4.0;
    }
  }
  return 0.0;
}

TEST(RoadmapPlanner, AvoidZoneSendsTheRouteRoundTheOtherSide) {
  // The recovery's "try the other side": a re-plan with the stall spot's edges left out (or
  // made dear) goes round the box the other way; a zone nothing avoids changes nothing.
  const OccupancyMap map = box_room_map();
  const RoadmapPlanner planner(map, test_config());
  const Oracle oracle(map, planner.config().required_clearance());
  const Pose2 start{1.5, 4.0, 0.0}, goal{10.5, 4.2, 0.0};
  const PlanResult plain = planner.plan(start, goal);
  ASSERT_EQ(plain.status, PlanStatus::Exact) << plain.message;
  const double side = side_at_box(plain);
  ASSERT_GT(std::abs(side), 1.0) << "the plain route must pass beside the box";
  // The stall spot: where the plain route passes the box.
  const Point2 spot{6.0, 4.0 + side};
  for (const double penalty : {double{INFINITY}, 20.0}) {
    SCOPED_TRACE(::testing::Message() << "penalty " << penalty);
    const PlanResult other = planner.plan(start, goal, AvoidZone{spot, 0.8, penalty});
    ASSERT_EQ(other.status, PlanStatus::Exact) << other.message;
    EXPECT_LT(side_at_box(other) * side, 0.0) << "still on the stalled side";
    for (std::size_t i = 1; i < other.waypoints.size(); ++i) {
      Point2 bad{};
      const Pose2 a = other.waypoints[i - 1], b = other.waypoints[i];
      EXPECT_TRUE(oracle.free_segment({a.x, a.y}, {b.x, b.y}, &bad))
          << "segment " << i << " blocked at (" << bad.x << ", " << bad.y << ")";
    }
  }
  // A zone covering the goal itself cannot be avoided: the route is still found.
  const PlanResult through = planner.plan(start, goal, AvoidZone{{10.5, 4.2}, 1.0, INFINITY});
  EXPECT_EQ(through.status, PlanStatus::Exact) << through.message;
  // An inactive zone is the plain query.
  const PlanResult none = planner.plan(start, goal, AvoidZone{spot, 0.0, INFINITY});
  ASSERT_EQ(none.waypoints.size(), plain.waypoints.size());
  for (std::size_t i = 0; i < none.waypoints.size(); ++i) {
    EXPECT_DOUBLE_EQ(none.waypoints[i].x, plain.waypoints[i].x);
    EXPECT_DOUBLE_EQ(none.waypoints[i].y, plain.waypoints[i].y);
  }
}

}  // namespace
}  // namespace safenav::maps
