// The on-line delay estimator (controller/delay_estimator.hpp) against the simulated RMP 200 of
// hardware/sim with a known transport delay: its default velocity loop (τ = 0.15 s), the
// acceleration limits, drifting wheel odometry, commands at the 40 Hz control rate and the
// base state read every cycle as the navigator reads it. The oracle is the simulator's own
// configured delay.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "controller/controller.hpp"
#include "controller/delay_estimator.hpp"
#include "hardware/sim/simulated_world.hpp"
#include "sim_test_map.hpp"

namespace safenav::hardware::sim {
namespace {

constexpr double kPeriod = 0.025;  // [s] the control period

controller::DelayEstimatorSettings settings_for(const SimulationConfig& cfg) {
  controller::DelayEstimatorSettings s;
  s.limits = cfg.limits;
  return s;
}

/// Drives the simulator for `duration` with commands that change every 0.5-2 s (what a
/// navigator sends while it accelerates, turns and brakes) and feeds the estimator exactly as
/// the navigator does: the base state at the start of each cycle, then the command sent.
controller::DelayEstimator::Estimate run(double delay, double duration, bool excite,
                                         std::uint64_t seed) {
  SimulationConfig cfg;  // the real-base defaults: lag, odometry drift, slip
  cfg.response.command_delay = delay;
  cfg.seed = seed;
  // An open 60 m square: 20 s at up to 0.8 m/s never reach its walls.
  const auto map = test::make_map(60.0, 0.1, [](double, double) { return false; });
  SimulatedWorld world(map, cfg);
  world.set_pose({30.0, 30.0, 0.0});
  controller::DelayEstimator estimator(settings_for(cfg));
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Twist2 command{};
  double next_change = 0.0;
  for (double t = 0.0; t < duration; t += kPeriod) {
    const BaseState base = world.base_state();
    estimator.measured(base.stamp, base.velocity);
    if (excite && t >= next_change) {
      command = {0.8 * unit(rng), 2.0 * unit(rng) - 1.0};
      next_change = t + 0.5 + 1.5 * unit(rng);
    }
    world.set_command(command);
    estimator.command_sent(world.time(), command);
    world.advance(kPeriod);
  }
  return estimator.estimate();
}

TEST(DelayEstimator, FitsTheSimulatorsTransportDelay) {
  for (const double delay : {0.0, 0.05, 0.1, 0.15, 0.25}) {
    for (std::uint64_t seed : {1u, 2u, 3u}) {
      const auto e = run(delay, 20.0, true, seed);
      ASSERT_TRUE(e.valid) << "delay " << delay << " seed " << seed;
      // Half a grid step (12.5 ms) would be the grid alone; the odometry's scale error and the
      // slips cost a little more.
      EXPECT_NEAR(e.delay, delay, 0.015) << "delay " << delay << " seed " << seed;
      EXPECT_NEAR(e.lag, SimulationConfig{}.response.velocity_time_constant, 0.051)
          << "delay " << delay << " seed " << seed;
    }
  }
}

TEST(DelayEstimator, ReportsNothingUntilTheCommandsChange) {
  const auto e = run(0.05, 10.0, false, 1);
  EXPECT_FALSE(e.valid);
}

TEST(DelayEstimator, AMeasuredDelayBeyondTheBoundMakesTheControllerRefuse) {
  // The navigator passes max(actuation_delay, the estimate) + the odometry's age.
  const auto e = run(0.15, 20.0, true, 4);
  ASSERT_TRUE(e.valid);
  controller::ControllerParams p;
  ASSERT_GT(e.delay, p.max_actuation_delay);
  controller::Controller c(p);
  controller::ControlInput in;
  in.goal = {3.0, 0.0, 0.0};
  in.command_delay = std::max(p.actuation_delay, e.delay);
  EXPECT_EQ(c.step(in).status, controller::ControlStatus::DelayExceeded);
  // The simulator's default (50 ms) is within the bound: the same loop drives.
  const auto ok = run(0.05, 20.0, true, 4);
  ASSERT_TRUE(ok.valid);
  in.command_delay = std::max(p.actuation_delay, ok.delay);
  EXPECT_EQ(c.step(in).status, controller::ControlStatus::Ok);
}

TEST(DelayEstimator, ABaseThatDoesNotAnswerIsNotReadAsLate) {
  // Commands change, the reported velocity never does (a stalled or disconnected drive): no
  // estimate, so the configured delay stays in use and the stall recovery takes over.
  controller::DelayEstimator e(controller::DelayEstimatorSettings{});
  for (int k = 0; k < 400; ++k) {
    const double t = k * kPeriod;
    e.measured(t, {0.0, 0.0});
    e.command_sent(t, {k % 80 < 40 ? 0.5 : 0.0, 0.0});
  }
  EXPECT_FALSE(e.estimate().valid);
}

TEST(DelayEstimator, IgnoresNonFiniteAndBackwardInput) {
  controller::DelayEstimator e(controller::DelayEstimatorSettings{});
  e.measured(0.0, {0.0, 0.0});
  e.command_sent(0.0, {0.5, 0.0});
  e.measured(NAN, {0.1, 0.0});
  e.measured(0.1, {NAN, 0.0});
  e.command_sent(INFINITY, {0.5, 0.0});
  e.command_sent(0.05, {NAN, 0.0});
  e.measured(-1.0, {0.3, 0.0});  // older than the last stamp
  EXPECT_FALSE(e.estimate().valid);
  EXPECT_THROW(controller::DelayEstimator(controller::DelayEstimatorSettings{.max_delay = 0.0}),
               std::invalid_argument);
}

}  // namespace
}  // namespace safenav::hardware::sim
