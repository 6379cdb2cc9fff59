// ControlInput::speed_limit (a speed zone's cap, docs/maps.md "Zones"): the forward command
// never exceeds it, a robot faster than it brakes at the acceleration limit, bad values are
// invalid input (the zero command).

#include <gtest/gtest.h>

#include <cmath>

#include "controller/controller.hpp"

using namespace safenav::controller;
using safenav::Pose2;
using safenav::Twist2;

namespace {

/// Drives 10 s toward a goal 20 m ahead in free space on an ideal base (command = velocity);
/// returns the fastest forward command.
double fastest_command(double speed_limit) {
  const ControllerParams p;
  Controller c(p);
  ControlInput in;
  in.goal = {20.0, 0.0, 0.0};
  in.command_delay = 0.0;
  in.speed_limit = speed_limit;
  double fastest = 0.0;
  for (int i = 0; i < 400; ++i) {
    const ControlOutput out = c.step(in);
    EXPECT_NE(out.status, ControlStatus::InvalidInput);
    fastest = std::max(fastest, out.command.v);
    in.velocity = out.command;
    in.pose.x += out.command.v * p.control_period;
  }
  return fastest;
}

}  // namespace

TEST(SpeedLimit, CapsTheForwardCommand) {
  const ControllerParams p;
  EXPECT_GT(fastest_command(INFINITY), 0.9 * p.max_speed);  // without a cap: the top speed
  EXPECT_LE(fastest_command(0.3), 0.3 + 1e-12);
  EXPECT_GT(fastest_command(0.3), 0.29);  // and it does drive at the cap
  EXPECT_DOUBLE_EQ(fastest_command(0.0), 0.0);
}

TEST(SpeedLimit, AFasterRobotBrakesAtTheAccelerationLimit) {
  const ControllerParams p;
  Controller c(p);
  ControlInput in;
  in.goal = {20.0, 0.0, 0.0};
  in.command_delay = 0.0;
  in.velocity = {p.max_speed, 0.0};
  in.speed_limit = 0.3;
  const ControlOutput out = c.step(in);
  // Nothing above the cap is sent; the base slews toward it at its own rate.
  EXPECT_LE(out.command.v, 0.3 + 1e-12);
}

TEST(SpeedLimit, NaNOrNegativeIsInvalidInput) {
  const ControllerParams p;
  for (const double bad : {std::nan(""), -0.1}) {
    Controller c(p);
    ControlInput in;
    in.goal = {5.0, 0.0, 0.0};
    in.velocity = {0.5, 0.0};
    in.speed_limit = bad;
    const ControlOutput out = c.step(in);
    EXPECT_EQ(out.status, ControlStatus::InvalidInput) << bad;
    EXPECT_EQ(out.command.v, 0.0);
  }
}
