// CAN-level codec of the RMP 200 against the published protocol (docs/hardware.md, "Sources"):
// the real bus trace ORCA ships (hydrosegwayrmpacfr/canio/CAN_Data_logged.txt) and the decoded
// vectors of libsegwayrmp's tests/segwayrmp_tests.cc, and the 0x0413 command layout. Expected
// values are computed here from the drivers' formulas, never from the codec.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>

#include "hardware/rmp/command_codec.hpp"
#include "hardware/rmp/status_codec.hpp"
#include "hardware/rmp/status_words.hpp"
#include "rmp_test_util.hpp"

namespace safenav::hardware::rmp {
namespace {

using test::trace_frame;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

constexpr double kPi = std::numbers::pi;
double deg2rad(double d) { return d * kPi / 180.0; }

// ---- real ORCA bus trace, "Tractor mode, stationary" (devices.md §1.9) ----

TEST(RmpStatusTrace, BuildIdFrom0400) {
  RawStatus s;
  ASSERT_EQ(decode_status(trace_frame("0400 07 F0 05 04 0D 35 04 23"), s), StatusMessage::Build);
  EXPECT_EQ(s.build_id, 0x07F0);
}

TEST(RmpStatusTrace, PitchRollFrom0401) {
  RawStatus s;
  ASSERT_TRUE(decode_status(trace_frame("0401 00 07 00 02 00 02 00 08"), s));
  EXPECT_DOUBLE_EQ(angle_from_counts(s.pitch), deg2rad(7 / 7.8));
  EXPECT_DOUBLE_EQ(angle_from_counts(s.pitch_rate), deg2rad(2 / 7.8));
  EXPECT_DOUBLE_EQ(angle_from_counts(s.roll), deg2rad(2 / 7.8));
  EXPECT_DOUBLE_EQ(angle_from_counts(s.roll_rate), deg2rad(8 / 7.8));
}

TEST(RmpStatusTrace, WheelSpeedsYawRateAndFrameCounterFrom0402) {
  RawStatus s;
  ASSERT_TRUE(decode_status(trace_frame("0402 00 00 00 00 FF E0 02 12"), s));
  EXPECT_EQ(wheel_speed_from_counts(s.left_wheel_velocity), 0.0);
  EXPECT_DOUBLE_EQ(angle_from_counts(s.yaw_rate), deg2rad((0xFFE0 - 0x10000) / 7.8));
  EXPECT_EQ(s.servo_frames, 0x0212);
}

TEST(RmpStatusTrace, WordSwappedWheelIntegratorsFrom0403) {
  RawStatus s;
  ASSERT_TRUE(decode_status(trace_frame("0403 BF 8F FF FF 8F 09 FF FF"), s));
  // Document: left = 0xFFFFBF8F -> -0.497 m (low word first, each word big-endian).
  EXPECT_EQ(s.left_wheel_displacement, 0xFFFFBF8Fu);
  EXPECT_EQ(s.right_wheel_displacement, 0xFFFF8F09u);
  const double left = distance_from_counts(static_cast<std::int32_t>(s.left_wheel_displacement));
  EXPECT_NEAR(left, -0.497, 0.0005);
  EXPECT_DOUBLE_EQ(left, (static_cast<double>(0xBF8F) - 65536.0) / 33215.0);
}

TEST(RmpStatusTrace, ForeAftAndYawIntegratorsFrom0404) {
  RawStatus s;
  ASSERT_TRUE(decode_status(trace_frame("0404 49 C2 00 00 09 9D 00 01"), s));
  EXPECT_EQ(s.fore_aft_displacement, 0x000049C2u);
  EXPECT_EQ(s.yaw_displacement, 0x0001099Du);
  EXPECT_DOUBLE_EQ(yaw_from_counts(static_cast<std::int32_t>(s.yaw_displacement)),
                   0x0001099D / 112644.0 * 2 * kPi);
}

TEST(RmpStatusTrace, TorquesFrom0405) {
  RawStatus s;
  ASSERT_TRUE(decode_status(trace_frame("0405 FF D6 00 19 00 80 00 00"), s));
  EXPECT_DOUBLE_EQ(torque_from_counts(s.left_motor_torque), -42 / 1094.0);
  EXPECT_DOUBLE_EQ(torque_from_counts(s.right_motor_torque), 25 / 1094.0);
}

TEST(RmpStatusTrace, ModeAndBatteriesFrom0406) {
  RawStatus s;
  ASSERT_TRUE(decode_status(trace_frame("0406 00 01 00 00 01 8D 01 30"), s));
  EXPECT_EQ(s.operational_mode, 1u);  // tractor
  EXPECT_EQ(s.gain_schedule, 0u);
  EXPECT_NEAR(ui_battery_volts(s.ui_battery), 6.36, 0.005);    // document: UI 6.36 V
  EXPECT_DOUBLE_EQ(base_battery_volts(s.base_battery), 76.0);  // document: base 76 V
}

TEST(RmpStatusTrace, CuStatusFrom0680IsMotorsEnabledWithNoFault) {
  const CanFrame f = trace_frame("0680 00 05 00 80 00 00 3E 57");
  RawStatus s;
  ASSERT_EQ(decode_status(f, s), StatusMessage::CuStatus);
  EXPECT_EQ(s.status_word1, 0x0080);
  EXPECT_EQ(s.status_word2, 0x0000);
  EXPECT_TRUE(motors_enabled(s.status_word1));
  EXPECT_EQ(f.data[3], 0x80);  // libsegwayrmp's exact "Motors Enabled" test
  EXPECT_FALSE(has_fault(s.status_word1, s.status_word2));
  std::vector<std::string> faults;
  describe_status_words(s.status_word1, s.status_word2, faults);
  EXPECT_TRUE(faults.empty());
}

TEST(RmpStatusTrace, NonStatusIdsLeaveTheStateUntouched) {
  RawStatus s;
  s.build_id = 42;
  EXPECT_FALSE(decode_status(trace_frame("0688 00 00 00 00 01 8A 00 00"), s));
  EXPECT_FALSE(decode_status(trace_frame("0412 00 00 00 00 01 8E 00 00"), s));
  EXPECT_FALSE(decode_status(trace_frame("0414 AA 40 00 00 00 00 00 00"), s));
  EXPECT_EQ(s.build_id, 42);
}

TEST(RmpStatusTrace, EveryTraceFrameReEncodesByteExact) {
  for (const char* line : {"0400 07 F0 05 04 0D 35 04 23", "0401 00 07 00 02 00 02 00 08",
                           "0402 00 00 00 00 FF E0 02 12", "0403 BF 8F FF FF 8F 09 FF FF",
                           "0404 49 C2 00 00 09 9D 00 01", "0405 FF D6 00 19 00 80 00 00",
                           "0406 00 01 00 00 01 8D 01 30", "0680 00 05 00 80 00 00 3E 57"}) {
    const CanFrame f = trace_frame(line);
    RawStatus s;
    const auto m = decode_status(f, s);
    ASSERT_TRUE(m) << line;
    EXPECT_EQ(encode_status(*m, s), f) << line;
  }
}

// ---- libsegwayrmp tests/segwayrmp_tests.cc decoded vectors (devices.md §1.9) ----

TEST(RmpStatusLsr, Vector0402) {
  RawStatus s;
  ASSERT_TRUE(decode_status(trace_frame("0402 00 0C FF F2 00 4B 18 D4"), s));
  EXPECT_NEAR(wheel_speed_from_counts(s.left_wheel_velocity), 0.0361, 5e-5);
  EXPECT_NEAR(wheel_speed_from_counts(s.right_wheel_velocity), -0.0422, 5e-5);
  EXPECT_NEAR(angle_from_counts(s.yaw_rate), deg2rad(9.615), deg2rad(5e-4));
  EXPECT_NEAR(servo_time_seconds(s.servo_frames), 63.56, 1e-9);
}

TEST(RmpStatusLsr, Vector0404) {
  RawStatus s;
  ASSERT_TRUE(decode_status(trace_frame("0404 FC 19 FF FF FF AC FF FF"), s));
  EXPECT_NEAR(distance_from_counts(static_cast<std::int32_t>(s.fore_aft_displacement)), -0.0300768,
              5e-8);
  // The document's formula gives -84 / 112644 x 360 = -0.2684564 deg; libsegwayrmp's vector
  // says -0.268452 (its own float arithmetic), so the match is to 1e-5 deg.
  const double yaw = yaw_from_counts(static_cast<std::int32_t>(s.yaw_displacement));
  EXPECT_DOUBLE_EQ(yaw, deg2rad(-84 / 112644.0 * 360.0));
  EXPECT_NEAR(yaw, deg2rad(-0.268452), deg2rad(1e-5));
}

TEST(RmpStatusLsr, Vector0406) {
  RawStatus s;
  ASSERT_TRUE(decode_status(trace_frame("0406 00 01 00 00 02 7A 01 38"), s));
  EXPECT_NEAR(ui_battery_volts(s.ui_battery), 9.325, 1e-9);
  EXPECT_NEAR(base_battery_volts(s.base_battery), 78.0, 1e-9);
}

// ---- integrators ----

TEST(RmpIntegrator, DeltaIsCorrectAcrossTheUnsignedWrap) {
  std::mt19937 rng(20261214);
  std::uniform_int_distribution<std::uint32_t> start;
  std::uniform_int_distribution<std::int32_t> step(-2'000'000, 2'000'000);
  for (int i = 0; i < 10000; ++i) {
    const std::uint32_t a = start(rng);
    const std::int32_t d = step(rng);
    const std::uint32_t b = a + static_cast<std::uint32_t>(d);  // modular, like the base
    ASSERT_EQ(integrator_delta(a, b), d) << "seed 20261214, a=" << a << " d=" << d;
  }
  EXPECT_EQ(integrator_delta(0xFFFFFFF0u, 0x00000010u), 0x20);
  EXPECT_EQ(integrator_delta(0x00000010u, 0xFFFFFFF0u), -0x20);
}

// ---- command 0x0413 ----

TEST(RmpCommand, LayoutMatchesTheDocument) {
  // 0.5 m/s and 10 deg/s left: counts by the document's formulas.
  const MotionCounts m = motion_counts({0.5, deg2rad(10.0)});
  EXPECT_EQ(m.velocity, static_cast<std::int16_t>(std::lround(0.5 * 332)));
  EXPECT_EQ(m.turn, static_cast<std::int16_t>(std::lround(10.0 * 7.8)));
  const CanFrame f = encode_command(m, max_velocity_scale(0.5));
  EXPECT_EQ(f.id, 0x0413);
  EXPECT_THAT(f.data, ElementsAre(0x00, 166, 0x00, 78, 0x00, 10, 0x00, 8));
}

TEST(RmpCommand, NegativeCountsAreTwosComplementBigEndian) {
  const CanFrame f = encode_command({-33, -78});
  EXPECT_THAT(f.data, ElementsAre(0xFF, 0xDF, 0xFF, 0xB2, 0, 0, 0, 0));
}

TEST(RmpCommand, ClampsToRmp200Limits) {
  EXPECT_EQ(motion_counts({10.0, 0}).velocity, 1176);
  EXPECT_EQ(motion_counts({-10.0, 0}).velocity, -1176);
  EXPECT_EQ(motion_counts({0, 100.0}).turn, 1024);
  EXPECT_EQ(motion_counts({0, -100.0}).turn, -1024);
}

TEST(RmpCommand, NonFiniteInputBecomesStop) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(motion_counts({nan, 0.3}).velocity, 0);
  EXPECT_EQ(motion_counts({0.3, inf}).turn, 0);
}

TEST(RmpCommand, ConfigParametersUseTheDocumentedScales) {
  EXPECT_EQ(max_velocity_scale(1.0), (ConfigRequest{ConfigId::MaxVelocityScale, 16}));
  EXPECT_EQ(max_acceleration_scale(0.25).parameter, 4);
  EXPECT_EQ(max_turn_scale(0.99).parameter, 15);  // floored: never above the request
  EXPECT_EQ(current_limit_scale(1.0).parameter, 256);
  EXPECT_EQ(current_limit_scale(0.5).parameter, 128);
  EXPECT_EQ(gain_schedule(GainSchedule::Heavy), (ConfigRequest{ConfigId::GainSchedule, 2}));
  EXPECT_EQ(balance_lockout(true), (ConfigRequest{ConfigId::BalanceLockout, 1}));
  EXPECT_EQ(operational_mode(OperationalMode::Tractor).parameter, 1);
  EXPECT_EQ(reset_integrators(integrator_bits::kAll),
            (ConfigRequest{ConfigId::ResetIntegrators, 0x0F}));
  EXPECT_EQ(static_cast<int>(ConfigId::ResetIntegrators), 0x32);
  EXPECT_EQ(static_cast<int>(ConfigId::OperationalMode), 0x10);
}

TEST(RmpCommand, CurrentLimit256IsSentAsSixteenBits) {
  const CanFrame f = encode_command({}, current_limit_scale(1.0));
  EXPECT_EQ(f.data[6], 0x01);
  EXPECT_EQ(f.data[7], 0x00);
  EXPECT_EQ(decode_command(f)->parameter, 256);
}

TEST(RmpCommand, BadConfigValuesThrowNamingFieldAndRule) {
  auto expect_throw = [](auto fn, const char* field) {
    try {
      fn();
      ADD_FAILURE() << "expected std::invalid_argument for " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(), HasSubstr(field));
      EXPECT_THAT(e.what(), HasSubstr("must be"));
    }
  };
  expect_throw([] { max_velocity_scale(1.5); }, "max_velocity_scale = 1.5");
  expect_throw([] { max_turn_scale(-0.1); }, "max_turn_scale = -0.1");
  expect_throw([] { max_acceleration_scale(std::nan("")); }, "max_acceleration_scale");
  expect_throw([] { current_limit_scale(2.0); }, "current_limit_scale = 2");
  expect_throw([] { operational_mode(OperationalMode::Disabled); }, "operational_mode = disabled");
  expect_throw([] { reset_integrators(0); }, "reset_integrators mask = 0");
  expect_throw([] { reset_integrators(0x10); }, "reset_integrators mask = 16");
  expect_throw([] { gain_schedule(static_cast<GainSchedule>(7)); }, "gain_schedule = 7");
}

TEST(RmpCommand, DecoderAcceptsAllThreeParameterConventions) {
  CanFrame f = encode_command({});
  f.data[5] = 10;
  f.data[6] = 0x00, f.data[7] = 0x08;  // libsegwayrmp: byte6 = 0
  EXPECT_EQ(decode_command(f)->parameter, 8);
  f.data[6] = 0x08, f.data[7] = 0x08;  // Player: value in both bytes
  EXPECT_EQ(decode_command(f)->parameter, 8);
  f.data[6] = 0x01, f.data[7] = 0x00;  // ORCA: 16-bit 256
  EXPECT_EQ(decode_command(f)->parameter, 256);
  EXPECT_FALSE(decode_command(trace_frame("0402 00 00 00 00 00 00 00 00")));
}

TEST(RmpCommand, MotionRoundTripsWithinHalfACount) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> v(-3.5, 3.5), w(-2.2, 2.2);
  for (int i = 0; i < 1000; ++i) {
    const Twist2 t{v(rng), w(rng)};
    const auto d = decode_command(encode_command(motion_counts(t)));
    const Twist2 back = motion_from_counts(d->motion);
    ASSERT_NEAR(back.v, t.v, 0.5 / 332 + 1e-12) << "seed 7, i=" << i;
    ASSERT_NEAR(back.omega, t.omega, 0.5 / (7.8 * 180 / kPi) + 1e-12) << "seed 7, i=" << i;
  }
}

// ---- status words ----

TEST(RmpStatusWords, FaultsAndWarningsFollowOrcaClassification) {
  std::vector<std::string> out;
  describe_status_words(0x0080 | 0x0001, 0x0002, out);  // enabled, shutdown 1, e-stop A
  EXPECT_THAT(out, ElementsAre("RMP fault: safety shutdown type 1",
                               "RMP fault: e-stop switch open (side A)"));
  EXPECT_TRUE(has_fault(0, 0x0200));                          // e-stop side B
  EXPECT_FALSE(has_fault(0x4000 | 0x1000, 0x0080 | 0x0800));  // warnings only
  out.clear();
  describe_status_words(0x4000, 0x8000, out);
  EXPECT_THAT(out, ElementsAre("RMP warning: low battery hazard",
                               "RMP warning: low battery bus voltage (side B)"));
}

}  // namespace
}  // namespace safenav::hardware::rmp
