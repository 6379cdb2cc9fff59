// RmpDriver against RmpEmulator over a real pty: connection, odometry against the emulator's
// ground truth, configuration, watchdogs, and configuration validation.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "rmp_link_fixture.hpp"

namespace safenav::hardware::rmp {
namespace {

using test::eventually;
using test::faults_text;
using test::has_fault_containing;
using test::Link;
using ::testing::HasSubstr;

/// Odometry tolerance: integrator quantisation is 1/33215 m per count; the rest is the lag
/// between the two snapshots, which settle() removes.
constexpr double kPosTol = 0.005;  // [m]
constexpr double kYawTol = 0.005;  // [rad]

TEST(RmpDriverLink, ConnectsAndReportsTheBase) {
  Link l("connect");
  ASSERT_TRUE(l.wait_ok()) << faults_text(l.driver->state());
  const BaseState s = l.driver->state();
  EXPECT_EQ(s.mode, "tractor");
  EXPECT_TRUE(s.motors_enabled);
  EXPECT_DOUBLE_EQ(s.base_battery_voltage, 76.0);
  EXPECT_TRUE(s.faults.empty()) << faults_text(s);
  EXPECT_GT(s.stamp, 0.0);
  const RmpDiagnostics d = l.driver->diagnostics();
  EXPECT_GE(d.complete_cycles, 1u);
  EXPECT_EQ(d.transport.checksum_errors, 0u);
  EXPECT_EQ(d.raw.build_id, 0x07F0);
}

TEST(RmpDriverLink, KeepAliveArrivesInsideTheBaseWindow) {
  Link l("keepalive");
  ASSERT_TRUE(l.wait_ok());
  // With only stop() ever called, the base must still hear from us and never time out.
  l.driver->stop();
  const auto before = l.emulator->snapshot().model.commands;
  ASSERT_TRUE(eventually([&] { return l.emulator->snapshot().model.commands > before + 30; }));
  const auto snap = l.emulator->snapshot();
  EXPECT_FALSE(snap.command_timed_out);
  EXPECT_EQ(snap.model.timeouts, 0u);
}

TEST(RmpDriverOdometry, FollowsStraightMotion) {
  Link l("straight");
  ASSERT_TRUE(l.wait_ok());
  l.drive({0.5, 0.0}, 1.5);
  const BaseState moving = l.driver->state();
  EXPECT_NEAR(moving.velocity.v, 0.5, 0.01);
  EXPECT_NEAR(moving.last_command.v, std::lround(0.5 * 332) / 332.0, 1e-9);
  ASSERT_TRUE(l.settle());
  const auto truth = l.emulator->snapshot().pose;
  const auto odom = l.driver->state().odom_pose;
  EXPECT_GT(truth.x, 0.3);
  EXPECT_NEAR(odom.x, truth.x, kPosTol);
  EXPECT_NEAR(odom.y, truth.y, kPosTol);
  EXPECT_NEAR(odom.yaw, truth.yaw, kYawTol);
}

TEST(RmpDriverOdometry, FollowsAnArcCounterClockwise) {
  Link l("arc");
  ASSERT_TRUE(l.wait_ok());
  l.drive({0.4, 0.6}, 2.0);
  const BaseState moving = l.driver->state();
  EXPECT_GT(moving.velocity.omega, 0.5);  // REP-103: positive = left
  ASSERT_TRUE(l.settle());
  const auto truth = l.emulator->snapshot().pose;
  const auto odom = l.driver->state().odom_pose;
  EXPECT_GT(truth.yaw, 0.8);
  EXPECT_GT(truth.y, 0.1);
  EXPECT_NEAR(odom.x, truth.x, kPosTol);
  EXPECT_NEAR(odom.y, truth.y, kPosTol);
  EXPECT_NEAR(odom.yaw, truth.yaw, kYawTol);
}

TEST(RmpDriverOdometry, SurvivesIntegratorRollover) {
  RmpModelParams model = RmpModelParams::ideal();
  model.initial_fore_aft = 0xFFFFFFFFu - 5000;  // wraps after 15 cm
  model.initial_yaw = 0x00000000u + 100;        // wraps below zero when turning right
  Link l("rollover", model);
  ASSERT_TRUE(l.wait_ok());
  l.drive({0.5, -0.5}, 1.2);
  ASSERT_TRUE(l.settle());
  const auto snap = l.emulator->snapshot();
  EXPECT_LT(snap.status.fore_aft_displacement, 0x80000000u) << "fore/aft did not wrap";
  EXPECT_GT(snap.status.yaw_displacement, 0x80000000u) << "yaw did not wrap";
  const auto odom = l.driver->state().odom_pose;
  EXPECT_NEAR(odom.x, snap.pose.x, kPosTol);
  EXPECT_NEAR(odom.y, snap.pose.y, kPosTol);
  EXPECT_NEAR(odom.yaw, snap.pose.yaw, kYawTol);
  EXPECT_EQ(l.driver->diagnostics().odometry_discontinuities, 0u);
}

TEST(RmpDriverOdometry, StaysContinuousAcrossIntegratorReset) {
  Link l("reset");
  ASSERT_TRUE(l.wait_ok());
  l.drive({0.5, 0.3}, 1.0);
  ASSERT_TRUE(l.settle());
  const Pose2 before = l.driver->state().odom_pose;
  ASSERT_TRUE(l.driver->reset_integrators());
  ASSERT_TRUE(eventually([&] {
    const auto s = l.emulator->snapshot().status;
    return s.fore_aft_displacement == 0 && s.yaw_displacement == 0;
  }));
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  const Pose2 after = l.driver->state().odom_pose;
  EXPECT_NEAR(after.x, before.x, 1e-3);
  EXPECT_NEAR(after.y, before.y, 1e-3);
  EXPECT_NEAR(after.yaw, before.yaw, 1e-3);
  // And it keeps integrating from there.
  l.drive({0.5, 0.0}, 0.6);
  ASSERT_TRUE(l.settle());
  EXPECT_GT(l.driver->state().odom_pose.x - after.x, 0.1);
}

TEST(RmpDriverConfig, ScalesGainLimitAndLockoutReachTheBase) {
  Link l("config");
  ASSERT_TRUE(l.wait_ok());
  ASSERT_TRUE(l.driver->set_max_velocity_scale(0.5));
  ASSERT_TRUE(l.driver->set_max_acceleration_scale(0.75));
  ASSERT_TRUE(l.driver->set_max_turn_scale(0.25));
  ASSERT_TRUE(l.driver->set_current_limit_scale(0.5));
  ASSERT_TRUE(l.driver->set_gain_schedule(GainSchedule::Heavy));
  ASSERT_TRUE(l.driver->set_balance_lockout(true));
  ASSERT_TRUE(eventually([&] { return l.emulator->snapshot().balance_lockout; }));
  const auto snap = l.emulator->snapshot();
  EXPECT_DOUBLE_EQ(snap.velocity_scale, 0.5);
  EXPECT_DOUBLE_EQ(snap.acceleration_scale, 0.75);
  EXPECT_DOUBLE_EQ(snap.turn_scale, 0.25);
  EXPECT_DOUBLE_EQ(snap.current_limit_scale, 0.5);
  EXPECT_EQ(snap.gain, GainSchedule::Heavy);
  // The base can apply the last frame before the driver's I/O thread publishes its counters.
  EXPECT_TRUE(eventually([&] { return l.driver->diagnostics().configs_sent == 6u; }))
      << l.driver->diagnostics().configs_sent;
  // The velocity scale takes effect on motion.
  l.drive({1.0, 0.0}, 2.0);
  EXPECT_NEAR(l.emulator->snapshot().velocity.v, 0.5, 0.01);
  EXPECT_NEAR(l.driver->state().velocity.v, 0.5, 0.01);
}

TEST(RmpDriverConfig, OperationalModeAndLockout) {
  Link l("mode");
  ASSERT_TRUE(l.wait_ok());
  ASSERT_TRUE(l.driver->set_balance_lockout(true));
  ASSERT_TRUE(l.driver->set_operational_mode(OperationalMode::Balance));
  ASSERT_TRUE(eventually([&] { return l.emulator->snapshot().model.configs_rejected == 1; }));
  EXPECT_EQ(l.driver->state().mode, "tractor");
  ASSERT_TRUE(l.driver->set_balance_lockout(false));
  ASSERT_TRUE(l.driver->set_operational_mode(OperationalMode::Balance));
  EXPECT_TRUE(eventually([&] { return l.driver->state().mode == "balance"; }));
  ASSERT_TRUE(l.driver->set_operational_mode(OperationalMode::PowerDown));
  ASSERT_TRUE(eventually([&] { return l.driver->state().mode == "disabled"; }));
  const BaseState s = l.driver->state();
  EXPECT_FALSE(s.motors_enabled);
  EXPECT_TRUE(has_fault_containing(s, "motors not enabled")) << faults_text(s);
}

TEST(RmpDriverConfig, BadArgumentsThrowBeforeQueueing) {
  Link l("badcfg");
  EXPECT_THAT(
      [&] { l.driver->set_max_velocity_scale(1.2); },
      ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("max_velocity_scale = 1.2")));
  EXPECT_THAT([&] { l.driver->reset_integrators(0); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("mask = 0")));
  EXPECT_EQ(l.driver->diagnostics().configs_sent, 0u);
}

TEST(RmpDriverWatchdog, HostZeroesAStaleCommandAndTheBaseStops) {
  Link l("hostwd");
  ASSERT_TRUE(l.wait_ok());
  l.drive({0.6, 0.0}, 1.0);
  // No more command() calls: within the 0.3 s host watchdog the driver sends zero itself, so
  // the base stops by command (its own 0.4 s timeout never fires).
  ASSERT_TRUE(eventually([&] { return l.driver->diagnostics().watchdog_zeroing; }));
  EXPECT_EQ(l.driver->diagnostics().last_sent, (MotionCounts{0, 0}));
  ASSERT_TRUE(eventually([&] { return l.emulator->snapshot().velocity.v == 0.0; }));
  EXPECT_EQ(l.emulator->snapshot().model.timeouts, 0u);
}

TEST(RmpDriverWatchdog, BaseRampsToZeroWhenTheHostFallsSilent) {
  // A host that sends one move and then dies (no driver shutdown): the base's own 0.4 s
  // timeout must stop it.
  RmpEmulatorConfig ec;
  ec.pty_link = test::unique_link("basewd");
  RmpEmulator emulator(ec);
  SerialTransport host(ec.pty_link);
  ASSERT_TRUE(host.open()) << host.last_error();
  ASSERT_EQ(host.send(encode_command(motion_counts({0.8, 0.0})), std::chrono::milliseconds(50)),
            serial::IoStatus::Ok);
  ASSERT_TRUE(eventually([&] { return emulator.snapshot().velocity.v > 0.2; }));
  ASSERT_TRUE(eventually([&] { return emulator.snapshot().command_timed_out; }));
  ASSERT_TRUE(eventually([&] { return emulator.snapshot().velocity.v == 0.0; }));
  const auto snap = emulator.snapshot();
  EXPECT_EQ(snap.model.timeouts, 1u);
  EXPECT_EQ(snap.model.commands, 1u);
  EXPECT_EQ(snap.status.velocity_command, 0);
}

TEST(RmpDriverCommand, NonFiniteCommandStopsAndIsReported) {
  Link l("nan");
  ASSERT_TRUE(l.wait_ok());
  l.drive({0.5, 0.0}, 0.5);
  l.driver->command({std::numeric_limits<double>::quiet_NaN(), 0.0});
  const BaseState s = l.driver->state();
  EXPECT_TRUE(has_fault_containing(s, "command rejected: v = nan")) << faults_text(s);
  ASSERT_TRUE(eventually([&] { return l.driver->diagnostics().last_sent.velocity == 0; }));
  l.driver->command({0.1, 0.0});
  EXPECT_FALSE(has_fault_containing(l.driver->state(), "command rejected"));
}

TEST(RmpDriverCommand, ClampsToTheConfiguredLimits) {
  RmpDriverConfig dc;
  dc.max_speed = 1.0;
  Link l("clamp", {}, dc);
  ASSERT_TRUE(l.wait_ok());
  l.driver->command({5.0, -9.0});
  ASSERT_TRUE(eventually([&] { return l.driver->diagnostics().last_sent.velocity != 0; }));
  const MotionCounts sent = l.driver->diagnostics().last_sent;
  EXPECT_EQ(sent.velocity, 332);
  EXPECT_EQ(sent.turn, -std::lround(2.29 * 7.8 * 180 / std::numbers::pi));
}

TEST(RmpDriverConfig, ValidationNamesFieldValueAndRule) {
  auto expect = [](RmpDriverConfig c, const char* text) {
    EXPECT_THAT([&] { validate(c); },
                ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr(text)));
  };
  RmpDriverConfig c;
  c.command_period = 0.5;
  expect(c, "command_period = 0.5 s is invalid: must be in [0.01, 0.3]");
  c = {};
  c.command_watchdog = 0.01;
  expect(c, "command_watchdog = 0.01 s");
  c = {};
  c.max_speed = 4.0;
  expect(c, "max_speed = 4 m/s");
  c = {};
  c.link_timeout = std::numeric_limits<double>::infinity();
  expect(c, "link_timeout = inf s");
  EXPECT_THAT([] { RmpDriver d(nullptr); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("transport is null")));
}

TEST(RmpDriverLink, MissingDeviceIsConnectingWithTheReasonAndBacksOff) {
  const std::string path = test::unique_link("absent");
  RmpDriver driver(std::make_unique<SerialTransport>(path));
  ASSERT_TRUE(eventually([&] { return driver.diagnostics().failed_opens >= 4; }));
  const BaseState s = driver.state();
  EXPECT_EQ(s.link, LinkState::Connecting);
  EXPECT_TRUE(has_fault_containing(s, "cannot open serial " + path)) << faults_text(s);
  EXPECT_GT(driver.diagnostics().current_backoff, 0.1);  // doubled at least once
  EXPECT_FALSE(s.motors_enabled);
}

}  // namespace
}  // namespace safenav::hardware::rmp
