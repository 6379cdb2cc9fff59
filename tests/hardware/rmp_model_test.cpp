// The emulated base without I/O, stepped on model time: command timeout and ramp, scales,
// modes and lockout, integrator reset and wrap, and status encoding by the document's formulas
// (on the ideal base, RmpModelParams::ideal()); then the realistic defaults: the drives' delay,
// the velocity lag and the wheel odometry errors, against their analytic responses.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "hardware/rmp/command_codec.hpp"
#include "hardware/rmp/rmp_model.hpp"
#include "hardware/rmp/status_words.hpp"
#include "hardware/sim/velocity_lag.hpp"

namespace safenav::hardware::rmp {
namespace {

constexpr double kDt = 0.01;

/// Steps the model from t0 for `seconds`, returning the end time.
double run_for(RmpModel& m, double t0, double seconds) {
  double t = t0;
  const int n = static_cast<int>(std::lround(seconds / kDt));
  for (int i = 0; i < n; ++i) {
    t += kDt;
    m.step(kDt, t);
  }
  return t;
}

TEST(RmpModel, HoldsCommandFor400msThenRampsToZeroAtTheDecelerationLimit) {
  RmpModelParams p = RmpModelParams::ideal();
  p.linear_acceleration = 1.0;
  RmpModel m(p);
  m.on_frame(encode_command(motion_counts({1.0, 0.0})), 0.0);
  double t = run_for(m, 0.0, 0.39);
  EXPECT_FALSE(m.timed_out());
  const double v_at_timeout = m.velocity().v;
  EXPECT_NEAR(v_at_timeout, 0.39, 0.011);  // accelerated at 1 m/s^2 for 0.39 s
  t = run_for(m, t, 0.05);
  EXPECT_TRUE(m.timed_out());
  EXPECT_EQ(m.counters().timeouts, 1u);
  EXPECT_LT(m.velocity().v, v_at_timeout);
  // Deceleration at 1 m/s^2 from ~0.4 m/s: zero within ~0.4 s more, never below zero.
  t = run_for(m, t, 0.45);
  EXPECT_EQ(m.velocity().v, 0.0);
  EXPECT_EQ(m.status().velocity_command, 0);
}

TEST(RmpModel, RefreshedCommandsNeverTimeOut) {
  RmpModel m(RmpModelParams::ideal());
  double t = 0.0;
  for (int i = 0; i < 100; ++i) {  // 2 s of 50 Hz commands
    m.on_frame(encode_command(motion_counts({0.5, 0.0})), t);
    t = run_for(m, t, 0.02);
  }
  EXPECT_FALSE(m.timed_out());
  EXPECT_NEAR(m.velocity().v, std::lround(0.5 * 332) / 332.0, 1e-9);
}

TEST(RmpModel, StatusCountsFollowTheDocumentFormulas) {
  RmpModel m(RmpModelParams::ideal());
  double t = 0.0;
  for (int i = 0; i < 200; ++i) {
    m.on_frame(encode_command(motion_counts({0.6, 0.4})), t);
    t = run_for(m, t, 0.01);
  }
  const RawStatus& s = m.status();
  const double v = m.velocity().v, w = m.velocity().omega;
  EXPECT_EQ(s.left_wheel_velocity, std::lround((v - w * 0.27) * 332));
  EXPECT_EQ(s.right_wheel_velocity, std::lround((v + w * 0.27) * 332));
  EXPECT_EQ(s.yaw_rate, std::lround(w * 180 / std::numbers::pi * 7.8));
  EXPECT_EQ(s.servo_frames, 200);
  EXPECT_EQ(s.base_battery, 76 * 4);
  EXPECT_EQ(s.operational_mode, 1);
  EXPECT_TRUE(motors_enabled(s.status_word1));
  // Integrated yaw equals the truth heading (no wrap yet: 2 s x <= 0.4 rad/s).
  EXPECT_NEAR(static_cast<std::int32_t>(s.yaw_displacement) / 112644.0 * 2 * std::numbers::pi,
              m.pose().yaw, 1e-4);
}

TEST(RmpModel, ScalesMultiplyTheCommand) {
  RmpModel m(RmpModelParams::ideal());
  m.on_frame(encode_command({}, max_velocity_scale(0.5)), 0.0);
  m.on_frame(encode_command({}, max_turn_scale(0.25)), 0.0);
  EXPECT_DOUBLE_EQ(m.velocity_scale(), 0.5);
  EXPECT_DOUBLE_EQ(m.turn_scale(), 0.25);
  double t = 0.0;
  for (int i = 0; i < 300; ++i) {
    m.on_frame(encode_command({332, 780}), t);  // 1 m/s, 100 deg/s
    t = run_for(m, t, 0.01);
  }
  EXPECT_NEAR(m.velocity().v, 0.5, 1e-9);
  EXPECT_NEAR(m.velocity().omega, 0.25 * 100.0 * std::numbers::pi / 180.0, 1e-9);
}

TEST(RmpModel, AccelerationScaleSlowsTheRamp) {
  RmpModel m(RmpModelParams::ideal());
  m.on_frame(encode_command({}, max_acceleration_scale(0.5)), 0.0);
  m.on_frame(encode_command(motion_counts({1.0, 0.0})), 0.0);
  run_for(m, 0.0, 0.2);
  EXPECT_NEAR(m.velocity().v, 0.5 * 1.0 * 0.2, 1e-9);
}

TEST(RmpModel, BalanceLockoutRejectsBalanceMode) {
  RmpModel m(RmpModelParams::ideal());
  m.on_frame(encode_command({}, balance_lockout(true)), 0.0);
  m.on_frame(encode_command({}, operational_mode(OperationalMode::Balance)), 0.0);
  EXPECT_EQ(m.mode(), OperationalMode::Tractor);
  EXPECT_EQ(m.counters().configs_rejected, 1u);
  m.on_frame(encode_command({}, balance_lockout(false)), 0.0);
  m.on_frame(encode_command({}, operational_mode(OperationalMode::Balance)), 0.0);
  m.step(kDt, kDt);
  EXPECT_EQ(m.mode(), OperationalMode::Balance);
  EXPECT_EQ(m.status().operational_mode, 2);
  EXPECT_NE(m.status().status_word1 & word1::kBalanceMode, 0);
}

TEST(RmpModel, PowerDownDisablesMotors) {
  RmpModel m(RmpModelParams::ideal());
  m.on_frame(encode_command({}, operational_mode(OperationalMode::PowerDown)), 0.0);
  m.step(kDt, kDt);
  EXPECT_EQ(m.status().operational_mode, 0);
  EXPECT_FALSE(motors_enabled(m.status().status_word1));
}

TEST(RmpModel, IntegratorsWrapAt32BitsAndResetOnRequest) {
  RmpModelParams p = RmpModelParams::ideal();
  p.initial_fore_aft = 0xFFFFFFF0u;
  RmpModel m(p);
  double t = 0.0;
  for (int i = 0; i < 100; ++i) {
    m.on_frame(encode_command(motion_counts({0.5, 0.0})), t);
    t = run_for(m, t, 0.01);
  }
  const std::uint32_t fa = m.status().fore_aft_displacement;
  EXPECT_LT(fa, 0x80000000u);  // wrapped past zero
  EXPECT_NEAR(static_cast<std::int32_t>(fa - 0xFFFFFFF0u) / 33215.0, m.pose().x, 1e-4);
  m.on_frame(encode_command({}, reset_integrators(integrator_bits::kForeAft)), t);
  m.step(kDt, t + kDt);
  EXPECT_LT(static_cast<std::int32_t>(m.status().fore_aft_displacement), 200);
}

TEST(RmpModel, UnknownConfigIsCountedAndIgnored) {
  RmpModel m(RmpModelParams::ideal());
  CanFrame f = encode_command({});
  set_slot(f, 2, static_cast<std::uint16_t>(99));
  m.on_frame(f, 0.0);
  EXPECT_EQ(m.counters().configs_rejected, 1u);
  EXPECT_EQ(m.counters().commands, 1u);
}

TEST(RmpModel, BadParamsThrowNamingTheField) {
  RmpModelParams p = RmpModelParams::ideal();
  p.linear_acceleration = -1.0;
  EXPECT_THAT([&] { RmpModel m(p); }, ::testing::ThrowsMessage<std::invalid_argument>(
                                          ::testing::HasSubstr("linear_acceleration = -1 m/s^2")));
}

TEST(RmpModelRealistic, DefaultsDelayThenLagTheCommandAtTheWheels) {
  RmpModel m;            // command_delay 20 ms, τ = 0.15 s
  const double r = 0.1;  // r / τ < 1 m/s²: the pure first-order response
  m.on_frame(encode_command(motion_counts({r, 0.0})), 0.0);
  const double target = std::lround(r * 332) / 332.0;
  double t = 0.0;
  for (int i = 0; i < 100; ++i) {
    t += kDt;
    m.step(kDt, t);
    EXPECT_EQ(m.status().velocity_command, std::lround(r * 332)) << "0x0407 echoes it at once";
    // The velocity loop sees the command from the first frame starting at or after 20 ms.
    const double start = 0.02;
    const double expected = t <= start + 1e-9 ? 0.0 : target * -std::expm1(-(t - start) / 0.15);
    if (target - expected > 1.5 * sim::kVelocitySettled) {
      EXPECT_NEAR(m.velocity().v, expected, 1e-9) << "t = " << t;
    }
    if (i % 10 == 9) m.on_frame(encode_command(motion_counts({r, 0.0})), t);
  }
  EXPECT_EQ(m.velocity().v, target) << "settled";
}

TEST(RmpModelRealistic, IntegratorsReadTheMotionThroughTheWheelErrors) {
  RmpModelParams p;
  p.odometry.yaw_drift_rate = 0.0;
  p.odometry.slip_rate = 0.0;
  RmpModel m(p);
  double t = 0.0;
  for (int i = 0; i < 300; ++i) {
    m.on_frame(encode_command(motion_counts({0.5, 0.0})), t);
    t = run_for(m, t, 0.01);
  }
  const double e_l = p.odometry.left_wheel_scale_error, e_r = p.odometry.right_wheel_scale_error;
  const double travelled = m.pose().x;  // straight along +x from the origin
  ASSERT_GT(travelled, 1.0);
  const RawStatus& s = m.status();
  // Straight: each wheel reads its own scale; fore/aft is their mean; yaw curls by Δe s / b.
  EXPECT_NEAR(static_cast<std::int32_t>(s.left_wheel_displacement) / 33215.0, travelled * (1 + e_l),
              2e-4);
  EXPECT_NEAR(static_cast<std::int32_t>(s.right_wheel_displacement) / 33215.0,
              travelled * (1 + e_r), 2e-4);
  EXPECT_NEAR(static_cast<std::int32_t>(s.fore_aft_displacement) / 33215.0,
              travelled * (1 + 0.5 * (e_l + e_r)), 1e-4);
  EXPECT_NEAR(static_cast<std::int32_t>(s.yaw_displacement) / 112644.0 * 2 * std::numbers::pi,
              travelled * (e_r - e_l) / 0.54, 1e-4);
  EXPECT_EQ(m.pose().yaw, 0.0) << "the truth goes straight";
  EXPECT_NE(s.left_wheel_displacement, s.right_wheel_displacement);
}

TEST(RmpModelRealistic, InvalidResponseValuesAreRejectedWithTheFieldName) {
  RmpModelParams p;
  p.command_delay = -0.01;
  EXPECT_THAT([&] { RmpModel m(p); }, ::testing::ThrowsMessage<std::invalid_argument>(
                                          ::testing::HasSubstr("command_delay")));
  p = {};
  p.velocity_time_constant = std::nan("");
  EXPECT_THAT([&] { RmpModel m(p); }, ::testing::ThrowsMessage<std::invalid_argument>(
                                          ::testing::HasSubstr("velocity_time_constant")));
  p = {};
  p.odometry.slip_rate = -1.0;
  EXPECT_THAT([&] { RmpModel m(p); }, ::testing::ThrowsMessage<std::invalid_argument>(
                                          ::testing::HasSubstr("odometry_noise.slip_rate")));
}

}  // namespace
}  // namespace safenav::hardware::rmp
