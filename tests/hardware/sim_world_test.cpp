// SimulatedWorld: deterministic stepping, acceleration limits, the RMP's command timeout,
// collisions with walls and people, and scans that see walls and people.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <utility>
#include <vector>

#include "hardware/sim/simulated_world.hpp"
#include "sim_test_map.hpp"

namespace safenav::hardware::sim {
namespace {

using ::testing::HasSubstr;

PersonConfig person(PersonConfig::Motion motion, double radius, Point2 start) {
  PersonConfig p;
  p.motion = motion;
  p.radius = radius;
  p.start = start;
  return p;
}

PersonConfig walker(double radius, Point2 start, double speed, std::vector<Point2> waypoints) {
  PersonConfig p = person(PersonConfig::Motion::Waypoints, radius, start);
  p.speed = speed;
  p.waypoints = std::move(waypoints);
  return p;
}

PersonConfig bouncer(double radius, Point2 start, Point2 velocity) {
  PersonConfig p = person(PersonConfig::Motion::Bounce, radius, start);
  p.velocity = velocity;
  return p;
}

// These tests check the kinematics, people, collisions and scan geometry with every realistic
// imperfection off (the delay, lag, odometry and laser timing models: sim_realism_test.cpp).
SimulationConfig quiet_config() {
  SimulationConfig c = SimulationConfig::ideal();
  c.laser_noise.range_stddev = 0.0;
  c.laser_noise.dropout_probability = 0.0;
  return c;
}

TEST(SimWorld, SameInputsGiveIdenticalTrajectories) {
  const auto map = test::walled_room();
  SimulationConfig cfg = quiet_config();
  cfg.laser_noise.range_stddev = 0.02;  // noise too must be reproducible from the seed
  cfg.people.push_back(bouncer(0.3, {7.0, 7.0}, {0.7, -0.4}));
  SimulatedWorld a(map, cfg), b(map, cfg);
  a.set_pose({2.0, 2.0, 0.3});
  b.set_pose({2.0, 2.0, 0.3});
  for (int i = 0; i < 300; ++i) {
    const Twist2 cmd{0.5 * std::sin(i * 0.05), 0.8 * std::cos(i * 0.03)};
    a.set_command(cmd);
    b.set_command(cmd);
    a.advance(0.01);
    b.advance(0.01);
  }
  EXPECT_EQ(a.true_pose().x, b.true_pose().x);
  EXPECT_EQ(a.true_pose().y, b.true_pose().y);
  EXPECT_EQ(a.true_pose().yaw, b.true_pose().yaw);
  EXPECT_EQ(a.people()[0].x, b.people()[0].x);
  ASSERT_TRUE(a.latest_scan() && b.latest_scan());
  EXPECT_EQ(a.latest_scan()->sequence, b.latest_scan()->sequence);
  EXPECT_EQ(a.latest_scan()->ranges, b.latest_scan()->ranges);
  EXPECT_NEAR(a.time(), 3.0, 1e-9);
}

TEST(SimWorld, AccelerationIsLimitedAndSpeedSettlesAtTheCommand) {
  const auto map = test::walled_room();
  SimulatedWorld w(map, quiet_config());
  w.set_pose({2.0, 5.0, 0.0});
  const double a_max = w.config().limits.max_linear_acceleration;
  double v_prev = 0.0;
  for (int i = 0; i < 100; ++i) {  // 1 s, refreshing the command like a 100 Hz control loop
    w.set_command({0.8, 0.0});
    w.advance(0.01);
    const double v = w.true_velocity().v;
    EXPECT_LE(v - v_prev, a_max * 0.01 + 1e-9) << "at step " << i;
    v_prev = v;
  }
  EXPECT_NEAR(w.true_velocity().v, 0.8, 1e-9);  // 0.8 m/s is reached after 0.8 s at 1 m/s²
  // Distance covered: ramp 0.8 s (0.32 m) + 0.2 s at 0.8 m/s (0.16 m) = 0.48 m (±one step).
  EXPECT_NEAR(w.true_pose().x - 2.0, 0.48, 0.8 * 0.01 + 1e-6);
}

TEST(SimWorld, CommandsBeyondTheOperatingLimitAreClamped) {
  const auto map = test::walled_room();
  SimulatedWorld w(map, quiet_config());
  w.set_pose({1.5, 5.0, 0.0});
  for (int i = 0; i < 300; ++i) {
    w.set_command({5.0, 0.0});
    w.advance(0.01);
  }
  EXPECT_LE(w.true_velocity().v, w.config().limits.max_forward_speed + 1e-9);
}

TEST(SimWorld, BaseStopsOnItsOwnAfterTheCommandTimeout) {
  const auto map = test::walled_room();
  SimulatedWorld w(map, quiet_config());
  w.set_pose({2.0, 5.0, 0.0});
  for (int i = 0; i < 100; ++i) {
    w.set_command({0.6, 0.0});
    w.advance(0.01);
  }
  ASSERT_NEAR(w.true_velocity().v, 0.6, 1e-9);
  // Commands stop arriving: the base holds the last one for command_timeout, then brakes.
  w.advance(w.config().command_timeout - 0.02);
  EXPECT_FALSE(w.command_timed_out());
  EXPECT_NEAR(w.true_velocity().v, 0.6, 1e-9);
  w.advance(0.04);
  EXPECT_TRUE(w.command_timed_out());
  const double brake_time = 0.6 / w.config().limits.max_linear_acceleration;
  w.advance(brake_time + 0.02);
  EXPECT_NEAR(w.true_velocity().v, 0.0, 1e-9);
  EXPECT_DOUBLE_EQ(w.base_state().last_command.v, 0.0);
}

TEST(SimWorld, NonFiniteCommandMeansStop) {
  const auto map = test::walled_room();
  SimulatedWorld w(map, quiet_config());
  w.set_pose({2.0, 5.0, 0.0});
  w.set_command({std::nan(""), 0.0});
  w.advance(0.5);
  EXPECT_EQ(w.true_velocity().v, 0.0);
  EXPECT_TRUE(std::isfinite(w.true_pose().x));
}

TEST(SimWorld, DrivingIntoAWallIsReportedAndStopsTheRobot) {
  const auto map = test::walled_room();  // walls at x in [9.5, 10] m
  SimulatedWorld w(map, quiet_config());
  w.set_pose({8.0, 5.0, 0.0});
  for (int i = 0; i < 500 && !w.collision(); ++i) {
    w.set_command({1.0, 0.0});
    w.advance(0.01);
  }
  ASSERT_TRUE(w.collision());
  EXPECT_THAT(w.collision()->what, HasSubstr("blocking cell"));
  // Contact happens when the disc edge reaches the wall face x = 9.5 m (within one step).
  EXPECT_NEAR(w.true_pose().x + w.config().robot_radius, 9.5, 0.011);
  EXPECT_EQ(w.true_velocity().v, 0.0);
  const double x_at_contact = w.true_pose().x;
  w.set_command({1.0, 0.0});
  w.advance(1.0);
  EXPECT_EQ(w.true_pose().x, x_at_contact) << "a robot in contact must not drive on";
  ASSERT_FALSE(w.base_state().faults.empty());
  EXPECT_THAT(w.base_state().faults[0], HasSubstr("collision"));
  w.set_pose({5.0, 5.0, 0.0});
  EXPECT_FALSE(w.collision());
}

TEST(SimWorld, WalkingPersonHitsAStandingRobot) {
  const auto map = test::walled_room();
  SimulationConfig cfg = quiet_config();
  cfg.people.push_back(walker(0.25, {5.0, 8.0}, 1.0, {{5.0, 2.0}}));
  SimulatedWorld w(map, cfg);
  w.set_pose({5.0, 5.0, 0.0});
  w.advance(5.0);
  ASSERT_TRUE(w.collision());
  EXPECT_THAT(w.collision()->what, HasSubstr("person 0"));
  // First contact when the centre distance drops below 0.25 + 0.40 m: y = 5.65 m at t = 2.35 s.
  EXPECT_NEAR(w.collision()->time, (8.0 - 5.0 - 0.65) / 1.0, 0.011);
}

TEST(SimWorld, PeopleWalkBetweenWaypointsAtTheirSpeed) {
  const auto map = test::walled_room();
  SimulationConfig cfg = quiet_config();
  cfg.people.push_back(walker(0.2, {2.0, 8.0}, 0.5, {{6.0, 8.0}, {2.0, 8.0}}));
  SimulatedWorld w(map, cfg);
  w.set_pose({5.0, 3.0, 0.0});
  w.advance(4.0);  // 2 m of the 4 m leg
  EXPECT_NEAR(w.people()[0].x, 4.0, 1e-9);
  EXPECT_NEAR(w.people()[0].vx, 0.5, 1e-12);
  w.advance(6.0);  // 5 m total: end of the leg, 1 m back
  EXPECT_NEAR(w.people()[0].x, 5.0, 1e-9);
  EXPECT_NEAR(w.people()[0].vx, -0.5, 1e-12);
  EXPECT_FALSE(w.collision());
}

TEST(SimWorld, BouncingPersonStaysInsideTheRoom) {
  const auto map = test::walled_room();
  SimulationConfig cfg = quiet_config();
  cfg.people.push_back(bouncer(0.3, {7.0, 7.0}, {1.3, 0.9}));
  SimulatedWorld w(map, cfg);
  w.set_pose({2.0, 2.0, 0.0});
  for (int i = 0; i < 3000; ++i) {
    w.advance(0.01);
    const auto& p = w.people()[0];
    ASSERT_GT(p.x - p.radius, 0.5 - 0.02) << "t = " << w.time();
    ASSERT_LT(p.x + p.radius, 9.5 + 0.02) << "t = " << w.time();
    ASSERT_GT(p.y - p.radius, 0.5 - 0.02) << "t = " << w.time();
    ASSERT_LT(p.y + p.radius, 9.5 + 0.02) << "t = " << w.time();
  }
  EXPECT_NEAR(std::hypot(w.people()[0].vx, w.people()[0].vy), std::hypot(1.3, 0.9), 1e-12);
}

TEST(SimWorld, ScansArePublishedAtTheLaserPeriodAndSeeWallsAndPeople) {
  const auto map = test::walled_room();
  SimulationConfig cfg = quiet_config();
  cfg.laser_mount = {0.25, 0.0, 0.0};
  cfg.people.push_back(person(PersonConfig::Motion::Still, 0.3, {5.0, 7.0}));
  SimulatedWorld w(map, cfg);
  w.set_pose({4.75, 5.0, 0.0});  // laser at (5, 5) looking along +x
  w.advance(1.0);
  ASSERT_TRUE(w.latest_scan());
  const LaserScan& s = *w.latest_scan();
  const auto& g = cfg.laser;
  // 1.0 s / 25 ms = 40 periods: scans at t = 0, 0.025, ..., 1.0 → 41 scans, newest stamped 1.0.
  EXPECT_EQ(s.sequence, 40u);
  EXPECT_NEAR(s.stamp, 1.0, 1e-9);
  ASSERT_EQ(static_cast<int>(s.ranges.size()), g.last_step - g.first_step + 1);
  EXPECT_NEAR(s.angle_increment, 2.0 * std::numbers::pi / g.steps_per_revolution, 1e-15);
  const auto beam_at = [&](double angle) {
    return static_cast<std::size_t>(std::lround((angle - s.angle_min) / s.angle_increment));
  };
  // Ahead (+x): wall face at x = 9.5 m, 4.5 m away. Right (-y): wall face y = 0.5, 4.5 m away.
  EXPECT_NEAR(s.ranges[beam_at(0.0)], 4.5, 0.05);
  EXPECT_NEAR(s.ranges[beam_at(-std::numbers::pi / 2)], 4.5, 0.05);
  // Left (+y): the person at (5, 7), radius 0.3 → surface 1.7 m away (wall would be 4.5 m).
  EXPECT_NEAR(s.ranges[beam_at(std::numbers::pi / 2)], 1.7, 0.05);
}

TEST(SimWorld, InvalidConfigurationIsRejectedWithFieldNameAndRule) {
  const auto map = test::walled_room();
  SimulationConfig cfg = quiet_config();
  cfg.limits.max_forward_speed = 4.0;
  try {
    SimulatedWorld w(map, cfg);
    FAIL() << "max_forward_speed above the RMP 200 hardware maximum was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("limits.max_forward_speed = 4 m/s is invalid"));
  }
  cfg = quiet_config();
  cfg.robot_radius = std::nan("");
  EXPECT_THROW(SimulatedWorld(map, cfg), std::invalid_argument);
  cfg = quiet_config();
  cfg.people.push_back(person(PersonConfig::Motion::Still, -1.0, {1.0, 1.0}));
  try {
    SimulatedWorld w(map, cfg);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("people[0].radius"));
  }
  SimulatedWorld w(map, quiet_config());
  EXPECT_THROW(w.advance(-1.0), std::invalid_argument);
  EXPECT_THROW(w.set_pose({std::nan(""), 0, 0}), std::invalid_argument);
}

}  // namespace
}  // namespace safenav::hardware::sim
