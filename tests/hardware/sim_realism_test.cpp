// The realistic models of the simulated RMP 200 and laser, each against an analytic oracle:
// the command delay and velocity lag (step response, fitted and exact), the wheel odometry over
// a driven square (closed form), yaw drift and slip, the laser's per-beam timing and delivery
// latency (a wall scan while turning, ray-cast in closed form at each beam's instant), and the
// validation of every new field.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "hardware/sim/simulated_world.hpp"
#include "hardware/sim/velocity_lag.hpp"
#include "sim_test_map.hpp"

namespace safenav::hardware::sim {
namespace {

using ::testing::HasSubstr;

/// Only the base response on (no odometry, no laser timing, no laser noise).
SimulationConfig response_only(double delay, double tau) {
  SimulationConfig c = SimulationConfig::ideal();
  c.response = {.command_delay = delay, .velocity_time_constant = tau};
  c.laser_noise = {.range_stddev = 0.0, .dropout_probability = 0.0};
  return c;
}

// --- command delay and velocity lag ---

struct StepResponse {
  std::vector<double> t, v, omega;
};

/// Sends `cmd` once at t = 0 and samples the true velocity every 1 ms for `duration`.
StepResponse step_response(const SimulationConfig& cfg, Twist2 cmd, double duration) {
  const auto map = test::walled_room();
  SimulatedWorld w(map, cfg);
  w.set_pose({5.0, 5.0, 0.0});
  w.set_command(cmd);
  StepResponse r;
  const int n = static_cast<int>(std::lround(duration / 1e-3));
  for (int i = 1; i <= n; ++i) {
    w.advance(1e-3);
    if (i % 100 == 0) w.set_command(cmd);  // keep-alive at 10 Hz, as a driver would
    r.t.push_back(w.time());
    r.v.push_back(w.true_velocity().v);
    r.omega.push_back(w.true_velocity().omega);
  }
  return r;
}

/// Least-squares fit of y = r (1 − e^{−(t − D)/τ}) on samples with 0.05 r < y < 0.95 r:
/// ln(1 − y/r) = (D − t)/τ is a line in t, slope −1/τ, intercept D/τ.
void fit_first_order(const std::vector<double>& t, const std::vector<double>& y, double r,
                     double* tau, double* delay) {
  double n = 0, st = 0, sz = 0, stt = 0, stz = 0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (y[i] <= 0.05 * r || y[i] >= 0.95 * r) continue;
    const double z = std::log(1.0 - y[i] / r);
    n += 1;
    st += t[i];
    sz += z;
    stt += t[i] * t[i];
    stz += t[i] * z;
  }
  const double slope = (n * stz - st * sz) / (n * stt - st * st);
  const double intercept = (sz - slope * st) / n;
  *tau = -1.0 / slope;
  *delay = intercept * *tau;
}

TEST(SimBaseResponse, StepShowsTheDelayAndTheFirstOrderLag) {
  const double delay = 0.05, tau = 0.15;
  // 0.1 m/s and 0.2 rad/s: the lag's largest acceleration (r / τ) stays under the limits
  // (1 m/s², 3 rad/s²), so the response is the pure first-order one.
  const double r = 0.1, rw = 0.2;
  const StepResponse s = step_response(response_only(delay, tau), {r, rw}, 1.5);
  for (std::size_t i = 0; i < s.t.size(); ++i) {
    const double t = s.t[i];
    if (t <= delay + 1e-9) {
      EXPECT_EQ(s.v[i], 0.0) << "the command moved the base before its delay, t = " << t;
      EXPECT_EQ(s.omega[i], 0.0) << "t = " << t;
      continue;
    }
    // The lag is integrated exactly over 1 ms sub-steps: the analytic response, to rounding,
    // until it is within kVelocitySettled of the command, which it then holds exactly.
    const double decay = std::exp(-(t - delay) / tau);
    if (r * decay > 1.5 * kVelocitySettled) {
      EXPECT_NEAR(s.v[i], r * -std::expm1(-(t - delay) / tau), 1e-9) << "t = " << t;
    } else if (r * decay < 0.5 * kVelocitySettled) {
      EXPECT_EQ(s.v[i], r) << "settled, t = " << t;
    }
    if (rw * decay > 1.5 * kVelocitySettled) {
      EXPECT_NEAR(s.omega[i], rw * -std::expm1(-(t - delay) / tau), 1e-9) << "t = " << t;
    } else if (rw * decay < 0.5 * kVelocitySettled) {
      EXPECT_EQ(s.omega[i], rw) << "settled, t = " << t;
    }
  }
  double tau_v = 0, d_v = 0, tau_w = 0, d_w = 0;
  fit_first_order(s.t, s.v, r, &tau_v, &d_v);
  fit_first_order(s.t, s.omega, rw, &tau_w, &d_w);
  EXPECT_NEAR(tau_v, tau, 1e-4);
  EXPECT_NEAR(d_v, delay, 1e-4);
  EXPECT_NEAR(tau_w, tau, 1e-4);
  EXPECT_NEAR(d_w, delay, 1e-4);
}

TEST(SimBaseResponse, DefaultsAreTheDocumentedWorstCase) {
  const SimulationConfig c;
  EXPECT_EQ(c.response.command_delay, 0.05);
  EXPECT_EQ(c.response.velocity_time_constant, 0.15);
  double tau = 0, delay = 0;
  SimulationConfig cfg = c;
  cfg.laser_noise = {.range_stddev = 0.0, .dropout_probability = 0.0};
  const StepResponse s = step_response(cfg, {0.1, 0.0}, 1.5);
  fit_first_order(s.t, s.v, 0.1, &tau, &delay);
  EXPECT_NEAR(tau, 0.15, 1e-3);
  EXPECT_NEAR(delay, 0.05, 1e-3);
}

TEST(SimBaseResponse, LargeStepIsClippedByTheAccelerationLimit) {
  // 0.8 m/s: the lag asks for 0.8 / 0.15 = 5.3 m/s² at first, the base gives 1 m/s².
  const StepResponse s = step_response(response_only(0.05, 0.15), {0.8, 0.0}, 3.0);
  double max_accel = 0.0;
  for (std::size_t i = 1; i < s.t.size(); ++i) {
    max_accel = std::max(max_accel, (s.v[i] - s.v[i - 1]) / (s.t[i] - s.t[i - 1]));
  }
  EXPECT_LE(max_accel, 1.0 + 1e-9);
  EXPECT_GT(max_accel, 0.99) << "the limit should be reached";
  // Slower than the limit alone (0.8 s to 0.8 m/s after the delay) and than the lag alone.
  const auto reached = std::find_if(s.v.begin(), s.v.end(), [](double v) { return v > 0.76; });
  ASSERT_NE(reached, s.v.end());
  const double t95 = s.t[static_cast<std::size_t>(reached - s.v.begin())];
  EXPECT_GT(t95, 0.05 + 0.76);
  EXPECT_GT(t95, 0.05 + 0.15 * std::log(20.0));
}

TEST(SimBaseResponse, CommandsAreAppliedInOrderEachAfterTheDelay) {
  const auto map = test::walled_room();
  SimulatedWorld w(map, response_only(0.05, 0.0));
  w.set_pose({5.0, 5.0, 0.0});
  w.set_command({0.3, 0.0});
  w.advance(0.02);
  w.set_command({0.1, 0.0});
  ASSERT_EQ(w.commands_in_flight(), 2u);
  EXPECT_EQ(w.command_in_flight(0).sent, 0.0);
  EXPECT_EQ(w.command_in_flight(1).command.v, 0.1);
  w.advance(0.0299);  // t = 0.0499: nothing has arrived
  EXPECT_EQ(w.base_state().last_command.v, 0.0);
  EXPECT_EQ(w.true_velocity().v, 0.0);
  w.advance(0.0002);  // t = 0.0501: the first has
  EXPECT_EQ(w.base_state().last_command.v, 0.3);
  EXPECT_EQ(w.commands_in_flight(), 1u);
  EXPECT_GT(w.true_velocity().v, 0.0);
  w.advance(0.02);  // t = 0.0701: the second too
  EXPECT_EQ(w.base_state().last_command.v, 0.1);
  EXPECT_EQ(w.commands_in_flight(), 0u);
}

TEST(SimBaseResponse, CommandTimeoutCountsFromArrivalAtTheBase) {
  const auto map = test::walled_room();
  SimulatedWorld w(map, response_only(0.05, 0.15));
  w.set_pose({5.0, 5.0, 0.0});
  w.set_command({0.2, 0.0});  // sent once, at t = 0; arrives at 0.05
  w.advance(0.44);
  EXPECT_FALSE(w.command_timed_out()) << "0.39 s after arrival";
  w.advance(0.02);
  EXPECT_TRUE(w.command_timed_out()) << "0.41 s after arrival";
}

TEST(SimBaseResponse, NonFiniteCommandIsAStopThatTravelsLikeAnyOther) {
  const auto map = test::walled_room();
  SimulatedWorld w(map, response_only(0.05, 0.0));
  w.set_pose({5.0, 5.0, 0.0});
  w.set_command({0.5, 0.0});
  w.advance(0.5);
  w.set_command({std::nan(""), 0.0});
  ASSERT_EQ(w.commands_in_flight(), 1u);
  EXPECT_EQ(w.command_in_flight(0).command.v, 0.0);
  w.advance(0.06);
  EXPECT_EQ(w.base_state().last_command.v, 0.0);
}

// --- odometry ---

/// Odometry-frame displacement of an arc of length s turning by phi, starting at heading yaw.
Pose2 arc(const Pose2& p, double s, double phi) {
  if (std::abs(phi) < 1e-12) return {p.x + s * std::cos(p.yaw), p.y + s * std::sin(p.yaw), p.yaw};
  const double r = s / phi;
  return {p.x + r * (std::sin(p.yaw + phi) - std::sin(p.yaw)),
          p.y + r * (std::cos(p.yaw) - std::cos(p.yaw + phi)), wrap_angle(p.yaw + phi)};
}

SimulationConfig odometry_only(double e_left, double e_right, double e_sep) {
  SimulationConfig c = SimulationConfig::ideal();
  c.laser_noise = {.range_stddev = 0.0, .dropout_probability = 0.0};
  c.odometry_noise.left_wheel_scale_error = e_left;
  c.odometry_noise.right_wheel_scale_error = e_right;
  c.odometry_noise.wheel_separation_error = e_sep;
  return c;
}

/// Holds `cmd` for `t` s at 100 Hz, then zero until the base is at rest.
void drive(SimulatedWorld& w, Twist2 cmd, double t) {
  for (int i = 0; i < static_cast<int>(std::lround(t / 0.01)); ++i) {
    w.set_command(cmd);
    w.advance(0.01);
  }
  for (int i = 0; i < 500 && (w.true_velocity().v != 0.0 || w.true_velocity().omega != 0.0); ++i) {
    w.set_command({});
    w.advance(0.01);
  }
  ASSERT_EQ(w.true_velocity().v, 0.0);
  ASSERT_EQ(w.true_velocity().omega, 0.0);
}

struct WheelErrors {
  double left, right, separation;
};

class SimOdometrySquare : public ::testing::TestWithParam<WheelErrors> {};

// The defaults, and the opposite corner of the tested range (+2 % / −2 %, track −2 %).
INSTANTIATE_TEST_SUITE_P(Errors, SimOdometrySquare,
                         ::testing::Values(WheelErrors{-0.02, -0.015, 0.02},
                                           WheelErrors{0.02, -0.02, -0.02}));

TEST_P(SimOdometrySquare, DriftOverADrivenSquareMatchesTheClosedForm) {
  const double el = GetParam().left, er = GetParam().right, eb = GetParam().separation, b = 0.54;
  const auto map = test::walled_room();
  SimulatedWorld w(map, odometry_only(el, er, eb));
  const Pose2 start{3.0, 3.0, 0.0};
  w.set_pose(start);
  // Oracle: a straight true segment of length L reads as an arc of length L (1 + ē) turning by
  // L (e_r − e_l) / b; an in-place true turn by α reads as an arc turning by α (1 + e_b)(1 + ē)
  // of length α b (1 + e_b)(e_r − e_l) / 4 (ē = (e_l + e_r) / 2).
  const double mean = 0.5 * (el + er);
  Pose2 oracle = start;
  for (int side = 0; side < 4; ++side) {
    Pose2 before = w.true_pose();
    drive(w, {0.5, 0.0}, 6.0);
    const double length = std::hypot(w.true_pose().x - before.x, w.true_pose().y - before.y);
    ASSERT_NEAR(w.true_pose().yaw, before.yaw, 1e-12) << "the true path must be straight";
    oracle = arc(oracle, length * (1 + mean), length * (er - el) / b);
    before = w.true_pose();
    drive(w, {0.0, 0.5}, std::numbers::pi / 2 / 0.5 - 0.5 / 3.0);
    const double alpha = wrap_angle(w.true_pose().yaw - before.yaw);
    ASSERT_NEAR(w.true_pose().x, before.x, 1e-12) << "the true turn must be in place";
    oracle = arc(oracle, alpha * b * (1 + eb) * (er - el) / 4, alpha * (1 + eb) * (1 + mean));
  }
  const Pose2 odom = w.base_state().odom_pose;
  // The odometry's midpoint rule vs the exact arcs: a relative error of (Δyaw per step)² / 24.
  EXPECT_NEAR(odom.x, oracle.x, 1e-6);
  EXPECT_NEAR(odom.y, oracle.y, 1e-6);
  EXPECT_NEAR(wrap_angle(odom.yaw - oracle.yaw), 0.0, 1e-9);
  // ... and it really drifted: 12 m driven, 2π turned.
  EXPECT_GT(std::hypot(odom.x - w.true_pose().x, odom.y - w.true_pose().y), 0.1);
  EXPECT_GT(std::abs(wrap_angle(odom.yaw - w.true_pose().yaw)), 0.1);
}

TEST(SimOdometry, ReportedVelocityIsReadThroughTheWheels) {
  const auto map = test::walled_room();
  SimulatedWorld w(map, odometry_only(-0.02, -0.015, 0.02));
  w.set_pose({3.0, 3.0, 0.0});
  for (int i = 0; i < 200; ++i) {
    w.set_command({0.5, 0.0});
    w.advance(0.01);
  }
  ASSERT_EQ(w.true_velocity().v, 0.5);
  EXPECT_NEAR(w.base_state().velocity.v, 0.5 * (1 - 0.0175), 1e-12);
  EXPECT_NEAR(w.base_state().velocity.omega, 0.5 * 0.005 / 0.54, 1e-12);
}

TEST(SimOdometry, YawDriftsAtItsRateEvenAtRest) {
  SimulationConfig cfg = odometry_only(0, 0, 0);
  cfg.odometry_noise.yaw_drift_rate = 2e-3;
  const auto map = test::walled_room();
  SimulatedWorld w(map, cfg);
  w.set_pose({3.0, 3.0, 0.5});
  w.advance(10.0);
  EXPECT_NEAR(w.base_state().odom_pose.yaw, 0.5 + 0.02, 1e-12);
  EXPECT_EQ(w.base_state().odom_pose.x, 3.0);
  EXPECT_EQ(w.true_pose().yaw, 0.5);
}

TEST(SimOdometry, SlipEventsAreSeededAndComeAtTheirRate) {
  SimulationConfig cfg = odometry_only(0, 0, 0);
  cfg.odometry_noise.slip_rate = 1.0;  // per metre of wheel travel
  cfg.odometry_noise.slip_yaw_stddev = 0.01;
  cfg.odometry_noise.slip_distance_stddev = 0.01;
  cfg.seed = 5;
  const auto map = test::walled_room();
  std::vector<Pose2> ends;
  std::vector<std::uint64_t> counts;
  for (int run = 0; run < 3; ++run) {
    if (run == 2) cfg.seed = 6;
    SimulatedWorld w(map, cfg);
    w.set_pose({1.0, 5.0, 0.0});
    for (int leg = 0; leg < 4; ++leg) {
      drive(w, {leg % 2 == 0 ? 0.5 : -0.3, 0.0}, leg % 2 == 0 ? 12.0 : 20.0);
    }
    ends.push_back(w.base_state().odom_pose);
    counts.push_back(w.odometry_slip_events());
    // The truth is untouched: back where it started, straight.
    EXPECT_NEAR(w.true_pose().yaw, 0.0, 1e-12);
  }
  EXPECT_EQ(ends[0].x, ends[1].x);
  EXPECT_EQ(ends[0].yaw, ends[1].yaw);
  EXPECT_EQ(counts[0], counts[1]);
  EXPECT_NE(ends[0].x, ends[2].x) << "another seed, other slips";
  // ≈ 24 m of wheel travel at 1 slip per metre: Poisson(24), 4.9 σ either side.
  for (std::uint64_t n : counts) {
    EXPECT_GE(n, 5u);
    EXPECT_LE(n, 50u);
  }
  EXPECT_NE(ends[0].yaw, 0.0) << "slips must turn the odometry";
}

// --- laser timing ---

/// The free interior of the walled room is [0.5, 9.5]²: the range along a ray from inside.
double box_range(double x, double y, double angle) {
  const double ux = std::cos(angle), uy = std::sin(angle);
  double t = std::numeric_limits<double>::infinity();
  if (ux > 0) t = std::min(t, (9.5 - x) / ux);
  if (ux < 0) t = std::min(t, (0.5 - x) / ux);
  if (uy > 0) t = std::min(t, (9.5 - y) / uy);
  if (uy < 0) t = std::min(t, (0.5 - y) / uy);
  return t;
}

SimulationConfig laser_only(bool sweep, double latency) {
  SimulationConfig c = SimulationConfig::ideal();
  c.laser_noise = {.range_stddev = 0.0, .dropout_probability = 0.0};
  c.laser_timing = {.sweep = sweep, .delivery_latency = latency};
  return c;
}

struct TurningScan {
  LaserScan scan;
  double appeared{0.0};  // [s] world time at which latest_scan() first held it
  double t_ref{0.0}, yaw_ref{0.0}, omega{0.0};
};

/// Turns in place at a constant rate and returns the first scan stamped after the ramp.
TurningScan scan_while_turning(const SimulationConfig& cfg) {
  const auto map = test::walled_room();
  SimulatedWorld w(map, cfg);
  w.set_pose({5.0, 5.0, 0.3});
  TurningScan r;
  r.omega = 1.2;
  while (w.true_velocity().omega < r.omega) {  // ramp at 3 rad/s² (0.4 s)
    w.set_command({0.0, r.omega});
    w.advance(0.01);
  }
  r.t_ref = w.time();
  r.yaw_ref = w.true_pose().yaw;
  const std::uint64_t seen = w.latest_scan() ? w.latest_scan()->sequence : ~0ULL;
  std::uint64_t first_after = ~0ULL;
  for (int i = 0; i < 20000; ++i) {
    w.set_command({0.0, r.omega});
    w.advance(1e-4);
    const auto& s = w.latest_scan();
    if (!s || s->sequence == seen || s->sequence == first_after) continue;
    if (s->stamp <= r.t_ref) {
      first_after = s->sequence;  // measured (partly) during the ramp: skip it
      continue;
    }
    r.scan = *s;
    r.appeared = w.time();
    break;
  }
  return r;
}

TEST(SimLaserTiming, EachBeamSeesTheWorldFromThePoseAtItsOwnInstant) {
  const SimulationConfig cfg = laser_only(true, 0.01);
  const maps::LaserGeometry& g = cfg.laser;
  const TurningScan r = scan_while_turning(cfg);
  ASSERT_EQ(r.scan.ranges.size(), static_cast<std::size_t>(g.beams()));
  const double dt = g.time_increment();
  // Scans start on the laser's schedule (t = k T) and appear after the sweep plus the latency.
  const double k = r.scan.stamp / g.scan_period;
  EXPECT_NEAR(k, std::round(k), 1e-9);
  const double ready = r.scan.stamp + (g.beams() - 1) * dt + 0.01;
  EXPECT_GE(r.appeared, ready - 1e-9);
  EXPECT_LT(r.appeared, ready + 1e-4 + 1e-9);
  double worst = 0.0, worst_if_instant = 0.0;
  for (int i = 0; i < g.beams(); ++i) {
    const double t = r.scan.stamp + i * dt;
    const double yaw = r.yaw_ref + r.omega * (t - r.t_ref);  // constant rate: exact
    const double lx = 5.0 + cfg.laser_mount.x * std::cos(yaw);
    const double ly = 5.0 + cfg.laser_mount.x * std::sin(yaw);
    const double a = g.angle_of(g.first_step + i);
    const double expected = box_range(lx, ly, yaw + a);
    const double got = r.scan.ranges[static_cast<std::size_t>(i)];
    worst = std::max(worst, std::abs(got - expected));
    const double yaw0 = r.yaw_ref + r.omega * (r.scan.stamp - r.t_ref);
    const double instant = box_range(5.0 + cfg.laser_mount.x * std::cos(yaw0),
                                     5.0 + cfg.laser_mount.x * std::sin(yaw0), yaw0 + a);
    worst_if_instant = std::max(worst_if_instant, std::abs(got - instant));
  }
  // float ranges (≤ 6.4 m: 0.5 µm) and the laser's 10 ms chords of its 0.25 m circle (≈ 2 µm).
  EXPECT_LT(worst, 1e-5);
  // The oracle can tell: the same scan taken in one instant at its stamp is centimetres off.
  EXPECT_GT(worst_if_instant, 0.02);
}

TEST(SimLaserTiming, InstantScanIsTakenAtItsStampAndDeliveredLate) {
  const SimulationConfig cfg = laser_only(false, 0.03);
  const maps::LaserGeometry& g = cfg.laser;
  const TurningScan r = scan_while_turning(cfg);
  ASSERT_EQ(r.scan.ranges.size(), static_cast<std::size_t>(g.beams()));
  EXPECT_GE(r.appeared, r.scan.stamp + 0.03 - 1e-9);
  EXPECT_LT(r.appeared, r.scan.stamp + 0.03 + 1e-4 + 1e-9);
  const double yaw0 = r.yaw_ref + r.omega * (r.scan.stamp - r.t_ref);
  double worst = 0.0;
  for (int i = 0; i < g.beams(); ++i) {
    const double expected =
        box_range(5.0 + cfg.laser_mount.x * std::cos(yaw0),
                  5.0 + cfg.laser_mount.x * std::sin(yaw0), yaw0 + g.angle_of(g.first_step + i));
    worst = std::max(worst, std::abs(r.scan.ranges[static_cast<std::size_t>(i)] - expected));
  }
  EXPECT_LT(worst, 1e-5);
}

TEST(SimLaserTiming, DefaultScanIsSweptAndAtLeastItsSweepPlusLatencyOld) {
  SimulationConfig cfg;
  const maps::LaserGeometry& g = cfg.laser;
  EXPECT_TRUE(cfg.laser_timing.sweep);
  EXPECT_EQ(cfg.laser_timing.delivery_latency, 0.01);
  const auto map = test::walled_room();
  SimulatedWorld w(map, cfg);
  w.set_pose({5.0, 5.0, 0.0});
  const double min_age = (g.beams() - 1) * g.time_increment() + 0.01;  // 28.75 ms (UTM-30LX)
  EXPECT_NEAR(min_age, 0.02875, 1e-12);
  std::uint64_t last = ~0ULL;
  int scans = 0;
  for (int i = 0; i < 1000; ++i) {
    w.advance(1e-3);
    const auto& s = w.latest_scan();
    if (!s) {
      EXPECT_LT(w.time(), min_age + 1e-9) << "no scan yet at t = " << w.time();
      continue;
    }
    const double age = w.time() - s->stamp;
    EXPECT_GE(age, min_age - 1e-9);
    EXPECT_LT(age, min_age + g.scan_period + 1e-9);
    if (s->sequence != last) {
      EXPECT_LT(age, min_age + 1e-3 + 1e-9) << "a scan appears as soon as it is delivered";
      if (last != ~0ULL) {
        EXPECT_EQ(s->sequence, last + 1);
      }
      last = s->sequence;
      ++scans;
    }
  }
  EXPECT_EQ(scans, 39);  // stamps 0, 25 ms, ..., 950 ms; the one at 975 ms arrives after 1 s
}

TEST(SimLaserTiming, SetPoseDropsTheSweepInProgress) {
  const auto map = test::walled_room();
  SimulatedWorld w(map, laser_only(true, 0.01));
  w.set_pose({5.0, 5.0, 0.0});
  w.advance(0.035);  // the scan stamped 25 ms is being measured
  w.set_pose({3.0, 3.0, 0.0});
  w.advance(0.03);
  ASSERT_TRUE(w.latest_scan());
  EXPECT_EQ(w.latest_scan()->stamp, 0.0) << "only the scan finished before the teleport";
  w.advance(0.03);  // the one stamped 50 ms, measured wholly at the new pose
  EXPECT_EQ(w.latest_scan()->stamp, 0.05);
  const maps::LaserGeometry& g = w.config().laser;
  const float ahead =
      w.latest_scan()->ranges[static_cast<std::size_t>(g.front_step - g.first_step)];
  EXPECT_NEAR(ahead, 9.5 - 3.25, 1e-5);
}

// --- validation ---

TEST(SimRealismConfig, InvalidValuesAreRejectedWithTheFieldName) {
  const auto expect_rejected = [](SimulationConfig c, const std::string& field) {
    try {
      c.validate();
      ADD_FAILURE() << field << " was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(), HasSubstr(field));
    }
  };
  const double nan = std::nan("");
  SimulationConfig c;
  c.validate();
  SimulationConfig::ideal().validate();
  auto with = [&](auto set) {
    SimulationConfig x;
    set(x);
    return x;
  };
  expect_rejected(with([&](SimulationConfig& x) { x.response.command_delay = -0.01; }),
                  "response.command_delay");
  expect_rejected(with([&](SimulationConfig& x) { x.response.command_delay = nan; }),
                  "response.command_delay");
  expect_rejected(with([&](SimulationConfig& x) { x.response.command_delay = 2.0; }),
                  "response.command_delay");
  expect_rejected(with([&](SimulationConfig& x) { x.response.velocity_time_constant = -0.1; }),
                  "response.velocity_time_constant");
  expect_rejected(with([&](SimulationConfig& x) { x.response.velocity_time_constant = nan; }),
                  "response.velocity_time_constant");
  expect_rejected(with([&](SimulationConfig& x) { x.laser_timing.delivery_latency = -1e-3; }),
                  "laser_timing.delivery_latency");
  expect_rejected(with([&](SimulationConfig& x) { x.laser_timing.delivery_latency = nan; }),
                  "laser_timing.delivery_latency");
  expect_rejected(with([&](SimulationConfig& x) { x.odometry_noise.left_wheel_scale_error = nan; }),
                  "odometry_noise.left_wheel_scale_error");
  expect_rejected(
      with([&](SimulationConfig& x) { x.odometry_noise.right_wheel_scale_error = -0.6; }),
      "odometry_noise.right_wheel_scale_error");
  expect_rejected(with([&](SimulationConfig& x) { x.odometry_noise.wheel_separation = 0.0; }),
                  "odometry_noise.wheel_separation");
  expect_rejected(with([&](SimulationConfig& x) { x.odometry_noise.wheel_separation_error = nan; }),
                  "odometry_noise.wheel_separation_error");
  expect_rejected(with([&](SimulationConfig& x) { x.odometry_noise.yaw_drift_rate = nan; }),
                  "odometry_noise.yaw_drift_rate");
  expect_rejected(with([&](SimulationConfig& x) { x.odometry_noise.slip_rate = -1.0; }),
                  "odometry_noise.slip_rate");
  expect_rejected(with([&](SimulationConfig& x) { x.odometry_noise.slip_yaw_stddev = -1.0; }),
                  "odometry_noise.slip_yaw_stddev");
  expect_rejected(with([&](SimulationConfig& x) { x.odometry_noise.slip_distance_stddev = nan; }),
                  "odometry_noise.slip_distance_stddev");
  const auto map = test::walled_room();
  SimulationConfig bad;
  bad.response.velocity_time_constant = -1.0;
  EXPECT_THROW(SimulatedWorld(map, bad), std::invalid_argument);
}

}  // namespace
}  // namespace safenav::hardware::sim
