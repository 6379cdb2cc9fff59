// Zones on the robot (issue #19 item 2): the Navigator caps the speed in speed zones (stepped
// alone, then closed loop on the simulated real base: 50 ms delay, lag, drifting odometry, late
// laser), and the planner thread routes a robot standing in a keepout zone out of it first.

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <string>
#include <thread>

#include "maps/default_map.hpp"
#include "maps/roadmap_planner.hpp"
#include "maps/zone_mask.hpp"
#include "server/mission/mission.hpp"
#include "server/nav/navigator.hpp"
#include "server/nav/planner_worker.hpp"
#include "server/runtime/devices.hpp"
#include "tests/server/base_state_stub.hpp"

namespace safenav::server {
namespace {

/// A raw-mode mask on `frame` ({x, y} -> value): the map_server YAML and a P5 image.
template <class Value>
maps::ZoneMask mask_on(const maps::GridFrame& frame, maps::ZoneFilterInfo info, Value value) {
  std::string pgm =
      "P5\n" + std::to_string(frame.width) + " " + std::to_string(frame.height) + "\n255\n";
  for (int r = 0; r < frame.height; ++r) {
    const int row = frame.height - 1 - r;  // image top row = largest y
    for (int col = 0; col < frame.width; ++col) {
      const maps::Point2 c = frame.grid_to_world(col + 0.5, row + 0.5);
      pgm.push_back(static_cast<char>(value(c.x, c.y)));
    }
  }
  const std::string yaml =
      "image: m.pgm\nmode: raw\nresolution: " + std::to_string(frame.resolution) + "\norigin: [" +
      std::to_string(frame.origin.x) + ", " + std::to_string(frame.origin.y) +
      ", 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";
  const std::span<const std::uint8_t> bytes(reinterpret_cast<const std::uint8_t*>(pgm.data()),
                                            pgm.size());
  return maps::ZoneMask::parse(yaml, bytes, info, "m.yaml");
}

constexpr maps::ZoneFilterInfo kSpeedMps{maps::ZoneFilterType::SpeedAbsolute, 0.0, 0.01};

TEST(ZoneSpeed, NavigatorCommandsNoMoreThanTheZonesLimit) {
  // A 20 x 20 m speed zone of 0.25 m/s around a straight 8 m drive in open space.
  maps::GridFrame frame;
  frame.width = frame.height = 200;
  frame.resolution = 0.1;
  frame.origin = {-10.0, -10.0, 0.0};
  const maps::ZoneSet zones({mask_on(frame, kSpeedMps, [](double, double) { return 25; })});
  for (const bool with_zones : {false, true}) {
    ServerParams params;
    Navigator nav(params, NavigatorConfig{});
    nav.set_zones(with_zones ? &zones : nullptr);
    TelemetryFrame f;
    double t = 100.0, fastest = 0.0;
    Pose2 pose{0.0, 0.0, 0.0};
    Twist2 v{};
    std::uint64_t seq = 1;
    auto scan_at = [&](double now) {
      hardware::LaserScan s;
      s.sequence = seq++;
      s.stamp = now - 0.025;
      s.scan_period = 0.025;
      s.angle_min = -2.0;
      s.angle_increment = 4.0 / 400;
      s.range_min = 0.02;
      s.range_max = 30.0;
      s.ranges.assign(401, std::numeric_limits<float>::infinity());
      return s;
    };
    NavCommand goal;
    goal.op = NavOp::Goal;
    goal.pose = {8.0, 0.0, 0.0};
    nav.handle(goal, t);
    PlanRequest r;
    ASSERT_TRUE(nav.take_plan_request(&r));
    PlanOutcome o;
    o.id = r.id;
    o.status = PlanOutcomeStatus::Ok;
    o.count = 2;
    o.waypoints[0] = r.start;
    o.waypoints[1] = r.goal;
    nav.on_plan_outcome(o, t);
    for (int i = 0; i < 400; ++i) {
      t += 0.025;
      const auto scan = scan_at(t);
      hardware::BaseState base = testing::base_at(pose, t);
      base.velocity = v;
      v = nav.step(t, base, &scan, &f);
      pose.x += v.v * 0.025;  // an ideal base along x
      fastest = std::max(fastest, v.v);
    }
    if (with_zones) {
      EXPECT_LE(fastest, 0.25 + 1e-9);
      EXPECT_GT(fastest, 0.2) << "the robot hardly moved";
      EXPECT_DOUBLE_EQ(nav.zone_speed_limit(), 0.25);
    } else {
      EXPECT_GT(fastest, 0.4) << "without the zone the test would not show a cap";
    }
  }
}

/// True speed [m/s] at each trace sample (centred difference of the true poses).
std::vector<double> true_speeds(const OfflineTrace& trace) {
  std::vector<double> v(trace.samples.size(), 0.0);
  for (std::size_t i = 2; i + 2 < trace.samples.size(); ++i) {
    const auto& a = trace.samples[i - 2];
    const auto& b = trace.samples[i + 2];
    v[i] = std::hypot(b.pose.x - a.pose.x, b.pose.y - a.pose.y) / (b.t - a.t);
  }
  return v;
}

TEST(ZoneSpeed, SimulatedRealBaseKeepsTheLimitInsideTheZone) {
  // The bundled depot; a goal the planner reaches from the default start; a 0.3 m/s zone over
  // the middle third of the straight line between them (the route runs through it).
  const auto map = maps::OccupancyMap::load(maps::default_map_yaml());
  const maps::ClearanceMap clearance(map);
  const Pose2 start = most_open_pose(clearance);
  OfflineOptions options;  // the simulated real base (ideal_sim false)
  const maps::RoadmapPlanner planner(map, planner_config(options.params, 1));
  Pose2 goal{};
  maps::PlanResult route;
  for (double d = 6.0; d >= 3.0 && route.status != maps::PlanStatus::Exact; d -= 0.5) {
    for (double a = 0.0; a < 6.28 && route.status != maps::PlanStatus::Exact; a += 0.4) {
      goal = {start.x + d * std::cos(a), start.y + d * std::sin(a), a};
      route = planner.plan(start, goal);
      if (route.status == maps::PlanStatus::Exact && route.length > 1.3 * d) {
        route.status = maps::PlanStatus::NotFound;  // wants a nearly straight route
      }
    }
  }
  ASSERT_EQ(route.status, maps::PlanStatus::Exact);
  const double limit = 0.3;
  // Zone: every cell within 1.5 m of the middle of the route's length.
  const double mx = 0.5 * (start.x + goal.x), my = 0.5 * (start.y + goal.y);
  const double zone_radius = 1.0;
  auto in_zone = [&](double x, double y) { return std::hypot(x - mx, y - my) <= zone_radius; };
  auto zones = std::make_shared<const maps::ZoneSet>(std::vector<maps::ZoneMask>{
      mask_on(map.frame(), kSpeedMps, [&](double x, double y) { return in_zone(x, y) ? 30 : 0; })});

  Mission mission;
  mission.timeout = 120;
  mission.initial_pose = start;
  MissionStep step;
  step.goal = goal;
  step.timeout = 100;
  mission.steps.push_back(step);
  options.record_trace = true;
  for (const bool with_zones : {false, true}) {
    options.zones = with_zones ? zones : nullptr;
    const MissionReport report = run_offline(mission, map, options);
    SCOPED_TRACE(std::string(with_zones ? "with" : "without") +
                 " the zone: " + to_json(report).dump().substr(0, 600));
    ASSERT_TRUE(report.ok);
    const std::vector<double> speed = true_speeds(report.trace);
    double fastest_inside = 0.0;
    int inside = 0;
    for (std::size_t i = 0; i < speed.size(); ++i) {
      const Pose2& p = report.trace.samples[i].pose;
      // Deep inside: 0.2 m past the border (what the base's 50 ms delay and lag need to slow).
      if (std::hypot(p.x - mx, p.y - my) > zone_radius - 0.2) continue;
      ++inside;
      fastest_inside = std::max(fastest_inside, speed[i]);
      if (with_zones) {
        EXPECT_LE(report.trace.samples[i].command.v, limit + 1e-9) << "sample " << i;
      }
    }
    ASSERT_GT(inside, 20) << "the route missed the zone";
    if (with_zones) {
      // The true speed: the command's cap, plus the simulated odometry's scale error.
      EXPECT_LE(fastest_inside, limit * 1.05);
    } else {
      EXPECT_GT(fastest_inside, limit * 1.3) << "without the zone the test would not show a cap";
    }
  }
}

TEST(ZoneKeepout, PlannerThreadRoutesARobotInsideKeepoutOutFirst) {
  // The bundled depot; a 2 x 2 m keepout box centred on the most open point, where the robot
  // stands: its route first leaves the box by the nearest side, then goes on.
  auto map = std::make_shared<const maps::OccupancyMap>(
      maps::OccupancyMap::load(maps::default_map_yaml()));
  const Pose2 start = most_open_pose(maps::ClearanceMap(*map));
  auto in_box = [&](double x, double y) {
    return std::abs(x - start.x) <= 1.0 && std::abs(y - start.y) <= 1.0;
  };
  auto zones = std::make_shared<const maps::ZoneSet>(std::vector<maps::ZoneMask>{
      mask_on(map->frame(), {}, [&](double x, double y) { return in_box(x, y) ? 100 : 0; })});
  ServerParams params;
  PlannerWorker worker(map, params, 1);
  worker.set_initial_zones(zones);
  worker.start();
  for (int i = 0; i < 6000 && !worker.roadmap_ready(); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_TRUE(worker.roadmap_ready());
  ASSERT_EQ(worker.zones_for_control(), zones.get());

  // A goal 4 m away that the planner reaches (searched on the zoned map).
  const maps::RoadmapPlanner check(*map, planner_config(params, 1));
  PlanOutcome outcome;
  bool got = false;
  for (double a = 0.0; a < 6.28 && !got; a += 0.5) {
    const Pose2 goal{start.x + 4.0 * std::cos(a), start.y + 4.0 * std::sin(a), 0.0};
    if (check.plan(goal, goal).status != maps::PlanStatus::Exact || in_box(goal.x, goal.y))
      continue;
    PlanRequest request;
    request.id = 7;
    request.start = start;
    request.goal = goal;
    ASSERT_TRUE(worker.try_request_plan(request));
    for (int i = 0; i < 6000 && !worker.try_take_outcome(&outcome); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    got = outcome.id == 7 && outcome.status == PlanOutcomeStatus::Ok;
  }
  ASSERT_TRUE(got) << outcome.message.c_str();
  EXPECT_NE(std::string(outcome.message.c_str()).find("keepout"), std::string::npos);
  ASSERT_GE(outcome.count, 3);
  EXPECT_DOUBLE_EQ(outcome.waypoints[0].x, start.x);
  // The route leaves the box once and never comes back: after the first point outside it
  // (sampled every 2 cm) every point is outside.
  bool left = false;
  double inside_length = 0.0;
  for (int i = 0; i + 1 < outcome.count; ++i) {
    const Pose2 a = outcome.waypoints[static_cast<std::size_t>(i)];
    const Pose2 b = outcome.waypoints[static_cast<std::size_t>(i + 1)];
    const double len = std::hypot(b.x - a.x, b.y - a.y);
    for (double s = 0.0; s < len; s += 0.02) {
      const bool inside =
          zones->is_keepout(a.x + (b.x - a.x) * s / len, a.y + (b.y - a.y) * s / len);
      if (!inside) left = true;
      EXPECT_FALSE(left && inside) << "the route re-enters the keepout zone";
      if (inside) inside_length += 0.02;
    }
  }
  // The shortest way out of a 2 x 2 m box from its centre is 1 m (plus the last cell).
  EXPECT_LE(inside_length, 1.0 + 0.1);
  worker.stop();
}

}  // namespace
}  // namespace safenav::server
