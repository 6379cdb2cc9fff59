// Teleop (issue 19 item 1) in the Navigator: a command drives for kTeleopValidity and then the
// robot stops unless it is renewed; it pauses a goal, which Resume continues; the emergency
// stop ends it; without fresh data nothing moves. Closed loop on the simulated real base (50 ms
// delay, lag, drifting odometry, late laser): a driver holding full speed toward the depot's
// walls never brings the robot within z_safe of them (true pose against the map's clearance).

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "hardware/sim/simulated_world.hpp"
#include "maps/clearance_map.hpp"
#include "maps/default_map.hpp"
#include "maps/occupancy_map.hpp"
#include "server/nav/navigator.hpp"
#include "tests/server/base_state_stub.hpp"

namespace safenav::server {
namespace {

using testing::base_at;
using ::testing::HasSubstr;
using testing::open_field_scan;

constexpr double kDt = 0.025;

struct Fixture {
  ServerParams params;
  Navigator nav{params, NavigatorConfig{}};
  TelemetryFrame frame;
  double t{100.0};
  std::uint64_t seq{1};
  Pose2 pose{};
  Twist2 velocity{};

  // One cycle; the base follows the command exactly (enough for the state machine).
  Twist2 step(bool with_scan = true) {
    t += kDt;
    const auto scan = open_field_scan(t, seq++);
    const Twist2 cmd = nav.step(t, base_at(pose, t, velocity), with_scan ? &scan : nullptr, &frame);
    velocity = cmd;
    pose.x += cmd.v * kDt * std::cos(pose.yaw);
    pose.y += cmd.v * kDt * std::sin(pose.yaw);
    pose.yaw += cmd.omega * kDt;
    return cmd;
  }
  void teleop(double v, double omega) {
    NavCommand c;
    c.op = NavOp::Teleop;
    c.twist = {v, omega};
    nav.handle(c, t);
  }
  void send(NavOp op) {
    NavCommand c;
    c.op = op;
    c.reason.assign("test");
    nav.handle(c, t);
  }
  std::string events() {
    std::string all;
    NavEvent e;
    while (nav.take_event(&e)) all += std::string(e.message.c_str()) + "\n";
    return all;
  }
};

TEST(Teleop, ACommandDrivesForHalfASecondThenTheRobotStops) {
  Fixture f;
  f.step();
  f.teleop(0.5, 0.2);
  const double sent = f.t;
  Twist2 cmd;
  while (f.t + kDt < sent + kTeleopValidity - 1e-9) cmd = f.step();
  EXPECT_GT(cmd.v, 0.1) << "drives while the command is valid";
  EXPECT_GT(cmd.omega, 0.0);
  EXPECT_EQ(f.frame.nav, NavState::Teleop);
  EXPECT_TRUE(f.frame.teleop);
  EXPECT_DOUBLE_EQ(f.frame.teleop_request.v, 0.5);
  EXPECT_THAT(f.events(), HasSubstr("teleop: driving by hand"));
  // The first cycle at or after sent + 0.5 s commands zero: the base brakes at its limit.
  cmd = f.step();
  ASSERT_GE(f.t, sent + kTeleopValidity - 1e-9);
  EXPECT_EQ(cmd.v, 0.0);
  EXPECT_EQ(cmd.omega, 0.0);
  EXPECT_FALSE(f.nav.teleop_active());
  EXPECT_FALSE(f.frame.teleop);
  EXPECT_EQ(f.frame.nav, NavState::Idle);
  EXPECT_THAT(f.events(), HasSubstr("teleop ended: no command for 0.5 s"));
  for (int i = 0; i < 40; ++i) EXPECT_EQ(f.step().v, 0.0) << "stays stopped";
}

TEST(Teleop, RenewedCommandsKeepDriving) {
  Fixture f;
  f.step();
  Twist2 cmd;
  for (int i = 0; i < 120; ++i) {  // 3 s, renewed at 10 Hz
    if (i % 4 == 0) f.teleop(0.4, 0.0);
    cmd = f.step();
    if (i > 40) {
      EXPECT_NEAR(cmd.v, 0.4, 1e-6) << i;
    }
  }
  EXPECT_TRUE(f.nav.teleop_active());
}

TEST(Teleop, AZeroCommandStopsAtOnce) {
  Fixture f;
  f.step();
  for (int i = 0; i < 40; ++i) {
    if (i % 4 == 0) f.teleop(0.4, 0.0);
    f.step();
  }
  f.teleop(0.0, 0.0);  // the UI sends this when the key or pad is released
  const Twist2 cmd = f.step();
  // From 0.4 m/s the filter asks for the fastest deceleration the box allows.
  EXPECT_LT(cmd.v, 0.4);
  EXPECT_EQ(f.frame.teleop_limit, std::string("acceleration"));
}

TEST(Teleop, PausesTheGoalAndResumeContinuesIt) {
  Fixture f;
  f.step();
  NavCommand g;
  g.op = NavOp::Goal;
  g.pose = {3.0, 0.0, 0.0};
  f.nav.handle(g, f.t);
  PlanRequest r;
  ASSERT_TRUE(f.nav.take_plan_request(&r));
  PlanOutcome o;
  o.id = r.id;
  o.status = PlanOutcomeStatus::Ok;
  o.count = 2;
  o.waypoints[0] = r.start;
  o.waypoints[1] = r.goal;
  f.nav.on_plan_outcome(o, f.t);
  for (int i = 0; i < 10; ++i) f.step();
  ASSERT_EQ(f.nav.state(), NavState::Driving);
  f.teleop(0.0, 0.5);
  f.step();
  EXPECT_EQ(f.nav.state(), NavState::Paused);
  EXPECT_EQ(f.frame.nav, NavState::Teleop);
  EXPECT_TRUE(f.frame.has_goal) << "the goal is kept";
  EXPECT_THAT(f.events(), HasSubstr("paused: teleop took over"));
  for (int i = 0; i < 30; ++i) f.step();  // teleop expires: the goal stays paused
  EXPECT_EQ(f.frame.nav, NavState::Paused);
  f.send(NavOp::Resume);
  EXPECT_EQ(f.nav.state(), NavState::Driving);
  Twist2 cmd;
  for (int i = 0; i < 40; ++i) cmd = f.step();
  EXPECT_GT(cmd.v, 0.0) << "drives the goal again";
}

TEST(Teleop, EstopEndsItAndAQueuedCommandIsIgnored) {
  Fixture f;
  f.step();
  f.teleop(0.5, 0.0);
  f.step();
  f.send(NavOp::Estop);
  EXPECT_FALSE(f.nav.teleop_active());
  f.teleop(0.5, 0.0);
  EXPECT_FALSE(f.nav.teleop_active());
  EXPECT_EQ(f.step().v, 0.0);
}

TEST(Teleop, WithoutAFreshScanNothingMoves) {
  Fixture f;
  f.step();
  f.teleop(0.5, 0.3);
  const Twist2 cmd = f.step(/*with_scan=*/false);
  EXPECT_EQ(cmd.v, 0.0);
  EXPECT_EQ(cmd.omega, 0.0);
  EXPECT_EQ(f.frame.teleop_limit, std::string("fault"));
}

// A pose at least `clear` [m] from any wall, drawn from `rng`.
Pose2 open_pose(const maps::ClearanceMap& field, std::mt19937_64& rng, double clear) {
  const auto& fr = field.frame();
  std::uniform_real_distribution<double> x(fr.origin.x, fr.origin.x + fr.width * fr.resolution);
  std::uniform_real_distribution<double> y(fr.origin.y, fr.origin.y + fr.height * fr.resolution);
  std::uniform_real_distribution<double> yaw(-M_PI, M_PI);
  for (;;) {
    const Pose2 p{x(rng), y(rng), yaw(rng)};
    if (field.clearance(p.x, p.y) >= clear) return p;
  }
}

// Drives at full speed in a random direction from a random open pose on the depot (and, for
// odd seeds, turning gently), renewing the command at 10 Hz as the UI does, for 12 s each.
TEST(TeleopSafety, FullSpeedAtTheWallsOfTheDepotNeverReachesZSafeOnTheSimulatedRealBase) {
  const auto map = maps::OccupancyMap::load(maps::default_map_yaml());
  const maps::ClearanceMap field(map);
  ServerParams params;
  double smallest = std::numeric_limits<double>::infinity();
  int came_close = 0;
  constexpr int kRuns = 12;
  for (int seed = 1; seed <= kRuns; ++seed) {
    hardware::sim::SimulationConfig sim;  // the simulated real base (not ideal())
    sim.robot_radius = params.controller.robot_radius;
    sim.seed = static_cast<std::uint64_t>(seed);
    hardware::sim::SimulatedWorld world(map, sim);
    std::mt19937_64 rng(static_cast<std::uint64_t>(seed));
    world.set_pose(open_pose(field, rng, 1.2));
    Navigator nav(params, NavigatorConfig{});
    TelemetryFrame frame;
    double t = 0.0;
    double run_smallest = std::numeric_limits<double>::infinity();
    const double omega = seed % 2 == 0 ? 0.0 : 0.25;
    for (int k = 0; k < 500; ++k) {
      world.advance(kDt);
      t += kDt;
      if (k >= 8 && k % 4 == 0) {
        NavCommand c;
        c.op = NavOp::Teleop;
        c.twist = {params.controller.max_speed, omega};
        nav.handle(c, t);
      }
      const auto& scan = world.latest_scan();
      world.set_command(nav.step(t, world.base_state(), scan ? &*scan : nullptr, &frame));
      const Pose2& p = world.true_pose();
      run_smallest = std::min(run_smallest,
                              field.clearance_bilinear(p.x, p.y) - params.controller.robot_radius);
      ASSERT_FALSE(world.collision().has_value()) << "seed " << seed;
    }
    smallest = std::min(smallest, run_smallest);
    if (run_smallest < params.controller.z_safe + 0.25) ++came_close;
    std::printf("seed %d: smallest true clearance %.3f m (z_safe %.2f m)\n", seed, run_smallest,
                params.controller.z_safe);
  }
  EXPECT_GE(smallest, params.controller.z_safe - 1e-3);
  EXPECT_GE(came_close, kRuns / 2) << "most runs drove right up to a wall";
}

}  // namespace
}  // namespace safenav::server
