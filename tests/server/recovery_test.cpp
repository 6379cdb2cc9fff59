// Deadlock recovery: the StallRecovery state machine on its own (stall, re-plan, stop, turn,
// resume, give up), the Navigator driven into a real CLF-CBF deadlock inside a cup-shaped
// obstacle and out of it (safety checked against the cup's true geometry), and a blocked base
// that makes every recovery fail until the goal fails with a clear message.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <span>
#include <string>
#include <vector>

#include "server/nav/back_off.hpp"
#include "server/nav/navigator.hpp"
#include "server/nav/route_progress.hpp"
#include "tests/server/base_state_stub.hpp"

namespace safenav::server {
namespace {

using ::testing::HasSubstr;

constexpr double kDt = 0.025;  // [s] control period of the tests

RouteProgress route_of(std::vector<Pose2> waypoints, const Pose2& pose) {
  RouteProgress r;
  r.reset(waypoints.data(), static_cast<int>(waypoints.size()), pose, 0.0);
  return r;
}

// --- the route follower's leg splitting ---

TEST(RouteProgress, LongLegsAreSplitEvenlyAndShortOnesKept) {
  // 14 m east, then 1 m north: the long leg becomes 3 pieces of 14/3 m (<= 6 m), heading east.
  const std::vector<Pose2> w{{0.0, 0.0, 0.0}, {14.0, 0.0, 0.0}, {14.0, 1.0, 1.5}};
  RouteProgress r;
  r.reset(w.data(), 3, w[0], 0.0, 6.0);
  ASSERT_EQ(r.count(), 5);
  EXPECT_NEAR(r.at(1).x, 14.0 / 3.0, 1e-12);
  EXPECT_NEAR(r.at(2).x, 28.0 / 3.0, 1e-12);
  EXPECT_DOUBLE_EQ(r.at(1).yaw, 0.0);
  EXPECT_DOUBLE_EQ(r.at(3).x, 14.0);           // original waypoints kept, in order
  EXPECT_DOUBLE_EQ(r.at(4).yaw, 1.5);          // the goal pose unchanged
  EXPECT_NEAR(r.remaining(w[0]), 15.0, 1e-9);  // same route length
  RouteProgress unsplit;
  unsplit.reset(w.data(), 3, w[0], 0.0);
  EXPECT_EQ(unsplit.count(), 3);
}

TEST(RouteProgress, SplittingNeverDropsAnOriginalWaypointAtCapacity) {
  // 200 legs of 10 m would need 400 points split at 6 m: only the first ones are split, every
  // original waypoint (and the goal) stays.
  std::vector<Pose2> w;
  for (int i = 0; i <= 200; ++i) w.push_back({10.0 * i, 0.0, 0.0});
  RouteProgress r;
  r.reset(w.data(), static_cast<int>(w.size()), w[0], 0.0, 6.0);
  EXPECT_EQ(r.count(), kMaxTelemetryRoute);
  EXPECT_DOUBLE_EQ(r.at(r.count() - 1).x, 2000.0);
  int originals = 0;
  for (int i = 0; i < r.count(); ++i) originals += std::fmod(r.at(i).x, 10.0) == 0.0 ? 1 : 0;
  EXPECT_EQ(originals, 201);
}

// --- the state machine alone ---

TEST(RouteProgress, TheCarrotRunsAheadOnTheRouteButNotRoundASharpCorner) {
  const std::vector<Pose2> route{{0, 0, 0}, {10, 0, 0}, {10, 10, 0}};
  RouteProgress p;
  p.reset(route.data(), 3, {0, 0, 0}, 0.0);
  const Pose2 robot{2.0, 0.3, 0.0};
  p.update({0.1, 0.0, 0.0}, 0.5);  // the route's first point (the start) is passed at once
  p.update(robot, 0.5);
  ASSERT_EQ(p.index(), 1);
  Pose2 c;
  ASSERT_TRUE(p.carrot(robot, 1.2, &c));  // projection (2, 0) + 1.2 m along the leg
  EXPECT_NEAR(c.x, 3.2, 1e-12);
  EXPECT_NEAR(c.y, 0.0, 1e-12);
  EXPECT_NEAR(c.yaw, 0.0, 1e-12);
  // 0.6 m before a 90 degree corner: the carrot waits at the corner instead of cutting it.
  ASSERT_TRUE(p.carrot({9.4, 0.1, 0.0}, 1.2, &c));
  EXPECT_NEAR(c.x, 10.0, 1e-12);
  EXPECT_NEAR(c.y, 0.0, 1e-12);
  // Past the corner (index moved on), less than the look-ahead left: no carrot, the goal.
  const Pose2 late{10.1, 9.5, 1.57};
  p.update({10.0, 0.2, 1.57}, 0.5);
  p.update(late, 0.5);
  ASSERT_EQ(p.index(), 2);
  EXPECT_FALSE(p.carrot(late, 1.2, &c));
}

TEST(StallRecovery, StallStartsAReplanAndTheRouteSetsTheTurnHeading) {
  StallRecovery rec;
  const Pose2 here{2.0, 1.0, 0.0};
  ASSERT_TRUE(rec.begin(here, 10.0));
  EXPECT_EQ(rec.phase(), RecoveryPhase::Replanning);
  EXPECT_EQ(rec.attempts(), 1);
  // A re-planned route as the planner gives it from inside the margin band: the start itself,
  // an escape point 3 cm away, then the way out to the upper left. Turn toward (1, 2): the
  // first point beyond the 0.5 m look-ahead, at 135 degrees from here.
  const RouteProgress route = route_of({here, {2.03, 1.0, 0.0}, {1.0, 2.0, 0.0}, {-5, 2, 0}}, here);
  rec.route_ready(route, here, 10.5);
  EXPECT_EQ(rec.phase(), RecoveryPhase::Stopping);
  EXPECT_DOUBLE_EQ(rec.heading(here), here.yaw);       // hold the heading while braking
  EXPECT_FALSE(rec.advance(here, 0.05, false, 10.6));  // still rolling: keep braking
  EXPECT_EQ(rec.phase(), RecoveryPhase::Stopping);
  EXPECT_FALSE(rec.advance(here, 0.0, false, 10.7));  // standing: now turn
  EXPECT_EQ(rec.phase(), RecoveryPhase::Rotating);
  EXPECT_NEAR(rec.heading(here), 3.0 * std::numbers::pi / 4.0, 1e-12);
  EXPECT_FALSE(rec.advance(here, 0.0, false, 11.0));
  EXPECT_TRUE(rec.advance(here, 0.0, true, 11.5));  // aligned: resume
  EXPECT_EQ(rec.phase(), RecoveryPhase::Idle);
  EXPECT_FALSE(rec.timed_out());
}

TEST(StallRecovery, ARouteShorterThanTheLookaheadTurnsTowardItsLastPoint) {
  StallRecovery rec;
  const Pose2 here{0.0, 0.0, 1.0};
  ASSERT_TRUE(rec.begin(here, 0.0));
  rec.route_ready(route_of({here, {0.0, -0.2, 0.0}}, here), here, 0.0);
  rec.advance(here, 0.0, false, 0.1);
  EXPECT_NEAR(rec.heading(here), -std::numbers::pi / 2.0, 1e-12);
}

TEST(StallRecovery, ATurnThatTakesTooLongIsAbandoned) {
  RecoveryConfig config;
  config.rotate_timeout = 2.0;
  StallRecovery rec(config);
  const Pose2 here{};
  ASSERT_TRUE(rec.begin(here, 0.0));
  rec.route_ready(route_of({here, {0.0, 3.0, 0.0}}, here), here, 1.0);
  EXPECT_FALSE(rec.advance(here, 0.0, false, 2.9));
  EXPECT_TRUE(rec.turning());
  EXPECT_TRUE(rec.advance(here, 0.0, false, 3.01));
  EXPECT_TRUE(rec.timed_out());
  EXPECT_EQ(rec.phase(), RecoveryPhase::Idle);
}

TEST(StallRecovery, GivesUpAfterMaxAttemptsAtOnePlace) {
  StallRecovery rec;  // 3 attempts
  const Pose2 here{5.0, 5.0, 0.0};
  for (int i = 1; i <= 3; ++i) {
    ASSERT_TRUE(rec.begin({here.x + 0.1 * i, here.y, 0.0}, i)) << "attempt " << i;
    EXPECT_EQ(rec.attempts(), i);
  }
  EXPECT_FALSE(rec.begin(here, 4.0));  // the fourth stall within 1 m: give up
  EXPECT_EQ(rec.phase(), RecoveryPhase::Idle);
}

TEST(StallRecovery, AStallFarFromTheLastOneStartsANewCount) {
  StallRecovery rec;
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(rec.begin({0.0, 0.0, 0.0}, i));
  ASSERT_TRUE(rec.begin({1.5, 0.0, 0.0}, 4.0));  // 1.5 m on: another obstacle
  EXPECT_EQ(rec.attempts(), 1);
  rec.reset();
  EXPECT_EQ(rec.attempts(), 0);
  EXPECT_EQ(rec.phase(), RecoveryPhase::Idle);
}

TEST(StallRecovery, RouteWithoutAPendingRecoveryChangesNothing) {
  StallRecovery rec;
  const Pose2 here{};
  rec.route_ready(route_of({here, {1.0, 0.0, 0.0}}, here), here, 0.0);
  EXPECT_EQ(rec.phase(), RecoveryPhase::Idle);
  EXPECT_FALSE(rec.advance(here, 0.0, true, 0.0));
}

TEST(StallRecovery, RepeatedStallsAtOneSpotEscalate) {
  // Not the same recovery again: re-plan; then back off and re-plan with the spot made costly;
  // then back off and re-plan leaving it out (the other side).
  StallRecovery rec;
  const Pose2 spot{5.0, 5.0, 0.0};
  ASSERT_TRUE(rec.begin(spot, 0.0));
  EXPECT_EQ(rec.step(), RecoveryStep::Replan);
  EXPECT_EQ(rec.phase(), RecoveryPhase::Replanning);
  EXPECT_DOUBLE_EQ(rec.avoid_penalty(), 1.0);
  ASSERT_TRUE(rec.begin({5.1, 5.0, 0.0}, 10.0));
  EXPECT_EQ(rec.step(), RecoveryStep::BackOffAvoid);
  EXPECT_EQ(rec.phase(), RecoveryPhase::BackingOff);
  EXPECT_DOUBLE_EQ(rec.avoid_penalty(), rec.config().avoid_penalty);
  EXPECT_DOUBLE_EQ(rec.stall_pose().x, 5.1);
  EXPECT_FALSE(rec.backoff_overdue(10.0 + rec.config().backoff_timeout - 0.1));
  EXPECT_TRUE(rec.backoff_overdue(10.0 + rec.config().backoff_timeout + 0.1));
  rec.backed_off();
  EXPECT_EQ(rec.phase(), RecoveryPhase::Replanning);
  ASSERT_TRUE(rec.begin({5.0, 5.1, 0.0}, 20.0));
  EXPECT_EQ(rec.step(), RecoveryStep::OtherSide);
  EXPECT_EQ(rec.phase(), RecoveryPhase::BackingOff);
  EXPECT_TRUE(std::isinf(rec.avoid_penalty()));
  EXPECT_FALSE(rec.begin(spot, 30.0));  // all three tried here: give up
  // Elsewhere the ladder starts again from its first step.
  rec.reset();
  ASSERT_TRUE(rec.begin(spot, 0.0));
  ASSERT_TRUE(rec.begin({9.0, 5.0, 0.0}, 1.0));
  EXPECT_EQ(rec.step(), RecoveryStep::Replan);
}

TEST(StallRecovery, RecoveriesPerGoalAreBoundedWherever) {
  // Stalls that each happen far from the last one still end: max_total per goal.
  RecoveryConfig config;
  config.max_total = 4;
  StallRecovery rec(config);
  for (int i = 0; i < 4; ++i) ASSERT_TRUE(rec.begin({3.0 * i, 0.0, 0.0}, i)) << i;
  EXPECT_FALSE(rec.begin({20.0, 0.0, 0.0}, 5.0));
  EXPECT_EQ(rec.total(), 4);
}

TEST(BackOff, ReversesAlongTheTrailAndStopsAtItsEnd) {
  // Driven east from (0, 0) to (1, 0): backing off points the robot's back west and reverses.
  Trail trail;
  for (int i = 0; i <= 20; ++i) trail.record({0.06 * i, 0.0, 0.0});
  EXPECT_EQ(trail.size(), 21);
  trail.record({1.2 + 0.01, 0.0, 0.0});  // closer than the spacing to the newest: not kept
  EXPECT_EQ(trail.size(), 21);
  const controller::ObstacleSet none{};
  BackOffLimits limits;
  Pose2 pose{1.2, 0.0, 0.0};
  double travelled = 0.0;
  for (int i = 0; i < 2000; ++i) {
    const BackOffStep step = back_off_step(pose, &trail, none, limits);
    ASSERT_FALSE(step.blocked);
    if (step.trail_end) break;
    EXPECT_LE(step.command.v, 0.0);
    EXPECT_GE(step.command.v, -limits.speed);
    pose.x += kDt * step.command.v * std::cos(pose.yaw);
    pose.y += kDt * step.command.v * std::sin(pose.yaw);
    pose.yaw += kDt * step.command.omega;
    travelled += kDt * std::abs(step.command.v);
  }
  EXPECT_NEAR(pose.x, 0.0, 0.1);  // back at the trail's start
  EXPECT_NEAR(pose.y, 0.0, 0.02);
  EXPECT_NEAR(travelled, 1.2, 0.1);
  EXPECT_TRUE(back_off_step(pose, &trail, none, limits).trail_end);
}

TEST(BackOff, ALaserReturnBehindStopsItButAWallAlongsideDoesNot) {
  Trail trail;
  for (int i = 0; i <= 20; ++i) trail.record({0.05 * i, 0.0, 0.0});
  const Pose2 pose{1.0, 0.0, 0.0};
  BackOffLimits limits;          // keeps 0.70 m
  controller::ObstacleSet wall;  // a wall alongside at y = 0.65 (nearer than 0.70 already)
  for (int i = -10; i <= 10; ++i) wall.push({0.1 * i, 0.65, 0.02});
  EXPECT_FALSE(back_off_step(pose, &trail, wall, limits).blocked);
  controller::ObstacleSet behind;  // someone 0.9 m behind, in the way
  behind.push({-0.9, 0.1, 0.02});
  EXPECT_TRUE(back_off_step(pose, &trail, behind, limits).blocked);
  controller::ObstacleSet ahead;  // ahead is what the robot backs away from
  ahead.push({0.5, 0.0, 0.02});
  EXPECT_FALSE(back_off_step(pose, &trail, ahead, limits).blocked);
  Trail empty;
  EXPECT_TRUE(back_off_step(pose, &empty, ahead, limits).trail_end);
}

TEST(StallRecovery, InvalidSettingsAreRefusedByName) {
  RecoveryConfig bad;
  bad.max_attempts = -1;
  EXPECT_THAT([&] { StallRecovery r(bad); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("max_attempts = -1")));
  bad = {};
  bad.stop_speed = 0.0;
  EXPECT_THAT([&] { StallRecovery r(bad); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("stop_speed")));
  bad = {};
  bad.rotate_timeout = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT([&] { StallRecovery r(bad); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("must be finite")));
  bad = {};
  bad.lookahead = -0.1;
  NavigatorConfig nav_config;
  nav_config.recovery = bad;
  EXPECT_THAT([&] { Navigator n(ServerParams{}, nav_config); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("lookahead")));
}

// --- the Navigator in a real deadlock ---

// A cup open toward the robot (map frame): back wall x = 1.6, |y| <= 0.8, and two arms
// y = +-0.8 from x = 0.5 to 1.6. A robot driving into it toward a goal behind it is the
// classic CLF-CBF local minimum: the barriers hold it at the back, the CLF pushes on.
struct Segment {
  double ax, ay, bx, by;
};
constexpr Segment kCup[] = {{1.6, -0.8, 1.6, 0.8}, {0.5, 0.8, 1.6, 0.8}, {0.5, -0.8, 1.6, -0.8}};

// [m] Distance from (x, y) to the cup: the independent oracle for safety.
double cup_distance(double x, double y) {
  double best = INFINITY;
  for (const Segment& s : kCup) {
    const double dx = s.bx - s.ax, dy = s.by - s.ay;
    const double u =
        std::clamp(((x - s.ax) * dx + (y - s.ay) * dy) / (dx * dx + dy * dy), 0.0, 1.0);
    best = std::min(best, std::hypot(x - (s.ax + u * dx), y - (s.ay + u * dy)));
  }
  return best;
}

// An ideal 720-beam, 360-degree laser at `mount` on the robot, seeing only `segments`.
hardware::LaserScan scan_of(std::span<const Segment> segments, const Pose2& robot,
                            const Pose2& mount, double t, std::uint64_t seq) {
  hardware::LaserScan s;
  s.sequence = seq;
  s.stamp = t - kDt;
  s.scan_period = kDt;
  s.angle_min = -std::numbers::pi;
  s.angle_increment = 2.0 * std::numbers::pi / 720;
  s.range_min = 0.02;
  s.range_max = 30.0;
  const double c = std::cos(robot.yaw), sn = std::sin(robot.yaw);
  const double lx = robot.x + c * mount.x - sn * mount.y;
  const double ly = robot.y + sn * mount.x + c * mount.y;
  s.ranges.assign(720, std::numeric_limits<float>::infinity());
  for (std::size_t i = 0; i < s.ranges.size(); ++i) {
    const double a =
        robot.yaw + mount.yaw + s.angle_min + static_cast<double>(i) * s.angle_increment;
    const double rx = std::cos(a), ry = std::sin(a);
    for (const Segment& g : segments) {
      // Solve l + r (rx, ry) = a + u (b - a) for r >= 0, u in [0, 1].
      const double ex = g.bx - g.ax, ey = g.by - g.ay;
      const double det = ex * ry - ey * rx;
      if (std::abs(det) < 1e-12) continue;
      const double qx = g.ax - lx, qy = g.ay - ly;
      const double r = (ex * qy - ey * qx) / det;
      const double u = (rx * qy - ry * qx) / det;
      if (r > s.range_min && r < s.range_max && u >= 0.0 && u <= 1.0 && r < s.ranges[i])
        s.ranges[i] = static_cast<float>(r);
    }
  }
  return s;
}

using testing::base_at;

std::string drain(Navigator& nav) {
  std::string all;
  NavEvent e;
  while (nav.take_event(&e)) all += std::string(e.message.c_str()) + "\n";
  return all;
}

// Answers a pending plan request with `via` then the goal; returns the request.
PlanRequest answer(Navigator& nav, const std::vector<Pose2>& via, double t) {
  PlanRequest r;
  EXPECT_TRUE(nav.take_plan_request(&r));
  PlanOutcome o;
  o.id = r.id;
  o.status = PlanOutcomeStatus::Ok;
  o.waypoints[0] = r.start;
  o.count = 1;
  for (const Pose2& w : via) o.waypoints[static_cast<std::size_t>(o.count++)] = w;
  o.waypoints[static_cast<std::size_t>(o.count++)] = r.goal;
  nav.on_plan_outcome(o, t);
  return r;
}

TEST(NavigatorRecovery, DeadlockInACupIsLeftByTurningTowardTheReplannedRoute) {
  ServerParams params;
  const auto& cp = params.controller;
  NavigatorConfig config;
  Navigator nav(params, config);
  TelemetryFrame frame;
  // The robot's true state, integrated from the commands (a perfectly tracking base).
  Pose2 pose{0.7, 0.0, 0.0};  // already in the cup (0.4 m clearance to each arm)
  Twist2 vel{};
  double t = 0.0;
  std::uint64_t seq = 1;
  double min_cup_clearance = INFINITY;
  double max_speed_while_turning = 0.0;
  bool turned = false;
  double heading_error = INFINITY;     // [rad] to the recovery heading, last turning cycle
  double recovery_heading = INFINITY;  // [rad] of the first recovery's turn
  bool first_turn_seen = false;
  auto cycle = [&] {
    t += kDt;
    const auto scan = scan_of(kCup, pose, config.laser_mount, t, seq++);
    const Twist2 cmd = nav.step(t, base_at(pose, t, vel), &scan, &frame);
    if (nav.diagnostics().recovery == RecoveryPhase::Rotating) {
      max_speed_while_turning = std::max(max_speed_while_turning, std::abs(cmd.v));
      turned = turned || std::abs(cmd.omega) > 0.1;
      if (!first_turn_seen) recovery_heading = nav.diagnostics().recovery_heading;
      first_turn_seen = true;
      heading_error = std::abs(wrap_angle(nav.diagnostics().recovery_heading - pose.yaw));
    }
    vel = cmd;
    pose.x += kDt * vel.v * std::cos(pose.yaw);
    pose.y += kDt * vel.v * std::sin(pose.yaw);
    pose.yaw = wrap_angle(pose.yaw + kDt * vel.omega);
    min_cup_clearance = std::min(min_cup_clearance, cup_distance(pose.x, pose.y) - cp.robot_radius);
  };
  cycle();
  NavCommand goal;
  goal.op = NavOp::Goal;
  goal.pose = {4.0, 0.0, 0.0};  // behind the cup: the first route runs straight through it
  nav.handle(goal, t);
  answer(nav, {}, t);
  // Drive into the deadlock: the barriers hold the robot inside the cup.
  PlanRequest replan;
  for (int i = 0; i < static_cast<int>(60.0 / kDt); ++i) {
    cycle();
    if (nav.take_plan_request(&replan)) break;
  }
  ASSERT_NE(replan.id, 0u) << "no stall was detected; robot at " << pose.x << ", " << pose.y;
  const std::string stall_events = drain(nav);
  EXPECT_THAT(stall_events, HasSubstr("recovery 1 of 3"));
  // The re-plan starts where the robot is now, not where the goal was given.
  EXPECT_NEAR(replan.start.x, pose.x, 0.05);
  EXPECT_NEAR(replan.start.y, pose.y, 0.05);
  EXPECT_GT(pose.x, 0.5) << "the stall must be inside the cup";
  EXPECT_LT(std::abs(pose.y), 0.3) << "the stall must be inside the cup";
  // The new route leaves the cup backwards, then passes it on the left (+y).
  PlanOutcome o;
  o.id = replan.id;
  o.status = PlanOutcomeStatus::Ok;
  o.count = 5;
  o.waypoints[0] = replan.start;
  o.waypoints[1] = {-0.6, 0.0, 0.0};
  o.waypoints[2] = {-0.6, 2.0, 0.0};
  o.waypoints[3] = {3.0, 2.0, 0.0};
  o.waypoints[4] = replan.goal;
  nav.on_plan_outcome(o, t);
  // Oracle: the first route point beyond the 0.5 m look-ahead is (-0.6, 0).
  const double expected_heading = std::atan2(0.0 - pose.y, -0.6 - pose.x);
  for (int i = 0; i < static_cast<int>(60.0 / kDt) && nav.state() != NavState::Reached; ++i) {
    cycle();
    PlanRequest again;  // a later stall out here: the detour from wherever the robot is
    if (nav.take_plan_request(&again)) {
      PlanOutcome a;
      a.id = again.id;
      a.status = PlanOutcomeStatus::Ok;
      a.count = 4;
      a.waypoints[0] = again.start;
      a.waypoints[1] = {-0.6, 2.0, 0.0};
      a.waypoints[2] = {3.0, 2.0, 0.0};
      a.waypoints[3] = again.goal;
      nav.on_plan_outcome(a, t);
    }
  }
  const std::string events = drain(nav);
  EXPECT_THAT(events, HasSubstr("recovery 1: facing the new route: resuming"));
  EXPECT_TRUE(turned) << "no turn toward the route";
  EXPECT_LE(max_speed_while_turning, 1e-9) << "turning in place means v = 0";
  EXPECT_LT(heading_error, 0.1) << "the turn ends facing the route";
  EXPECT_NEAR(wrap_angle(recovery_heading - expected_heading), 0.0, 0.02);
  EXPECT_EQ(nav.state(), NavState::Reached) << events << " at " << pose.x << ", " << pose.y;
  // Safety against the cup's true geometry all along (1 mm tolerance).
  EXPECT_GE(min_cup_clearance, cp.z_safe - 1e-3);
  ASSERT_EQ(nav.goal_records().size(), 1u);
  EXPECT_GE(nav.goal_records()[0].recoveries, 1);
  EXPECT_LE(nav.goal_records()[0].recoveries, 3);
}

TEST(NavigatorRecovery, BlockedBaseExhaustsTheRecoveriesAndTheGoalFailsClearly) {
  ServerParams params;
  NavigatorConfig config;
  Navigator nav(params, config);
  TelemetryFrame frame;
  const Pose2 pose{0.0, 0.0, 0.0};  // wheels blocked: the base never moves or turns
  double t = 0.0;
  std::uint64_t seq = 1;
  int replans = 0;
  double max_speed_while_turning = 0.0;
  bool turned = false;
  auto cycle = [&] {
    t += kDt;
    const auto scan = scan_of({}, pose, config.laser_mount, t, seq++);  // open field
    const Twist2 cmd = nav.step(t, base_at(pose, t), &scan, &frame);
    if (nav.diagnostics().recovery == RecoveryPhase::Rotating) {
      max_speed_while_turning = std::max(max_speed_while_turning, std::abs(cmd.v));
      turned = turned || std::abs(cmd.omega) > 0.01;  // slew-limited: base at rest
    }
    PlanRequest r;
    if (nav.take_plan_request(&r)) {
      ++replans;
      EXPECT_DOUBLE_EQ(r.start.x, pose.x);
      // Each re-planned route heads off to the side: the robot must try to turn to it.
      PlanOutcome o;
      o.id = r.id;
      o.status = PlanOutcomeStatus::Ok;
      o.count = 3;
      o.waypoints[0] = r.start;
      o.waypoints[1] = replans == 1 ? r.goal : Pose2{0.0, 2.0, 0.0};
      o.waypoints[2] = r.goal;
      o.count = replans == 1 ? 2 : 3;
      nav.on_plan_outcome(o, t);
    }
  };
  cycle();
  NavCommand goal;
  goal.op = NavOp::Goal;
  goal.pose = {3.0, 0.0, 0.0};
  nav.handle(goal, t);
  for (int i = 0; i < static_cast<int>(200.0 / kDt) && !nav.mission_done(); ++i) cycle();
  const std::string events = drain(nav);
  EXPECT_EQ(replans, 4) << events;  // the first route, then one per recovery
  EXPECT_EQ(nav.state(), NavState::Failed) << events;
  ASSERT_EQ(nav.goal_records().size(), 1u);
  EXPECT_EQ(nav.goal_records()[0].result, GoalResult::Failed);
  EXPECT_THAT(nav.goal_records()[0].message.c_str(),
              HasSubstr("stuck: no progress after 3 recoveries"));
  EXPECT_THAT(events, HasSubstr("turn not finished in time"));
  EXPECT_EQ(nav.goal_records()[0].recoveries, 3);
  EXPECT_TRUE(turned);
  EXPECT_LE(max_speed_while_turning, 1e-9);
  // Time to give up: 6 s stall, then 3 x (10 s turn timeout + 6 s stall), give or take.
  EXPECT_GT(t, 3 * 16.0);
}

TEST(NavigatorRecovery, ASecondStallAtTheSpotBacksOffAndReplansRoundIt) {
  // The cup again, entered from outside. The first recovery's route leads straight back in
  // (the same stall); the second must not repeat it: back off along the path driven (safe by
  // the cup's true geometry), then ask for a route with the stall spot made costly. Answered
  // with a detour, the goal is reached and the event says which step helped.
  ServerParams params;
  const auto& cp = params.controller;
  NavigatorConfig config;
  Navigator nav(params, config);
  TelemetryFrame frame;
  Pose2 pose{-0.8, 0.0, 0.0};
  Twist2 vel{};
  double t = 0.0;
  std::uint64_t seq = 1;
  double min_cup_clearance = INFINITY;
  double min_x_while_backing = INFINITY, x_at_backoff = NAN;
  double max_v_while_backing = -INFINITY;
  auto cycle = [&] {
    t += kDt;
    const auto scan = scan_of(kCup, pose, config.laser_mount, t, seq++);
    const Twist2 cmd = nav.step(t, base_at(pose, t, vel), &scan, &frame);
    if (nav.diagnostics().recovery == RecoveryPhase::BackingOff) {
      if (std::isnan(x_at_backoff)) x_at_backoff = pose.x;
      min_x_while_backing = std::min(min_x_while_backing, pose.x);
      max_v_while_backing = std::max(max_v_while_backing, cmd.v);
      EXPECT_STREQ(frame.recovery_phase, "backing_off");
    }
    vel = cmd;
    pose.x += kDt * vel.v * std::cos(pose.yaw);
    pose.y += kDt * vel.v * std::sin(pose.yaw);
    pose.yaw = wrap_angle(pose.yaw + kDt * vel.omega);
    min_cup_clearance = std::min(min_cup_clearance, cup_distance(pose.x, pose.y) - cp.robot_radius);
  };
  cycle();
  NavCommand goal;
  goal.op = NavOp::Goal;
  goal.pose = {4.0, 0.0, 0.0};
  nav.handle(goal, t);
  answer(nav, {}, t);
  std::vector<PlanRequest> replans;
  for (int i = 0; i < static_cast<int>(200.0 / kDt) && nav.state() != NavState::Reached; ++i) {
    cycle();
    PlanRequest r;
    if (!nav.take_plan_request(&r)) continue;
    replans.push_back(r);
    PlanOutcome o;
    o.id = r.id;
    o.status = PlanOutcomeStatus::Ok;
    o.waypoints[0] = r.start;
    if (replans.size() == 1) {  // straight back through the cup
      o.waypoints[1] = r.goal;
      o.count = 2;
    } else {  // round it on the left
      o.waypoints[1] = {-0.6, 2.0, 0.0};
      o.waypoints[2] = {3.0, 2.0, 0.0};
      o.waypoints[3] = r.goal;
      o.count = 4;
    }
    nav.on_plan_outcome(o, t);
  }
  const std::string events = drain(nav);
  ASSERT_GE(replans.size(), 2u) << events;
  EXPECT_EQ(replans[0].avoid_radius, 0.0);  // step 1: a plain re-plan
  EXPECT_GT(replans[1].avoid_radius, 0.0);  // step 2: round the stall spot
  EXPECT_DOUBLE_EQ(replans[1].avoid_penalty, RecoveryConfig{}.avoid_penalty);
  EXPECT_LT(
      std::hypot(replans[1].avoid_x - replans[0].start.x, replans[1].avoid_y - replans[0].start.y),
      RecoveryConfig{}.reset_distance);  // the same spot
  // It backed off (reversing only, along its own trail; how far is BackOff's test: here the
  // arms stop it early), and then planned from where that left it.
  EXPECT_FALSE(std::isnan(x_at_backoff)) << "no back-off phase";
  EXPECT_LE(max_v_while_backing, 1e-9);
  EXPECT_LE(std::abs(min_x_while_backing - x_at_backoff), 0.5 + 1e-6);
  EXPECT_THAT(events, HasSubstr("back_off_avoid"));
  EXPECT_THAT(events, HasSubstr("backed off"));
  EXPECT_THAT(events, HasSubstr("recovery step back_off_avoid helped"));
  EXPECT_EQ(nav.state(), NavState::Reached) << events << " at " << pose.x << ", " << pose.y;
  ASSERT_EQ(nav.goal_records().size(), 1u);
  EXPECT_EQ(nav.goal_records()[0].helped[1], 1);
  EXPECT_GE(min_cup_clearance, cp.z_safe - 1e-3);  // safe all along, backing off included
}

// D5 (issue 19): the final approach slows as v <= k3 r, and with a goal heading away from the
// approach direction the polar law curves in at 5-50 mm/s: the last 0.1 m before the arrival
// radius then takes longer than stuck_timeout. The progress watch must not call that a stall:
// free-space goals at several headings and distances are reached with no recovery.
TEST(NavigatorRecovery, TheSlowFinalApproachIsNotAStall) {
  ServerParams params;
  NavigatorConfig config;
  constexpr Segment kFarWall[] = {{8.0, -5.0, 8.0, 5.0}};  // the laser sees something
  int cases = 0;
  for (const double yaw : {0.0, 2.0, 2.5, 3.0}) {
    for (const double x : {1.5, 2.0, 2.03, 2.06, 2.5}) {
      Navigator nav(params, config);
      TelemetryFrame frame;
      Pose2 pose{0.0, 0.0, 0.0};
      Twist2 vel{};
      double t = 0.0;
      std::uint64_t seq = 1;
      std::string events;
      auto cycle = [&] {
        t += kDt;
        const auto scan = scan_of(kFarWall, pose, config.laser_mount, t, seq++);
        const Twist2 cmd = nav.step(t, base_at(pose, t, vel), &scan, &frame);
        vel = cmd;
        pose.x += kDt * vel.v * std::cos(pose.yaw);
        pose.y += kDt * vel.v * std::sin(pose.yaw);
        pose.yaw = wrap_angle(pose.yaw + kDt * vel.omega);
        PlanRequest again;
        if (nav.take_plan_request(&again)) {
          PlanOutcome a;
          a.id = again.id;
          a.status = PlanOutcomeStatus::Ok;
          a.count = 2;
          a.waypoints[0] = again.start;
          a.waypoints[1] = again.goal;
          nav.on_plan_outcome(a, t);
        }
        events += drain(nav);
      };
      cycle();
      NavCommand goal;
      goal.op = NavOp::Goal;
      goal.pose = {x, 0.0, yaw};
      nav.handle(goal, t);
      for (int i = 0; i < static_cast<int>(90.0 / kDt) && nav.state() != NavState::Reached; ++i)
        cycle();
      const std::string where = "goal (" + std::to_string(x) + ", 0, " + std::to_string(yaw) + ")";
      EXPECT_EQ(nav.state(), NavState::Reached) << where << "\n" << events;
      EXPECT_THAT(events, ::testing::Not(HasSubstr("no progress"))) << where;
      ASSERT_EQ(nav.goal_records().size(), 1u);
      EXPECT_EQ(nav.goal_records()[0].recoveries, 0) << where;
      EXPECT_LE(std::hypot(pose.x - x, pose.y), params.controller.goal_position_tolerance + 1e-3)
          << where;
      ++cases;
    }
  }
  EXPECT_EQ(cases, 20);
}

}  // namespace
}  // namespace safenav::server
