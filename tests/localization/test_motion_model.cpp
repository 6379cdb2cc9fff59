// The odometry motion model: the decomposition of an increment, and the moments of sampled
// poses against their closed form (three independent Gaussians pushed through the unicycle
// geometry: E[cos phi] = cos(mu) exp(-s^2/2), Stein's lemma for the covariances with phi).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "localization/motion_model.hpp"

namespace safenav::localization {
namespace {

TEST(MotionModel, DecomposesForwardBackwardAndTurnInPlace) {
  const MotionNoise n{0.2, 0.2, 0.2, 0.2};
  const MotionIncrement f = decompose({1, 2, 0.5}, {1 + std::cos(0.5), 2 + std::sin(0.5), 0.5}, n);
  EXPECT_NEAR(f.rot1, 0.0, 1e-12);
  EXPECT_NEAR(f.trans, 1.0, 1e-12);
  EXPECT_NEAR(f.rot2, 0.0, 1e-12);
  EXPECT_NEAR(f.sigma_trans, std::sqrt(0.2), 1e-12);
  EXPECT_NEAR(f.sigma_rot1, std::sqrt(0.2), 1e-12);  // alpha2 * trans^2
  // Backwards: rot1 = pi, but it counts as no turn in the noise.
  const MotionIncrement b = decompose({0, 0, 0}, {-0.5, 0, 0}, n);
  EXPECT_NEAR(std::abs(b.rot1), std::numbers::pi, 1e-12);
  EXPECT_NEAR(b.sigma_rot1, std::sqrt(0.2) * 0.5, 1e-12);
  EXPECT_NEAR(b.sigma_trans, std::sqrt(0.2) * 0.5, 1e-12);
  // Turn in place: no direction of travel.
  const MotionIncrement r = decompose({0, 0, 0}, {0.001, 0, 0.3}, n);
  EXPECT_EQ(r.rot1, 0.0);
  EXPECT_NEAR(r.rot2, 0.3, 1e-12);
  EXPECT_NEAR(r.sigma_rot2, std::sqrt(0.2 * 0.09 + 0.2 * 1e-6), 1e-12);
  EXPECT_NEAR(r.sigma_trans, std::sqrt(0.2 * 1e-6 + 0.2 * 0.09), 1e-12);
}

struct Moments {
  double mean[3]{};
  double cov[3][3]{};
};

/// Closed-form mean and covariance of (x, y, yaw) after sample_motion from `p`.
Moments closed_form(const Pose2& p, const MotionIncrement& inc) {
  const double mu = p.yaw + inc.rot1;
  const double s1 = inc.sigma_rot1 * inc.sigma_rot1;
  const double st = inc.sigma_trans * inc.sigma_trans;
  const double s2 = inc.sigma_rot2 * inc.sigma_rot2;
  const double t = inc.trans;
  const double e1 = std::exp(-s1 / 2.0);
  const double e2 = std::exp(-2.0 * s1);
  const double ec = std::cos(mu) * e1;  // E[cos phi]
  const double es = std::sin(mu) * e1;  // E[sin phi]
  const double t2 = t * t + st;         // E[t'^2]
  Moments m;
  m.mean[0] = p.x + t * ec;
  m.mean[1] = p.y + t * es;
  m.mean[2] = mu + inc.rot2;
  m.cov[0][0] = t2 * (1.0 + std::cos(2 * mu) * e2) / 2.0 - t * t * ec * ec;
  m.cov[1][1] = t2 * (1.0 - std::cos(2 * mu) * e2) / 2.0 - t * t * es * es;
  m.cov[0][1] = m.cov[1][0] = t2 * std::sin(2 * mu) * e2 / 2.0 - t * t * ec * es;
  m.cov[0][2] = m.cov[2][0] = -t * s1 * es;  // Cov(cos phi, phi) = -s1 E[sin phi]
  m.cov[1][2] = m.cov[2][1] = t * s1 * ec;
  m.cov[2][2] = s1 + s2;
  return m;
}

class MotionMoments : public ::testing::TestWithParam<Pose2> {};

TEST_P(MotionMoments, SampleMeanAndCovarianceMatchTheClosedForm) {
  const Pose2 start{2.0, -1.0, 0.7};
  const Pose2 after = compose(start, GetParam());  // the increment in the body frame
  const MotionIncrement inc = decompose(start, after, MotionNoise{0.2, 0.2, 0.2, 0.2});
  maps::Xoshiro256pp rng(42);
  const maps::ZigguratNormal normal;
  constexpr int kSamples = 400000;
  const Moments want = closed_form(start, inc);
  double sum[3]{};
  double sum2[3][3]{};
  for (int i = 0; i < kSamples; ++i) {
    const Pose2 q = sample_motion(start, inc, rng, normal);
    const double v[3] = {q.x - want.mean[0], q.y - want.mean[1], wrap_angle(q.yaw - want.mean[2])};
    for (int a = 0; a < 3; ++a) {
      sum[a] += v[a];
      for (int b = 0; b < 3; ++b) sum2[a][b] += v[a] * v[b];
    }
  }
  for (int a = 0; a < 3; ++a) {
    const double mean_dev = sum[a] / kSamples;
    // Five standard errors of a mean and of a (co)variance estimate.
    EXPECT_NEAR(mean_dev, 0.0, 5.0 * std::sqrt(want.cov[a][a] / kSamples) + 1e-12) << "mean " << a;
    for (int b = 0; b < 3; ++b) {
      const double cov = sum2[a][b] / kSamples - mean_dev * (sum[b] / kSamples);
      const double se =
          std::sqrt((want.cov[a][a] * want.cov[b][b] + want.cov[a][b] * want.cov[a][b]) / kSamples);
      EXPECT_NEAR(cov, want.cov[a][b], 5.0 * se + 1e-12) << "cov " << a << b;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Increments, MotionMoments,
                         ::testing::Values(Pose2{0.25, 0.0, 0.0},     // the update distance
                                           Pose2{0.2, 0.08, 0.3},     // an arc
                                           Pose2{-0.25, 0.02, -0.1},  // reversing
                                           Pose2{0.0, 0.0, 0.2},      // turn in place
                                           Pose2{1.0, -0.6, -1.2}));  // a long, bent step

}  // namespace
}  // namespace safenav::localization
