// Controller: statuses, command limits, barrier rows at the optimum, arrival, mode hysteresis,
// the paper's Fig. 2 and a Monte-Carlo subset (zero clearance violations).

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "controller/cbf.hpp"
#include "controller/controller.hpp"
#include "controller/tools/fig2_scenario.hpp"
#include "controller/tools/sim_world.hpp"
#include "test_seed.hpp"

using namespace safenav::controller;
using safenav::Pose2;
using safenav::Twist2;

namespace {

ControlInput at_rest(Pose2 pose, Pose2 goal) {
  ControlInput in;
  in.pose = pose;
  in.goal = goal;
  return in;
}

}  // namespace

TEST(Controller, NonFiniteInputBrakesWithInvalidInput) {
  const ControllerParams p;
  Controller c(p);
  ControlInput in = at_rest({0, 0, 0}, {5, 0, 0});
  in.velocity = {0.5, 0.4};
  in.pose.x = std::nan("");
  ControlOutput out = c.step(in);
  EXPECT_EQ(out.status, ControlStatus::InvalidInput);
  // The zero command: the base brakes at its own limit, soonest under an actuation delay.
  EXPECT_EQ(out.command.v, 0.0);
  EXPECT_EQ(out.command.omega, 0.0);
  in.pose.x = 0.0;
  in.obstacles.push({1.0, std::numeric_limits<double>::infinity(), 0.1});
  EXPECT_EQ(c.step(in).status, ControlStatus::InvalidInput);
  in.obstacles.size = kMaxObstacles + 5;
  EXPECT_EQ(c.step(in).status, ControlStatus::InvalidInput);
}

TEST(Controller, FreeSpaceDrivesTowardTheGoalWithinTheReachableBox) {
  const ControllerParams p;
  Controller c(p);
  ControlInput in = at_rest({0, 0, 0}, {5, 1, 0});
  in.velocity = {0.3, 0.0};
  const ControlOutput out = c.step(in);
  ASSERT_EQ(out.status, ControlStatus::Ok);
  EXPECT_EQ(out.qp_status, QpStatus::Optimal);
  EXPECT_EQ(out.mode, SteeringMode::GoToTarget);
  const double dv = p.max_linear_acceleration * p.control_period;
  EXPECT_NEAR(out.command.v, 0.3 + dv, 1e-9) << "accelerates as fast as allowed";
  EXPECT_GT(out.command.omega, 0.0) << "the goal is to the left";
  EXPECT_LE(std::abs(out.command.omega), p.max_angular_acceleration * p.control_period + 1e-12);
  EXPECT_TRUE(std::isinf(out.min_clearance));
  EXPECT_LT(out.alpha1, 0.0);
  EXPECT_LT(out.alpha2, 0.0);
}

TEST(Controller, RandomInputsGiveCommandsInsideLimitsThatKeepEveryBarrierRow) {
  const unsigned seed = test_seed();
  std::mt19937 rng(seed);
  auto uniform = [&](double lo, double hi) {
    return std::uniform_real_distribution<>(lo, hi)(rng);
  };
  const ControllerParams p;
  const double dv = p.max_linear_acceleration * p.control_period;
  const double dw = p.max_angular_acceleration * p.control_period;
  for (int trial = 0; trial < 3000; ++trial) {
    Controller c(p);
    ControlInput in = at_rest({uniform(-3, 3), uniform(-3, 3), uniform(-3, 3)},
                              {uniform(-3, 3), uniform(-3, 3), uniform(-3, 3)});
    in.velocity = {uniform(0, p.max_speed), uniform(-p.max_yaw_rate, p.max_yaw_rate)};
    const int n = static_cast<int>(uniform(0, kMaxObstacles));
    for (int i = 0; i < n; ++i)
      in.obstacles.push({uniform(-4, 4), uniform(-4, 4), uniform(0, 0.3)});
    const ControlOutput out = c.step(in);
    SCOPED_TRACE(::testing::Message() << "seed " << seed << " trial " << trial);
    ASSERT_NE(out.status, ControlStatus::SolverFailed);
    ASSERT_NE(out.status, ControlStatus::InvalidInput);
    EXPECT_GE(out.command.v, -p.max_reverse_speed - 1e-12);
    EXPECT_LE(out.command.v, p.max_speed + 1e-12);
    EXPECT_LE(std::abs(out.command.omega), p.max_yaw_rate + 1e-12);
    if (out.status == ControlStatus::Infeasible) {
      EXPECT_EQ(out.command.v, 0.0) << "the fallback sends v = 0";
      continue;
    }
    ASSERT_EQ(out.status, ControlStatus::Ok);
    EXPECT_LE(std::abs(out.command.v - in.velocity.v), dv + 1e-9);
    EXPECT_LE(std::abs(out.command.omega - in.velocity.omega), dw + 1e-9);
    const double brake = std::max(0.0, in.velocity.v - dv);
    for (const Obstacle& o : in.obstacles.view()) {
      const Barrier b = barrier(o, p.robot_radius, p.z_safe);
      // Each row holds, relaxed at most to what the hardest braking the base can do gives.
      const double h_dot = b.rate.at(out.command);
      const double h_dot_brake = b.rate.at({brake, out.command.omega});
      const bool zeroing = h_dot >= std::min(-p.cbf_alpha * b.h, h_dot_brake) - 1e-6;
      const bool reciprocal = p.cbf_reciprocal == 0 || b.h <= 0 ||
                              h_dot >= std::min(-p.cbf_gamma * b.h * b.h * b.h, h_dot_brake) - 1e-6;
      EXPECT_TRUE(zeroing && reciprocal)
          << "v " << out.command.v << " brake " << brake << " h " << b.h << " hdot " << h_dot;
      // The braking-distance bound holds for Ok commands, unless the command is the brake
      // (the final in-place turn brakes without a QP).
      // (The bound takes the largest true speed the measurement error allows.)
      const BrakingModel m{p.control_period, p.max_linear_acceleration,  in.velocity.omega,
                           p.max_yaw_rate,   p.max_angular_acceleration, p.safety_margin,
                           p.velocity_lag};
      const double eps = p.speed_measurement_error / (1.0 - p.speed_measurement_error);
      const double v0_high = in.velocity.v * (1.0 + eps);
      const double u_upper = std::min(in.velocity.v + dv, p.max_speed);
      BrakingModel hold = m;
      hold.yaw_rate_held = true;
      const bool held = std::abs(out.command.omega) <= std::abs(in.velocity.omega) + 1e-12 &&
                        out.command.v <= braking_speed_bound(b, v0_high, u_upper, hold) + 1e-9;
      EXPECT_TRUE(out.command.v <= braking_speed_bound(b, v0_high, u_upper, m) + 1e-9 || held ||
                  (out.aligning && std::abs(out.command.v - brake) < 1e-12))
          << "v " << out.command.v << " bound " << braking_speed_bound(b, v0_high, u_upper, m);
    }
  }
}

TEST(Controller, ArrivalLatchAndFinalTurnInPlace) {
  const ControllerParams p;
  Controller c(p);
  ControlInput in = at_rest({0.01, 0.0, 0.5}, {0, 0, 0});
  ControlOutput out = c.step(in);
  EXPECT_EQ(out.status, ControlStatus::Ok);
  EXPECT_TRUE(out.aligning);
  EXPECT_EQ(out.command.v, 0.0);
  EXPECT_LT(out.command.omega, 0.0) << "turns toward the goal heading";
  in.pose.yaw = 0.01;
  EXPECT_EQ(c.step(in).status, ControlStatus::GoalReached);
  in.pose.x = 0.1;  // a small push does not re-arm (latch)
  EXPECT_EQ(c.step(in).status, ControlStatus::GoalReached);
  in.pose.x = 1.0;  // a large one does
  EXPECT_EQ(c.step(in).status, ControlStatus::Ok);
}

TEST(Controller, IntermediateWaypointIsNotSlowedDownFor) {
  const ControllerParams p;
  // 0.9 m ahead: inside the slow-down radius of a final goal (v <= k3 r = 0.45 m/s, reached
  // at the deceleration limit).
  for (bool final_goal : {true, false}) {
    Controller c(p);
    ControlInput in = at_rest({0.0, 0.0, 0.0}, {0.9, 0.0, 0.0});
    in.final_goal = final_goal;
    in.velocity = {0.5, 0.0};
    const ControlOutput out = c.step(in);
    EXPECT_EQ(out.status, ControlStatus::Ok);
    if (final_goal) {
      EXPECT_NEAR(out.command.v, 0.5 - p.max_linear_acceleration * p.control_period, 1e-9);
    } else {
      EXPECT_NEAR(out.command.v, 0.5 + p.max_linear_acceleration * p.control_period, 1e-9);
    }
  }
}

TEST(Controller, ModeToggleHasHysteresis) {
  const ControllerParams p;
  Controller c(p);
  // An obstacle straight ahead on the way to the goal; its barrier value h sweeps down and up,
  // with a ripple of +-0.05 m around each threshold.
  const double offset = p.robot_radius + 0.05 + p.z_safe;  // h = distance - offset
  std::vector<double> hs;
  for (double h = 1.0; h > 0.2; h -= 0.01) hs.push_back(h);
  for (int i = 0; i < 20; ++i) hs.push_back(p.avoid_enter_clearance + (i % 2 ? 0.05 : -0.05));
  for (double h = 0.2; h < 1.0; h += 0.01) hs.push_back(h);
  int switches = 0;
  SteeringMode previous = SteeringMode::GoToTarget;
  for (double h : hs) {
    ControlInput in = at_rest({0, 0, 0}, {6, 0, 0});
    in.obstacles.push({h + offset, 0.0, 0.05});
    const ControlOutput out = c.step(in);
    const bool expect_avoid_possible = h < p.avoid_exit_clearance;
    if (h < p.avoid_enter_clearance) {
      EXPECT_EQ(out.mode, SteeringMode::Avoid) << h;
    }
    if (!expect_avoid_possible) {
      EXPECT_EQ(out.mode, SteeringMode::GoToTarget) << h;
    }
    if (out.mode != previous) ++switches;
    previous = out.mode;
  }
  EXPECT_EQ(switches, 2) << "one switch in, one out: no chatter at the thresholds";
}

TEST(Controller, AvoidModeOutlastsTheObstacleDroppingOutOfTheScanUntilTheRobotMoves) {
  // A turn in place can carry the obstacle to the edge of the field of view and out of the
  // scan; the mode must be decided by where the obstacle is, not by whether it is seen.
  const ControllerParams p;
  Controller c(p);
  const double offset = p.robot_radius + 0.05 + p.z_safe;
  ControlInput in = at_rest({0, 0, 0}, {6, 0, 0});
  in.obstacles.push({0.2 + offset, 0.0, 0.05});
  ASSERT_EQ(c.step(in).mode, SteeringMode::Avoid);
  in.obstacles.size = 0;
  for (double yaw : {0.0, -0.4, -0.8, 0.3}) {
    in.pose.yaw = yaw;
    EXPECT_EQ(c.step(in).mode, SteeringMode::Avoid) << "turned in place to yaw " << yaw;
  }
  // Past the obstacle (now behind the robot, away from the goal): back to the target.
  in.pose = {2.0, 0.0, 0.0};
  EXPECT_EQ(c.step(in).mode, SteeringMode::GoToTarget);
}

TEST(Controller, ObstacleInsideBrakingDistanceIsInfeasibleAndBrakes) {
  const ControllerParams p;
  Controller c(p);
  ControlInput in = at_rest({0, 0, 0}, {6, 0, 0});
  in.velocity = {0.8, 0.0};
  // Stopping from 0.8 m/s takes 0.64 m; the obstacle surface is 0.3 m beyond z_safe.
  in.obstacles.push({p.robot_radius + p.z_safe + 0.3, 0.0, 0.0});
  const ControlOutput out = c.step(in);
  EXPECT_EQ(out.status, ControlStatus::Infeasible);
  EXPECT_EQ(out.command.v, 0.0);
}

TEST(Fig2, EightStartsReachTheGoalPoseAndKeepZSafe) {
  for (const sim::Episode& ep : sim::fig2_episodes()) {
    const sim::EpisodeResult r = sim::run_episode(ep);
    SCOPED_TRACE(::testing::Message() << "start " << ep.start.x << ", " << ep.start.y);
    EXPECT_TRUE(r.reached);
    EXPECT_GE(r.min_clearance, ep.params.z_safe - sim::kClearanceTolerance);
    ASSERT_FALSE(r.path.empty());
    const Pose2 last = r.path.back();
    EXPECT_LE(std::hypot(last.x - ep.goal.x, last.y - ep.goal.y),
              ep.params.goal_position_tolerance + 0.01);
  }
}

TEST(MonteCarlo, RandomEpisodesNeverViolateZSafe) {
  // A representative subset of safenav_montecarlo (docs/controller.md has the 10,000-run table).
  const int episodes = 100;
  const std::uint64_t seed = 20261214;
  for (int heading : {0, 1}) {
    int reached = 0;
    for (int e = 0; e < episodes; ++e) {
      sim::Episode ep = sim::random_episode(seed + static_cast<std::uint64_t>(e));
      ep.params.avoid_heading = heading;
      const sim::EpisodeResult r = sim::run_episode(ep);
      EXPECT_FALSE(r.violated) << "seed " << seed + e << " heading " << heading << " clearance "
                               << r.min_clearance << " z_safe " << ep.params.z_safe;
      EXPECT_EQ(r.failed_steps, 0) << "seed " << seed + e;
      reached += r.reached;
    }
    EXPECT_GT(reached, episodes / 2) << "heading " << heading;
  }
}
