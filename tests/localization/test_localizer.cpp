// The localizer on simulated drives over the bundled depot map (maps/default, in the repo):
// tracking with drifting odometry, convergence from a wrong initial pose, global localization,
// the kidnapped robot; and determinism. Figures on the real maps: bench_localization.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <numbers>
#include <optional>
#include <vector>

#include "localization/monte_carlo_localizer.hpp"
#include "maps/default_map.hpp"
#include "tests/localization/drive_scenario.hpp"

namespace safenav::localization::test {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

const maps::OccupancyMap& depot() {
  static const maps::OccupancyMap map = maps::OccupancyMap::load(SAFENAV_DEFAULT_MAP_YAML);
  return map;
}

void print(const char* what, const ErrorStats& s) {
  std::printf("  %-28s RMS %.3f m / %.2f deg, max %.3f m / %.2f deg (%d samples)\n", what,
              s.rms_position, s.rms_yaw / kDeg, s.max_position, s.max_yaw / kDeg, s.samples);
}

TEST(Localizer, TracksADepotTourWithDriftingOdometry) {
  DriveConfig cfg;
  cfg.legs = {plan_tour(depot(), 120.0, 3)};
  ASSERT_GT(cfg.legs[0].size(), 3u);
  const std::vector<DriveRecord> recs = drive(depot(), cfg);
  ASSERT_GT(recs.size(), 1000u);
  const ErrorStats mcl = errors_of(recs, false);
  const ErrorStats odo = errors_of(recs, true);
  std::printf("  %.0f s driven\n", recs.back().t);
  print("localized", mcl);
  print("odometry only", odo);
  // The targets (RMS 5 cm / 1.5 deg, max 15 cm) with the test's own margin of none.
  EXPECT_LE(mcl.rms_position, 0.05);
  EXPECT_LE(mcl.rms_yaw, 1.5 * kDeg);
  EXPECT_LE(mcl.max_position, 0.15);
  // And the odometry alone is far off by then (the test would mean nothing otherwise).
  EXPECT_GT(odo.max_position, 1.0);
}

TEST(Localizer, ConvergesFromHalfAMetreAndFifteenDegrees) {
  int converged = 0;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    DriveConfig cfg;
    cfg.seed = seed;
    cfg.legs = {plan_tour(depot(), 25.0, seed + 100)};
    cfg.start = DriveConfig::Start::Offset;
    // The pose given is wrong by 0.5 m and 15 deg, and says so (the defaults' sigmas).
    const double a = seed * 1.1;
    cfg.initial_offset = {0.5 * std::cos(a), 0.5 * std::sin(a), (seed % 2 ? 15.0 : -15.0) * kDeg};
    cfg.initial_sigma_xy = cfg.params.initial_sigma_xy;
    cfg.initial_sigma_yaw = cfg.params.initial_sigma_yaw;
    const std::vector<DriveRecord> recs = drive(depot(), cfg);
    const double t = settle_time(recs, 0.15, 3.0 * kDeg);
    const ErrorStats after = errors_of(recs, false, 3.0);
    std::printf("  seed %d: within 15 cm / 3 deg for good after %.2f s; after 3 s: ", int(seed), t);
    print("", after);
    converged += t <= 3.0 && after.rms_position <= 0.05 ? 1 : 0;
  }
  EXPECT_EQ(converged, 6);
}

TEST(Localizer, GlobalLocalizationFindsTheRobotOnTheDepot) {
  int found = 0;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    DriveConfig cfg;
    cfg.seed = seed;
    cfg.legs = {plan_tour(depot(), 30.0, seed + 200)};
    cfg.start = DriveConfig::Start::Global;
    const std::vector<DriveRecord> recs = drive(depot(), cfg);
    // Found: within 15 cm and 5 deg from then on, and tracking to 5 cm RMS after that.
    const double t = settle_time(recs, 0.15, 5.0 * kDeg);
    const ErrorStats after = errors_of(recs, false, t);
    std::printf("  seed %d: within 15 cm / 5 deg for good after %.2f s of %.1f s; then ", int(seed),
                t, recs.back().t);
    print("", after);
    found += t <= 20.0 && after.rms_position <= 0.05 ? 1 : 0;
  }
  EXPECT_GE(found, 5);
}

TEST(Localizer, KidnappedRobotIsDetectedAndRecovered) {
  DriveConfig cfg;
  cfg.seed = 5;
  const std::vector<Pose2> first = plan_tour(depot(), 15.0, 300);
  ASSERT_FALSE(first.empty());
  const std::optional<Pose2> elsewhere = point_at_distance(depot(), first.back(), 5.0, 301);
  ASSERT_TRUE(elsewhere);
  cfg.legs = {first, plan_tour(depot(), 60.0, 302, *elsewhere)};
  const std::vector<DriveRecord> recs = drive(depot(), cfg);
  double kidnap_t = 0.0;
  double conf_before = 1.0;
  for (const DriveRecord& r : recs)
    if (r.leg == 0) {
      kidnap_t = r.t;
      conf_before = std::min(conf_before, r.t > 2.0 ? r.confidence : 1.0);
    }
  double conf_after = 1.0;
  for (const DriveRecord& r : recs)
    if (r.leg == 1 && r.t < kidnap_t + 2.0) conf_after = std::min(conf_after, r.confidence);
  const double recovered = settle_time(recs, 0.15, 5.0 * kDeg) - kidnap_t;
  std::printf(
      "  confidence >= %.2f before, down to %.2f within 2 s of the kidnap; recovered %.1f s "
      "after it (drive ends %.1f s after)\n",
      conf_before, conf_after, recovered, recs.back().t - kidnap_t);
  EXPECT_GE(conf_before, 0.7);
  EXPECT_LE(conf_after, 0.4);
  EXPECT_LE(recovered, 40.0);
  const ErrorStats tail = errors_of(recs, false, kidnap_t + 40.0);
  EXPECT_LE(tail.max_position, 0.15);
}

TEST(Localizer, SameSeedSameParticlesDifferentSeedDifferentParticles) {
  DriveConfig cfg;
  cfg.legs = {plan_tour(depot(), 10.0, 9)};
  auto final_particles = [&](std::uint64_t seed) {
    cfg.seed = seed;
    std::vector<Particle> out;
    drive(depot(), cfg, [&](const MonteCarloLocalizer& m) {
      out.assign(m.particles().begin(), m.particles().end());
    });
    return out;
  };
  const std::vector<Particle> a = final_particles(4);
  const std::vector<Particle> b = final_particles(4);
  const std::vector<Particle> c = final_particles(5);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_FALSE(a.empty());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].x, b[i].x);
    EXPECT_EQ(a[i].y, b[i].y);
    EXPECT_EQ(a[i].yaw, b[i].yaw);
  }
  EXPECT_TRUE(a.size() != c.size() || a[0].x != c[0].x);
}

TEST(Localizer, WaitsForMotionBeforeUsingAnotherScan) {
  const auto field = std::make_shared<const LikelihoodField>(depot());
  MonteCarloLocalizer mcl(field);
  const Pose2 odom{};
  EXPECT_FALSE(mcl.wants_update(odom));  // not initialised
  mcl.set_pose({5.0, 3.0, 0.0}, odom);
  EXPECT_TRUE(mcl.wants_update(odom));  // the first scan is always used
  std::vector<float> ranges(1081, std::numeric_limits<float>::infinity());
  const controller::ScanView view{ranges, -2.35, 0.00436, 0.02, 30.0, {}};
  EXPECT_TRUE(mcl.update(odom, view));
  EXPECT_FALSE(mcl.wants_update({0.2, 0.0, 0.0}));
  EXPECT_FALSE(mcl.update({0.2, 0.0, 0.0}, view));
  EXPECT_TRUE(mcl.wants_update({0.25, 0.0, 0.0}));
  EXPECT_TRUE(mcl.wants_update({0.0, 0.0, 0.2}));
  EXPECT_TRUE(mcl.wants_update({0.0, 0.0, -0.2}));
  // A scan without one usable return leaves the estimate at the pose given.
  EXPECT_EQ(mcl.estimate().beams, 0);
  EXPECT_NEAR(mcl.estimate().pose.x, 5.0, 0.2);
}

TEST(Localizer, RejectsInvalidParameters) {
  const auto field = std::make_shared<const LikelihoodField>(depot());
  LocalizationParams p;
  p.sigma_hit = 0.0;
  EXPECT_THROW(MonteCarloLocalizer(field, p), std::invalid_argument);
  p = {};
  p.max_particles = p.min_particles - 1;
  EXPECT_THROW(MonteCarloLocalizer(field, p), std::invalid_argument);
  p = {};
  p.alpha_slow = 0.2;  // not below alpha_fast
  EXPECT_THROW(MonteCarloLocalizer(field, p), std::invalid_argument);
  p = {};
  p.likelihood_exponent = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(MonteCarloLocalizer(field, p), std::invalid_argument);
  EXPECT_THROW(MonteCarloLocalizer(nullptr), std::invalid_argument);
}

TEST(Localizer, MapToOdomComposesTheOdometryIntoTheEstimate) {
  DriveConfig cfg;
  cfg.legs = {plan_tour(depot(), 8.0, 12)};
  int checked = 0;
  drive(depot(), cfg, [&](const MonteCarloLocalizer& m) {
    const PoseEstimate& e = m.estimate();
    if (e.updates == 0) return;
    // At the odometry of the last update, map_pose is the estimate itself.
    const Pose2 odom_at_update = compose(inverse(e.map_to_odom), e.pose);
    const Pose2 back = m.map_pose(odom_at_update);
    ASSERT_NEAR(back.x, e.pose.x, 1e-9);
    ASSERT_NEAR(back.y, e.pose.y, 1e-9);
    ASSERT_NEAR(wrap_angle(back.yaw - e.pose.yaw), 0.0, 1e-9);
    // The covariance is symmetric with a non-negative diagonal, and small while tracking.
    ASSERT_EQ(e.covariance[1], e.covariance[3]);
    ASSERT_GE(e.covariance[0], 0.0);
    ASSERT_LT(e.covariance[0] + e.covariance[4], 0.1);
    ++checked;
  });
  EXPECT_GT(checked, 100);
}

}  // namespace
}  // namespace safenav::localization::test
