// The Navigator stepped with explicit time: state machine and every reason to stop, against
// synthetic inputs; then closed loop with the simulator on a real map.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "maps/clearance_map.hpp"
#include "maps/occupancy_map.hpp"
#include "maps/roadmap_planner.hpp"
#include "server/mission/mission.hpp"
#include "server/nav/navigator.hpp"
#include "server/nav/planner_worker.hpp"
#include "server/runtime/devices.hpp"
#include "tests/server/base_state_stub.hpp"

namespace safenav::server {
namespace {

using ::testing::HasSubstr;

constexpr double kDt = 0.025;

using testing::base_at;
using testing::open_field_scan;

struct Fixture {
  ServerParams params;
  Navigator nav{params, NavigatorConfig{}};
  TelemetryFrame frame;
  double t{100.0};
  std::uint64_t seq{1};

  Twist2 step(const Pose2& pose, bool with_scan = true) {
    t += kDt;
    const auto scan = open_field_scan(t, seq++);
    return nav.step(t, base_at(pose, t), with_scan ? &scan : nullptr, &frame);
  }
  void goal(const Pose2& g) {
    NavCommand c;
    c.op = NavOp::Goal;
    c.pose = g;
    nav.handle(c, t);
  }
  void send(NavOp op, const char* reason = "") {
    NavCommand c;
    c.op = op;
    c.reason.assign(reason);
    nav.handle(c, t);
  }
  // Answers the pending plan request with a straight route.
  PlanRequest answer_straight() {
    PlanRequest r;
    EXPECT_TRUE(nav.take_plan_request(&r));
    PlanOutcome o;
    o.id = r.id;
    o.status = PlanOutcomeStatus::Ok;
    o.count = 2;
    o.waypoints[0] = r.start;
    o.waypoints[1] = r.goal;
    nav.on_plan_outcome(o, t);
    return r;
  }
  std::string events() {
    std::string all;
    NavEvent e;
    while (nav.take_event(&e)) all += std::string(e.message.c_str()) + "\n";
    return all;
  }
};

TEST(Navigator, GoalPlansThenDrivesTowardTheGoal) {
  Fixture f;
  f.step({});
  f.goal({3.0, 0.0, 0.0});
  EXPECT_EQ(f.nav.state(), NavState::Planning);
  const Twist2 planning = f.step({});
  EXPECT_EQ(planning.v, 0.0);  // no motion before there is a route
  const PlanRequest r = f.answer_straight();
  EXPECT_DOUBLE_EQ(r.goal.x, 3.0);
  EXPECT_EQ(f.nav.state(), NavState::Driving);
  Twist2 cmd;
  for (int i = 0; i < 20; ++i) cmd = f.step({});
  EXPECT_GT(cmd.v, 0.0);
  EXPECT_EQ(f.frame.nav, NavState::Driving);
  EXPECT_TRUE(f.frame.has_goal);
  EXPECT_EQ(f.frame.route_count, 2);
}

TEST(Navigator, PlanFailureFailsTheGoalWithThePlannersMessage) {
  Fixture f;
  f.goal({3.0, 0.0, 0.0});
  PlanRequest r;
  ASSERT_TRUE(f.nav.take_plan_request(&r));
  PlanOutcome o;
  o.id = r.id;
  o.status = PlanOutcomeStatus::Failed;
  o.message.assign("goal (3.00, 0.00) is inside an obstacle");
  f.nav.on_plan_outcome(o, f.t);
  EXPECT_EQ(f.nav.state(), NavState::Failed);
  EXPECT_EQ(f.nav.goal_records()[0].result, GoalResult::Failed);
  EXPECT_THAT(f.events(), HasSubstr("inside an obstacle"));
}

TEST(Navigator, OutcomeOfASupersededRequestIsIgnored) {
  Fixture f;
  f.goal({3.0, 0.0, 0.0});
  PlanRequest old;
  ASSERT_TRUE(f.nav.take_plan_request(&old));
  f.goal({0.0, 3.0, 0.0});
  PlanOutcome o;
  o.id = old.id;
  o.status = PlanOutcomeStatus::Ok;
  o.count = 1;
  o.waypoints[0] = {3.0, 0.0, 0.0};
  f.nav.on_plan_outcome(o, f.t);
  EXPECT_EQ(f.nav.state(), NavState::Planning);
}

TEST(Navigator, EstopStopsAtOnceAndOnlyReleaseClearsIt) {
  Fixture f;
  f.goal({3.0, 0.0, 0.0});
  f.answer_straight();
  for (int i = 0; i < 20; ++i) f.step({});
  f.send(NavOp::Estop, "person");
  const Twist2 cmd = f.step({});
  EXPECT_EQ(cmd.v, 0.0);
  EXPECT_EQ(cmd.omega, 0.0);
  EXPECT_EQ(f.frame.nav, NavState::EStop);
  EXPECT_TRUE(f.frame.estop);
  EXPECT_STREQ(f.frame.estop_reason.c_str(), "person");
  f.goal({1.0, 0.0, 0.0});  // ignored while engaged
  EXPECT_EQ(f.nav.state(), NavState::EStop);
  EXPECT_THAT(f.events(), HasSubstr("release it first"));
  f.send(NavOp::Release);
  f.step({});
  EXPECT_EQ(f.nav.state(), NavState::Idle);
  EXPECT_FALSE(f.frame.estop);
}

TEST(Navigator, StaleOrMissingScanStopsTheRobot) {
  Fixture f;
  f.goal({3.0, 0.0, 0.0});
  f.answer_straight();
  for (int i = 0; i < 20; ++i) f.step({});
  EXPECT_EQ(f.step({}, /*with_scan=*/false).v, 0.0);
  EXPECT_THAT(f.events(), HasSubstr("robot stopped"));
  // An old scan (older than two laser periods) is as bad as none.
  f.t += kDt;
  const auto old = open_field_scan(f.t - 1.0, f.seq++);
  EXPECT_EQ(f.nav.step(f.t, base_at({}, f.t), &old, &f.frame).v, 0.0);
}

// Issue #16 (defect 5): a device fault latches. Before, a frozen laser only skipped the step and
// the robot drove off by itself when scans came back; now the goal pauses until an operator
// resumes, with an event that says why and how, and the state says which fault.
TEST(Navigator, StaleLaserPausesTheGoalUntilAnOperatorResumes) {
  Fixture f;
  f.goal({3.0, 0.0, 0.0});
  f.answer_straight();
  for (int i = 0; i < 20; ++i) f.step({});
  f.events();
  for (int i = 0; i < 4; ++i) EXPECT_EQ(f.step({}, /*with_scan=*/false).v, 0.0);  // 0.1 s gap
  EXPECT_EQ(f.nav.state(), NavState::Driving) << "a gap shorter than fault_latch_after";
  EXPECT_GT(f.step({}).v, 0.0);
  for (int i = 0; i < 40; ++i) EXPECT_EQ(f.step({}, /*with_scan=*/false).v, 0.0);  // 1 s frozen
  EXPECT_EQ(f.nav.state(), NavState::Paused);
  EXPECT_STREQ(f.frame.fault.c_str(), "no laser scan");
  EXPECT_THAT(f.events(), HasSubstr("press Resume"));
  for (int i = 0; i < 80; ++i) EXPECT_EQ(f.step({}).v, 0.0) << "fresh scans, no command: i " << i;
  EXPECT_EQ(f.frame.nav, NavState::Paused);
  EXPECT_THAT(f.events(), HasSubstr("arriving again: press Resume"));
  f.send(NavOp::Resume);
  Twist2 cmd;
  for (int i = 0; i < 20; ++i) cmd = f.step({});
  EXPECT_GT(cmd.v, 0.0);
  EXPECT_EQ(f.frame.nav, NavState::Driving);
  EXPECT_TRUE(f.frame.fault.empty());
}

TEST(Navigator, LostBaseLinkPausesTheGoalUntilAnOperatorResumes) {
  Fixture f;
  f.goal({3.0, 0.0, 0.0});
  f.answer_straight();
  for (int i = 0; i < 20; ++i) f.step({});
  for (int i = 0; i < 40; ++i) {  // link lost for 1 s
    f.t += kDt;
    auto scan = open_field_scan(f.t, f.seq++);
    auto lost = base_at({}, f.t);
    lost.link = hardware::LinkState::Lost;
    EXPECT_EQ(f.nav.step(f.t, lost, &scan, &f.frame).v, 0.0);
  }
  EXPECT_STREQ(f.frame.fault.c_str(), "base link lost");
  for (int i = 0; i < 80; ++i) EXPECT_EQ(f.step({}).v, 0.0) << "link back, no command: i " << i;
  EXPECT_EQ(f.nav.state(), NavState::Paused);
  EXPECT_EQ(f.nav.goal_records()[0].result, GoalResult::Active);  // paused, not lost
  f.send(NavOp::Resume);
  Twist2 cmd;
  for (int i = 0; i < 20; ++i) cmd = f.step({});
  EXPECT_GT(cmd.v, 0.0);
}

TEST(Navigator, LostOrNonFiniteBaseStateStopsTheRobot) {
  Fixture f;
  f.goal({3.0, 0.0, 0.0});
  f.answer_straight();
  for (int i = 0; i < 20; ++i) f.step({});
  f.t += kDt;
  auto scan = open_field_scan(f.t, f.seq++);
  auto lost = base_at({}, f.t);
  lost.link = hardware::LinkState::Lost;
  EXPECT_EQ(f.nav.step(f.t, lost, &scan, &f.frame).v, 0.0);
  EXPECT_THAT(f.events(), HasSubstr("base link"));
  f.t += kDt;
  scan = open_field_scan(f.t, f.seq++);
  auto nan = base_at({std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0}, f.t);
  const Twist2 cmd = f.nav.step(f.t, nan, &scan, &f.frame);
  EXPECT_EQ(cmd.v, 0.0);
  EXPECT_TRUE(std::isfinite(f.frame.pose.x));
  f.t += kDt;
  scan = open_field_scan(f.t, f.seq++);
  EXPECT_EQ(f.nav.step(f.t, base_at({}, f.t - 1.0), &scan, &f.frame).v, 0.0);  // stale state
}

TEST(Navigator, PauseHoldsResumeContinuesCancelClears) {
  Fixture f;
  f.goal({3.0, 0.0, 0.0});
  f.answer_straight();
  for (int i = 0; i < 10; ++i) f.step({});
  f.send(NavOp::Pause);
  EXPECT_EQ(f.step({}).v, 0.0);
  EXPECT_EQ(f.frame.nav, NavState::Paused);
  f.send(NavOp::Resume);
  EXPECT_EQ(f.nav.state(), NavState::Driving);
  f.send(NavOp::Cancel);
  EXPECT_EQ(f.step({}).v, 0.0);
  EXPECT_EQ(f.nav.state(), NavState::Idle);
  EXPECT_FALSE(f.frame.has_goal);
  EXPECT_EQ(f.nav.goal_records()[0].result, GoalResult::Cancelled);
}

TEST(Navigator, InitialPoseMapsOdometryIntoTheMap) {
  Fixture f;
  NavCommand c;
  c.op = NavOp::SetInitialPose;
  c.pose = {10.0, 5.0, std::acos(-1.0) / 2};
  f.nav.handle(c, f.t);
  f.step({1.0, 0.0, 0.0});  // odometry says (1, 0): that is now (10, 5) facing +y
  f.step({2.0, 0.0, 0.0});  // one more metre forward in odom = +y in the map
  EXPECT_NEAR(f.frame.pose.x, 10.0, 1e-9);
  EXPECT_NEAR(f.frame.pose.y, 6.0, 1e-9);
}

TEST(Compose, InverseIsTheIdentity) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-5.0, 5.0);
  for (int i = 0; i < 100; ++i) {
    const Pose2 a{u(rng), u(rng), u(rng)};
    const Pose2 id = compose(a, inverse(a));
    EXPECT_NEAR(id.x, 0.0, 1e-9) << "seed 7, i " << i;
    EXPECT_NEAR(id.y, 0.0, 1e-9);
    EXPECT_NEAR(std::sin(id.yaw), 0.0, 1e-9);
  }
}

// --- roadmap size from the free area ---

// A 10 m x 5 m room (200 x 100 cells of 5 cm, one-cell walls all round). By the ClearanceMap
// contract a cell k cells in from the nearest wall (k = min(col, row, W-1-col, H-1-row)) has
// clearance k * res - res / 2, so the cells keeping clearance c are those with k >= k0 =
// ceil((c + res / 2) / res): (W - 2 k0) x (H - 2 k0) of them.
TEST(PlannerConfig, MilestonesFollowTheFreeAreaWithinTheBounds) {
  const int w = 200, h = 100;
  const double res = 0.05;
  std::vector<maps::CellState> cells(static_cast<std::size_t>(w * h), maps::CellState::Free);
  for (int r = 0; r < h; ++r) {
    for (int c = 0; c < w; ++c) {
      if (r == 0 || c == 0 || r == h - 1 || c == w - 1)
        cells[static_cast<std::size_t>(r * w + c)] = maps::CellState::Occupied;
    }
  }
  const auto map = maps::OccupancyMap::from_cells(cells, w, h, res);
  const maps::ClearanceMap clearance(map);
  ServerParams params;  // robot 0.40 + z_safe 0.30 + safety 0.02 + route 0.05 = 0.77 m
  const double required = planner_config(params, 1).required_clearance();
  ASSERT_NEAR(required, 0.77, 1e-12);
  const int k0 = static_cast<int>(std::ceil((required + res / 2) / res));  // 16
  const double area = (w - 2 * k0) * (h - 2 * k0) * res * res;             // 28.56 m^2
  EXPECT_NEAR(free_area(clearance, required), area, 1e-9);

  params.planner.milestone_density = 4.0;
  EXPECT_EQ(planner_config(params, 1, clearance).milestones,
            static_cast<int>(std::ceil(4.0 * area)));  // 115
  params.planner.milestone_density = 1000.0;           // 28560 wanted: capped at `milestones`
  EXPECT_EQ(planner_config(params, 1, clearance).milestones, params.planner.milestones);
  params.planner.milestone_density = 0.1;  // 3 wanted: at least 100
  EXPECT_EQ(planner_config(params, 1, clearance).milestones, 100);
  // A larger clearance leaves less free area, hence fewer milestones.
  params.planner.milestone_density = 10.0;
  const int before = planner_config(params, 1, clearance).milestones;
  params.controller.z_safe = 0.6;
  EXPECT_LT(planner_config(params, 1, clearance).milestones, before);
}

// --- closed loop on a real map (aws_bookstore, MIT-0) ---

std::filesystem::path bookstore_map() {
  return std::filesystem::path(SAFENAV_SOURCE_DIR) / "tests/data/maps/aws_bookstore/map.yaml";
}

TEST(OfflineMission, SeveralGoalsOnARealMapAreReachedWithoutViolations) {
  const auto map = maps::OccupancyMap::load(bookstore_map());
  OfflineOptions options;
  // Goals the roadmap connects to the previous one (start: the runner's default start). That
  // the robot really gets there is then checked against the simulator's true pose.
  const maps::RoadmapPlanner planner_check(map, planner_config(options.params, 1));
  // Goals also keep 0.15 m more than routes need: arriving there needs no squeeze past walls.
  maps::PlannerConfig roomy = planner_config(options.params, 1);
  roomy.margin += 0.15;
  roomy.milestones = 200;
  const maps::RoadmapPlanner room_check(map, roomy);
  const unsigned seed = 11;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(map.origin().x,
                                            map.origin().x + map.width() * map.resolution());
  std::uniform_real_distribution<double> uy(map.origin().y,
                                            map.origin().y + map.height() * map.resolution());
  std::uniform_real_distribution<double> uyaw(-3.0, 3.0);
  Mission mission;
  mission.timeout = 600;
  Pose2 previous = most_open_pose(map);
  for (int tries = 0; mission.steps.size() < 3 && tries < 5000; ++tries) {
    MissionStep s;
    s.goal = {ux(rng), uy(rng), uyaw(rng)};
    if (std::hypot(s.goal.x - previous.x, s.goal.y - previous.y) < 1.0) continue;
    if (!room_check.is_valid(s.goal.x, s.goal.y)) continue;
    if (planner_check.plan(previous, s.goal).status != maps::PlanStatus::Exact) continue;
    s.timeout = 150;
    mission.steps.push_back(s);
    previous = s.goal;
  }
  ASSERT_EQ(mission.steps.size(), 3u) << "seed " << seed;
  const MissionReport report = run_offline(mission, map, options);
  SCOPED_TRACE("seed " + std::to_string(seed) + ": " + to_json(report).dump(2));
  ASSERT_EQ(report.goals.size(), 3u);
  EXPECT_TRUE(report.ok);
  EXPECT_TRUE(report.collision.empty());
  for (const auto& g : report.goals) {
    EXPECT_EQ(g.result, "reached");
    EXPECT_EQ(g.violations, 0);
    EXPECT_GE(g.min_clearance_m, options.params.controller.z_safe - 1e-3);
    EXPECT_GT(g.min_map_clearance_m, 0.0);  // the true disc never touched a wall
    EXPECT_GT(g.time_s, 0.0);
  }
}

TEST(OfflineMission, UnreachableGoalFailsTheMission) {
  const auto map = maps::OccupancyMap::load(bookstore_map());
  Mission mission;
  MissionStep s;
  // Far outside the building: inside unknown space or outside the map.
  s.goal = {map.origin().x + 0.1, map.origin().y + 0.1, 0.0};
  mission.steps.push_back(s);
  mission.steps.push_back(s);
  const MissionReport report = run_offline(mission, map, OfflineOptions{});
  EXPECT_FALSE(report.ok);
  ASSERT_EQ(report.goals.size(), 1u);  // the mission stops at the first failure
  EXPECT_EQ(report.goals[0].result, "failed");
  EXPECT_FALSE(report.goals[0].message.empty());
}

TEST(MissionFile, ParsesStepsAndNamesBadFields) {
  const Mission m = parse_mission(R"(
timeout: 300
initial_pose: {x: 1, y: 2, yaw: 0}
steps:
  - goal: {x: 3, y: 4, yaw: 1.5}
    timeout: 60
  - wait: 2
  - params: {z_safe: 0.4}
)",
                                  "test");
  ASSERT_EQ(m.steps.size(), 3u);
  EXPECT_EQ(m.steps[0].kind, MissionStep::Kind::Goal);
  EXPECT_DOUBLE_EQ(m.steps[0].timeout, 60.0);
  EXPECT_EQ(m.steps[1].kind, MissionStep::Kind::Wait);
  EXPECT_DOUBLE_EQ(m.steps[2].values["z_safe"].get<double>(), 0.4);
  const Mission j = parse_mission(R"({"goals":[{"x":1,"y":2,"yaw":0}]})", "json");
  EXPECT_EQ(j.steps.size(), 1u);
  try {
    parse_mission("steps:\n  - goal: {x: 1}\n", "bad.yaml");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("bad.yaml: steps[0].goal.y is missing"));
  }
  EXPECT_THROW(parse_mission("steps:\n  - fly: 1\n", "x"), std::invalid_argument);
  EXPECT_THROW(parse_mission("steps: []\n", "x"), std::invalid_argument);
}

}  // namespace
}  // namespace safenav::server
