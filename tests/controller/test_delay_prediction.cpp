// The loop as it really runs: prediction over the commands in flight against the plant model
// itself, ego-motion compensation of scan points against an exact transform, the refusal
// beyond the stated bounds, and closed loops with delay, lag, speed error and scan age.

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "controller/controller.hpp"
#include "controller/delay_prediction.hpp"
#include "controller/obstacle_tracker.hpp"
#include "controller/tools/sim_world.hpp"

using namespace safenav::controller;
using safenav::Pose2;
using safenav::Twist2;

TEST(DelayPrediction, MatchesTheRateLimitedUnicycleDrivenByTheSameCommands) {
  const UnicycleLimits lim{0.8, 0.0, 1.0, 0.5, 2.0};
  const double T = 0.025;
  const std::vector<Twist2> sent{{0.8, 1.0}, {0.7, -0.5}, {0.2, 0.3}, {0.6, 1.0}};
  for (int delay_periods = 0; delay_periods <= 4; ++delay_periods) {
    const Twist2 v0{0.4, -0.2};
    // Oracle: the plant from now; the command sent k periods ago arrives at (delay - k) T.
    UnicycleModel plant(lim, {0, 0, 0}, v0);
    const int n = static_cast<int>(sent.size());
    for (int step = 0; step < delay_periods; ++step) {
      // During [step T, (step+1) T) the newest arrived command was sent delay - step periods ago.
      const int k = delay_periods - step;
      const Twist2 cmd = k <= n ? sent[static_cast<std::size_t>(n - k)] : v0;
      plant.step(cmd, T);
    }
    const Prediction p = predict_over_delay(v0, sent, delay_periods * T, T, lim);
    EXPECT_NEAR(p.pose.x, plant.pose().x, 2e-4) << delay_periods;
    EXPECT_NEAR(p.pose.y, plant.pose().y, 2e-4) << delay_periods;
    EXPECT_NEAR(p.pose.yaw, plant.pose().yaw, 1e-6) << delay_periods;
    EXPECT_NEAR(p.velocity.v, plant.velocity().v, 1e-9) << delay_periods;
    EXPECT_NEAR(p.velocity.omega, plant.velocity().omega, 1e-9) << delay_periods;
  }
  CommandHistory history;
  for (const Twist2& c : sent) history.push(c);
  const Prediction a = predict_over_delay({0.4, -0.2}, history, 0.075, T, lim);
  const Prediction b = predict_over_delay({0.4, -0.2}, sent, 0.075, T, lim);
  EXPECT_EQ(a.pose.x, b.pose.x);
  EXPECT_EQ(a.velocity.v, b.velocity.v);
}

TEST(DelayPrediction, CompensationIsTheExactFrameChangePlusObstacleMotion) {
  ObstacleSet at_scan;
  at_scan.push({2.0, 1.0, 0.1, 0.5, -0.2});
  const Pose2 scan_pose{-0.05, 0.01, -0.02};  // base_link at the stamp, in base_link now
  const Pose2 predicted{0.08, -0.01, 0.05};   // base_link when the command acts
  const double elapsed = 0.15;
  const ObstacleSet out = compensate_obstacles(at_scan, scan_pose, predicted, elapsed, 0.01, 0.002);
  ASSERT_EQ(out.size, 1);
  // Oracle: the point in world (= base_link now), moved, then into the predicted frame.
  const Pose2 world_point = compose(scan_pose, Pose2{2.0, 1.0, 0.0});
  const double c = std::cos(scan_pose.yaw), s = std::sin(scan_pose.yaw);
  const double wx = c * 0.5 - s * -0.2, wy = s * 0.5 + c * -0.2;
  const Pose2 moved{world_point.x + wx * elapsed, world_point.y + wy * elapsed, 0.0};
  const Pose2 expect = compose(inverse(predicted), moved);
  EXPECT_NEAR(out.items[0].x, expect.x, 1e-12);
  EXPECT_NEAR(out.items[0].y, expect.y, 1e-12);
  EXPECT_NEAR(out.items[0].radius, 0.1 + 0.01 + std::hypot(expect.x, expect.y) * 0.002, 1e-12);
}

TEST(DelayPrediction, DelayOrScanAgeBeyondTheBoundRefusesToMove) {
  const ControllerParams p;
  Controller c(p);
  ControlInput in;
  in.goal = {5, 0, 0};
  in.velocity = {0.5, 0.2};
  in.command_delay = p.max_actuation_delay + 0.01;
  ControlOutput out = c.step(in);
  EXPECT_EQ(out.status, ControlStatus::DelayExceeded);
  EXPECT_EQ(out.command.v, 0.0);
  EXPECT_EQ(out.command.omega, 0.0);
  in.command_delay = p.max_actuation_delay;  // exactly the bound is accepted
  in.scan_age = p.max_scan_age + 0.01;
  out = c.step(in);
  EXPECT_EQ(out.status, ControlStatus::ScanTooOld);
  EXPECT_EQ(out.command.v, 0.0);
  in.scan_age = p.max_scan_age;
  EXPECT_EQ(c.step(in).status, ControlStatus::Ok);
}

TEST(DelayPrediction, ScanAgeBoundFollowsTheLasersOwnScanPeriod) {
  // A URG-04LX scans at 10 Hz: every scan it delivers is older than the 40 Hz bound (75 ms).
  const ControllerParams p;
  Controller c(p);
  ControlInput in;
  in.goal = {5, 0, 0};
  in.scan_age = 0.17;  // delivered ~70 ms after its first beam, then up to one period later
  EXPECT_EQ(c.step(in).status, ControlStatus::ScanTooOld);  // period unknown: 75 ms
  in.scan_period = 0.1;
  EXPECT_EQ(c.step(in).status, ControlStatus::Ok);
  in.scan_age = p.max_scan_age_periods * 0.1;  // exactly the bound
  EXPECT_EQ(c.step(in).status, ControlStatus::Ok);
  in.scan_age = p.max_scan_age_periods * 0.1 + 0.01;
  EXPECT_EQ(c.step(in).status, ControlStatus::ScanTooOld);
  // A 40 Hz laser keeps the 75 ms bound (2 x 25 ms is less).
  in.scan_period = 0.025;
  in.scan_age = 0.07;
  EXPECT_EQ(c.step(in).status, ControlStatus::Ok);
  in.scan_age = 0.08;
  EXPECT_EQ(c.step(in).status, ControlStatus::ScanTooOld);
  in.scan_period = -0.1;  // nonsense is bad input
  EXPECT_EQ(c.step(in).status, ControlStatus::InvalidInput);
  in.scan_period = NAN;
  EXPECT_EQ(c.step(in).status, ControlStatus::InvalidInput);
}

TEST(MonteCarlo, UrgAt100MsScansWithinTheBoundsNeverViolates) {
  // The URG-04LX (682 beams, 240 deg, 5.6 m) scanning every 4 periods, each scan delivered up
  // to 4 periods late (ages up to 175 ms), delay/lag/speed error within the bounds.
  const std::uint64_t seed = 20261222;
  for (int e = 0; e < 28; ++e) {
    const auto kind = static_cast<sim::Scenario>(e % static_cast<int>(sim::Scenario::kCount));
    sim::Episode ep = sim::scenario_episode(kind, seed + e);
    ep.laser = sim::urg_04lx();
    ep.loop = e % 2 ? sim::LoopConditions{4, 0.05, -0.1, 4, true}
                    : sim::random_conditions(seed + e, 4, 0.05, 0.1, 4);
    ep.loop.scan_period_periods = 4;
    const sim::EpisodeResult r = sim::run_episode(ep);
    EXPECT_FALSE(r.violated) << "seed " << seed + e << " " << sim::to_string(kind) << " "
                             << r.min_clearance - r.z_reference;
    EXPECT_EQ(r.refused_steps, 0) << "seed " << seed + e;  // it used to refuse every step
    EXPECT_EQ(r.failed_steps, 0);
  }
}

TEST(DelayPrediction, PredictedStateIsWhatTheQpIsBuiltOn) {
  // At rest with v = 0.8 m/s commands in flight for 100 ms, the controller must see the speed
  // the base will have when its command arrives, not the measured one.
  const ControllerParams p;
  Controller c(p);
  const std::vector<Twist2> sent(4, Twist2{0.8, 0.0});
  ControlInput in;
  in.goal = {8, 0, 0};
  in.velocity = {0.0, 0.0};
  in.command_delay = 0.1;
  in.sent_commands = sent;
  const ControlOutput out = c.step(in);
  EXPECT_NEAR(out.predicted_velocity.v, 0.05, 1e-9);  // 0.5 m/s^2 for 0.1 s
  EXPECT_NEAR(out.delay, 0.1, 1e-12);
}

TEST(MonteCarlo, LoopWithDelayLagSpeedErrorAndScanAgeWithinTheBoundsNeverViolates) {
  // A subset of `safenav_montecarlo --suite bounds` (docs/controller.md §9): episodes of every
  // kind, loop conditions drawn within the bounds, plus the worst corner (5 per kind each).
  const std::uint64_t seed = 20261221;
  for (int corner = 0; corner < 2; ++corner) {
    for (int e = 0; e < 35; ++e) {
      const auto kind = static_cast<sim::Scenario>(e % static_cast<int>(sim::Scenario::kCount));
      sim::Episode ep = sim::scenario_episode(kind, seed + e);
      ep.loop = corner ? sim::LoopConditions{4, 0.05, -0.1, 3, true}
                       : sim::random_conditions(seed + e, 4, 0.05, 0.1, 3);
      const sim::EpisodeResult r = sim::run_episode(ep);
      EXPECT_FALSE(r.violated) << "seed " << seed + e << " " << sim::to_string(kind) << " "
                               << r.min_clearance - r.z_reference;
      // People at up to 2 m/s are outside the guarantee whenever they come closer than their
      // speed x the stopping time allows (docs/controller.md §7): their clearance is reported
      // by the Monte-Carlo, not asserted here.
      EXPECT_EQ(r.failed_steps, 0);
      EXPECT_EQ(r.refused_steps, 0);
    }
  }
}
