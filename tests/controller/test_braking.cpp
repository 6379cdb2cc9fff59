// The braking-distance bound, checked against the acceleration-limited unicycle itself: command
// the bound for one period, then brake as hard as the base allows while turning as badly as
// possible; the true clearance must never drop below the margin.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "controller/cbf.hpp"
#include "controller/unicycle_model.hpp"
#include "test_seed.hpp"

using namespace safenav::controller;
using safenav::Pose2;
using safenav::Twist2;

namespace {

constexpr double kT = 0.025;

/// Smallest clearance h over the plan: u for one period with the yaw-rate command at +-max
/// (the worst turn), then the fallback v = 0, omega = 0 (the base brakes both at its limits).
/// A moving obstacle keeps its velocity for the plan's stopping time T + u/a (the bound's
/// assumption), then stands.
double worst_clearance(const UnicycleLimits& lim, Twist2 v0, double u, const Obstacle& world,
                       double R, int turn_sign) {
  constexpr int kSub = 25;  // 1 ms checks
  UnicycleModel m(lim, {0, 0, 0}, v0);
  Obstacle o = world;
  const double horizon = kT + u / lim.max_linear_acceleration;
  double worst = std::hypot(o.x, o.y) - R - o.radius;
  Twist2 cmd{u, turn_sign * lim.max_yaw_rate};
  double t = 0.0;
  for (int k = 0; k < 2000; ++k) {
    for (int j = 0; j < kSub; ++j) {
      m.step(cmd, kT / kSub);
      const double moving = std::clamp(horizon - t, 0.0, kT / kSub);
      o.x += o.vx * moving;
      o.y += o.vy * moving;
      t += kT / kSub;
      worst = std::min(worst, std::hypot(o.x - m.pose().x, o.y - m.pose().y) - R - o.radius);
    }
    cmd = {0.0, 0.0};
    if (m.velocity().v == 0.0) break;
  }
  return worst;
}

}  // namespace

TEST(BrakingBound, HeadOnBoundIsExact) {
  // Obstacle dead ahead, no turning. Speeding up (u >= v0) the plan's path is at most
  // T u + u^2/(2a); slowing down (u < v0), T (v0 + u)/2 + u^2/(2a).
  const double a = 0.5;
  const BrakingModel m{kT, a, 0.0, 0.0, 1.0, 0.0};
  {
    const double v0 = 0.3, h = 0.8;
    const double u = braking_speed_bound(barrier({h + 0.4, 0.0, 0.0}, 0.4, 0.0), v0, 1.0, m);
    ASSERT_GE(u, v0);
    EXPECT_NEAR(kT * u + u * u / (2 * a), h, 1e-12);
  }
  {
    const double v0 = 0.8, h = 0.3;
    const double u = braking_speed_bound(barrier({h + 0.4, 0.0, 0.0}, 0.4, 0.0), v0, 1.0, m);
    ASSERT_LT(u, v0);
    EXPECT_NEAR(kT * (v0 + u) / 2 + u * u / (2 * a), h, 1e-12);
  }
}

TEST(BrakingBound, AbeamOrBehindNeverBlocksAndInsideTheMarginOnlyForbidsGettingCloser) {
  // The old bound returned -1 for every obstacle with h < margin, at any bearing (c = 0 case).
  const BrakingModel m{kT, 0.5, 0.0, 1.0, 2.0, 0.02};
  for (double h : {-0.2, 0.0, 0.01}) {
    // Just behind abeam: beyond the heading cone of a robot at rest (alpha T^2 = 1.25 mrad).
    const double bearing = 0.5 * std::numbers::pi + 0.01;
    const Barrier abeam =
        barrier({(h + 0.4) * std::cos(bearing), (h + 0.4) * std::sin(bearing), 0.0}, 0.4, 0.0);
    const Barrier behind = barrier({-(h + 0.4), 0.0, 0.0}, 0.4, 0.0);
    const Barrier ahead = barrier({h + 0.4, 0.0, 0.0}, 0.4, 0.0);
    EXPECT_TRUE(std::isinf(braking_speed_bound(abeam, 0.0, 0.0125, m))) << h;
    EXPECT_TRUE(std::isinf(braking_speed_bound(behind, 0.5, 0.5125, m))) << h;
    EXPECT_EQ(braking_speed_bound(ahead, 0.0, 0.0125, m), 0.0) << "at rest: stay " << h;
    EXPECT_LT(braking_speed_bound(ahead, 0.3, 0.3125, m), 0.0) << "moving toward it " << h;
  }
}

TEST(BrakingBound, NeverUnsafeInClosedLoopWithWorstTurning) {
  const unsigned seed = test_seed();
  std::mt19937 rng(seed);
  auto uniform = [&](double lo, double hi) {
    return std::uniform_real_distribution<>(lo, hi)(rng);
  };
  const UnicycleLimits lim{1.0, 0.0, 1.0, 0.5, 2.0};
  int bounded = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const double R = 0.4, margin = uniform(0.0, 0.05);
    const Twist2 v0{uniform(0, 1.0), uniform(-1, 1)};
    const double dist = uniform(0.5, 3.0), bearing = uniform(-std::numbers::pi, std::numbers::pi);
    const bool moving = trial % 2 == 1;
    Obstacle o{dist * std::cos(bearing), dist * std::sin(bearing), uniform(0, 0.3),
               moving ? uniform(-1.5, 1.5) : 0.0, moving ? uniform(-1.5, 1.5) : 0.0};
    const Barrier b = barrier(o, R, 0.0);
    if (b.h <= margin) continue;
    const BrakingModel m{kT,
                         lim.max_linear_acceleration,
                         v0.omega,
                         lim.max_yaw_rate,
                         lim.max_angular_acceleration,
                         margin};
    const double u_hi = std::min(lim.max_forward_speed, v0.v + lim.max_linear_acceleration * kT);
    const double u_lo = std::max(0.0, v0.v - lim.max_linear_acceleration * kT);
    const double bound = braking_speed_bound(b, v0.v, u_hi, m);
    if (bound < u_lo) continue;  // the controller would report Infeasible
    ++bounded;
    const double u = std::min(bound, u_hi);
    for (int turn : {-1, 1}) {
      const double clearance = worst_clearance(lim, v0, u, o, R, turn);
      EXPECT_GE(clearance, margin - 1e-6)
          << "seed " << seed << " trial " << trial << " u " << u << " v0 " << v0.v;
    }
  }
  EXPECT_GT(bounded, 100);
}
