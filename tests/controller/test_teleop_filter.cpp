// The teleop safety filter (Controller::filter): passes a command unchanged where nothing
// limits it, names the limit that changed it, refuses bad input, and in closed loop (laser,
// acceleration-limited base, a delay) never lets a driver who holds "full speed ahead" reach
// z_safe of a wall or a pillar; the clearance is measured on the simulated world, not on what
// the controller saw.
#include <gtest/gtest.h>

#include <cmath>
#include <deque>
#include <limits>
#include <vector>

#include "controller/controller.hpp"
#include "controller/obstacles.hpp"
#include "controller/tools/sim_world.hpp"
#include "controller/unicycle_model.hpp"

using namespace safenav::controller;
using safenav::Pose2;
using safenav::Twist2;

namespace {

ControlInput moving(Twist2 velocity) {
  ControlInput in;
  in.velocity = velocity;
  return in;
}

}  // namespace

TEST(TeleopFilter, FreeSpaceCommandWithinReachPassesUnchanged) {
  const ControllerParams p;
  Controller c(p);
  const FilterOutput f = c.filter(moving({0.3, 0.2}), {0.31, 0.21});
  ASSERT_EQ(f.control.status, ControlStatus::Ok);
  EXPECT_NEAR(f.control.command.v, 0.31, 1e-9);
  EXPECT_NEAR(f.control.command.omega, 0.21, 1e-9);
  EXPECT_EQ(f.limit, FilterLimit::None);
  EXPECT_EQ(f.obstacle, -1);
}

TEST(TeleopFilter, AStepBeyondTheAccelerationLimitIsRampedAndSaysSo) {
  const ControllerParams p;
  Controller c(p);
  const FilterOutput f = c.filter(moving({0.0, 0.0}), {0.8, 0.0});
  ASSERT_EQ(f.control.status, ControlStatus::Ok);
  EXPECT_NEAR(f.control.command.v, p.max_linear_acceleration * p.control_period, 1e-9);
  EXPECT_EQ(f.limit, FilterLimit::Acceleration);
}

TEST(TeleopFilter, BackingUpIsRefusedWhileTheLaserCannotSeeBehind) {
  ControllerParams p;
  ASSERT_EQ(p.max_reverse_speed, 0.0);
  Controller c(p);
  const FilterOutput f = c.filter(moving({0.0, 0.0}), {-0.3, 0.0});
  EXPECT_EQ(f.control.command.v, 0.0);
  EXPECT_EQ(f.limit, FilterLimit::NoReverse);
}

TEST(TeleopFilter, TheYawRateLimitIsNamed) {
  const ControllerParams p;
  Controller c(p);
  const FilterOutput f = c.filter(moving({0.0, p.max_yaw_rate}), {0.0, 10.0});
  EXPECT_NEAR(f.control.command.omega, p.max_yaw_rate, 1e-9);
  EXPECT_EQ(f.limit, FilterLimit::YawRate);
}

TEST(TeleopFilter, AnObstacleAheadCapsTheSpeedAndIsNamed) {
  const ControllerParams p;
  Controller c(p);
  ControlInput in = moving({0.5, 0.0});
  in.obstacles.push({2.0, 0.5, 0.05});   // to the left, not in the way
  in.obstacles.push({0.85, 0.0, 0.02});  // h = 0.13 m: less than the 0.25 m braking distance
  const FilterOutput f = c.filter(in, {0.8, 0.0});
  ASSERT_TRUE(f.control.status == ControlStatus::Ok ||
              f.control.status == ControlStatus::Infeasible);
  EXPECT_LT(f.control.command.v, 0.5);
  EXPECT_TRUE(f.limit == FilterLimit::BrakingBound || f.limit == FilterLimit::Barrier ||
              f.limit == FilterLimit::Infeasible)
      << to_string(f.limit);
  EXPECT_EQ(f.obstacle, 1);
}

TEST(TeleopFilter, BadInputStopsWithFault) {
  const ControllerParams p;
  Controller c(p);
  EXPECT_EQ(c.filter(moving({0.3, 0.0}), {std::nan(""), 0.0}).limit, FilterLimit::Fault);
  const FilterOutput f = c.filter(moving({0.3, 0.0}), {std::nan(""), 0.0});
  EXPECT_EQ(f.control.status, ControlStatus::InvalidInput);
  EXPECT_EQ(f.control.command.v, 0.0);
  EXPECT_EQ(f.control.command.omega, 0.0);
  ControlInput in = moving({0.3, 0.0});
  in.command_delay = 1.0;  // beyond max_actuation_delay
  EXPECT_EQ(c.filter(in, {0.3, 0.0}).control.status, ControlStatus::DelayExceeded);
}

// Closed loop: a driver holds full speed (and, in the second half, a turn toward the wall)
// at a wall with a pillar in front of it, with two periods of command delay and a scan one
// period old. The true gap to the wall and the pillar stays >= z_safe.
TEST(TeleopFilter, FullSpeedAtAWallNeverReachesZSafe) {
  ControllerParams p;
  Controller c(p);
  sim::LaserSpec laser;
  const std::vector<sim::Segment> walls = {{4.0, -3.0, 4.0, 3.0}};
  const std::vector<sim::Circle> pillars = {{2.6, 0.6, 0.15}};
  UnicycleModel base(p.limits(), {0.0, 0.0, 0.0});
  constexpr int kDelay = 2;
  std::deque<Twist2> in_flight;
  Twist2 applied{};
  std::vector<float> ranges;
  Pose2 seen_pose = base.pose();
  double smallest = std::numeric_limits<double>::infinity();
  double fastest = 0.0;
  int limited = 0;
  const ExtractionSettings extraction{p.scan_sectors, p.scan_influence_range, p.point_radius};
  for (int k = 0; k < 800; ++k) {  // 20 s
    sim::simulate_scan(seen_pose, pillars, walls, laser, ranges);
    const ScanView view{ranges,          laser.angle_min, laser.angle_increment,
                        laser.range_min, laser.range_max, {}};
    ControlInput in;
    in.pose = base.pose();
    in.velocity = base.velocity();
    in.obstacles = extract_obstacles(view, extraction);
    in.scan_age = p.control_period;
    in.command_delay = kDelay * p.control_period;
    const Twist2 wanted = k < 400 ? Twist2{p.max_speed, 0.0} : Twist2{p.max_speed, 0.6};
    const FilterOutput f = c.filter(in, wanted);
    if (f.limit != FilterLimit::None && f.limit != FilterLimit::Acceleration) ++limited;
    seen_pose = base.pose();
    in_flight.push_back(f.control.command);
    if (static_cast<int>(in_flight.size()) > kDelay) {
      applied = in_flight.front();
      in_flight.pop_front();
    }
    for (int j = 0; j < 5; ++j) {
      base.step(applied, p.control_period / 5);
      smallest = std::min({smallest, sim::wall_clearance(base.pose(), p.robot_radius, walls),
                           sim::true_clearance(base.pose(), p.robot_radius, pillars)});
      fastest = std::max(fastest, base.velocity().v);
    }
  }
  EXPECT_GE(smallest, p.z_safe - sim::kClearanceTolerance);
  EXPECT_LT(smallest, p.z_safe + 0.35) << "drove up to the wall, not stopping far off";
  EXPECT_GT(fastest, 0.5) << "the free stretch is driven at speed";
  EXPECT_GT(limited, 0) << "the barriers did the limiting";
}
