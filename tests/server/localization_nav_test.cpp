// Localization in the running robot (issue #17 items 2-3): the trust rule over the filter's
// estimates, what the Navigator does with its verdicts, a drive on a wrong map pose (no
// clearance violation: the barriers read the laser), and a kidnapped robot in the simulated
// real base (navigation pauses with "localization lost", then resumes once re-converged).

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>

#include "hardware/sim/simulated_world.hpp"
#include "maps/default_map.hpp"
#include "maps/occupancy_map.hpp"
#include "server/mission/mission.hpp"
#include "server/nav/localization_guard.hpp"
#include "server/nav/navigator.hpp"
#include "tests/server/base_state_stub.hpp"

namespace safenav::server {
namespace {

using ::testing::HasSubstr;

// --- The trust rule -------------------------------------------------------------------------

struct Outputs {
  LocalizationOutput out;
  // One filter update at odometry x = `odom_x`, the estimate putting the robot at `map_x`.
  const LocalizationOutput& update(double odom_x, double map_x, double confidence,
                                   double sigma = 0.05) {
    out.has_map = true;
    out.estimate.valid = true;
    out.last_update_odom = {odom_x, 0.0, 0.0};
    out.estimate.pose = {map_x, 0.0, 0.0};
    out.estimate.map_to_odom = {map_x - odom_x, 0.0, 0.0};
    out.estimate.confidence = confidence;
    out.estimate.covariance = {sigma * sigma, 0, 0, 0, sigma * sigma, 0, 0, 0, 0.01 * 0.01};
    ++out.inputs_used;
    ++out.sequence;
    return out;
  }
  const LocalizationOutput& reset() {
    ++out.resets;
    ++out.sequence;
    out.estimate.valid = true;
    out.has_map = true;
    return out;
  }
};

TEST(LocalizationGuard, TrustsAfterTwoGoodUpdatesAndNotBefore) {
  LocalizationGuard g;
  Outputs o;
  g.on_output(o.reset());
  EXPECT_EQ(g.verdict().state, LocalizationState::Converging);
  g.on_output(o.update(0.0, 1.0, 0.9));
  EXPECT_EQ(g.verdict().state, LocalizationState::Converging);
  g.on_output(o.update(0.25, 1.25, 0.9));
  EXPECT_EQ(g.verdict().state, LocalizationState::Ok);
  EXPECT_FALSE(g.verdict().degraded);
  EXPECT_DOUBLE_EQ(g.verdict().map_to_odom.x, 1.0);
}

TEST(LocalizationGuard, WideSpreadIsNotTrustedWhateverTheConfidence) {
  LocalizationGuard g;
  Outputs o;
  g.on_output(o.reset());
  for (int i = 0; i < 5; ++i) g.on_output(o.update(0.25 * i, 1.0 + 0.25 * i, 0.95, 0.4));
  EXPECT_EQ(g.verdict().state, LocalizationState::Converging);
}

TEST(LocalizationGuard, OneUpdateBelowParSlowsDownTwoBadOnesAreLost) {
  LocalizationGuard g;
  Outputs o;
  g.on_output(o.reset());
  g.on_output(o.update(0.0, 1.0, 0.9));
  g.on_output(o.update(0.25, 1.25, 0.9));
  ASSERT_EQ(g.verdict().state, LocalizationState::Ok);
  g.on_output(o.update(0.5, 1.5, 0.4));  // below trust, above lost: degraded
  EXPECT_EQ(g.verdict().state, LocalizationState::Ok);
  EXPECT_TRUE(g.verdict().degraded);
  g.on_output(o.update(0.75, 1.75, 0.9));  // good again
  EXPECT_FALSE(g.verdict().degraded);
  g.on_output(o.update(1.0, 2.0, 0.1));
  EXPECT_EQ(g.verdict().state, LocalizationState::Ok);
  EXPECT_TRUE(g.verdict().degraded);
  g.on_output(o.update(1.25, 2.25, 0.1));
  EXPECT_EQ(g.verdict().state, LocalizationState::Lost);
  EXPECT_THAT(g.verdict().reason.c_str(), HasSubstr("confidence 0.10 below 0.25"));
  // Trusted again only after recover_updates (8) good updates in a row: a lost filter's first
  // confident answer is often a look-alike place.
  for (int i = 0; i < 7; ++i) {
    g.on_output(o.update(1.5 + 0.25 * i, 2.5 + 0.25 * i, 0.9));
    EXPECT_EQ(g.verdict().state, LocalizationState::Lost) << i;
  }
  g.on_output(o.update(3.25, 4.25, 0.9));
  EXPECT_EQ(g.verdict().state, LocalizationState::Ok);
}

TEST(LocalizationGuard, AJumpOfTheTrustedEstimateIsLostAtOnce) {
  LocalizationGuard g;
  Outputs o;
  g.on_output(o.reset());
  g.on_output(o.update(0.0, 1.0, 0.9));
  g.on_output(o.update(0.25, 1.25, 0.9));
  g.on_output(o.update(0.5, 1.52, 0.9));  // a 2 cm correction: fine
  EXPECT_EQ(g.verdict().state, LocalizationState::Ok);
  g.on_output(o.update(0.75, 2.6, 0.95));  // 0.83 m away from where map<-odom put it
  EXPECT_EQ(g.verdict().state, LocalizationState::Lost);
  EXPECT_THAT(g.verdict().reason.c_str(), HasSubstr("jumped 0.83 m"));
}

TEST(LocalizationGuard, ANewEstimateStartsOverAndIsNoJump) {
  LocalizationGuard g;
  Outputs o;
  g.on_output(o.reset());
  g.on_output(o.update(0.0, 1.0, 0.9));
  g.on_output(o.update(0.25, 1.25, 0.9));
  g.on_output(o.reset());  // operator's pose estimate 5 m away
  EXPECT_EQ(g.verdict().state, LocalizationState::Converging);
  g.on_output(o.update(0.25, 6.25, 0.9));
  g.on_output(o.update(0.5, 6.5, 0.9));
  EXPECT_EQ(g.verdict().state, LocalizationState::Ok);
  LocalizationOutput none = o.out;
  none.estimate.valid = false;
  ++none.resets;
  g.on_output(none);  // a new map: no estimate
  EXPECT_EQ(g.verdict().state, LocalizationState::Lost);
  EXPECT_THAT(g.verdict().reason.c_str(), HasSubstr("no pose estimate"));
}

TEST(LocalizationGuard, AGlobalSpreadNeedsAsManyUpdatesAsALostEstimate) {
  LocalizationGuard g;
  Outputs o;
  o.reset();
  o.out.estimate.covariance = {1e6, 0, 0, 0, 1e6, 0, 0, 0, 3.3};  // the uniform spread
  g.on_output(o.out);
  EXPECT_EQ(g.verdict().state, LocalizationState::Converging);
  for (int i = 0; i < 7; ++i) {
    g.on_output(o.update(0.0, 1.0, 0.9));
    EXPECT_EQ(g.verdict().state, LocalizationState::Converging) << i;
  }
  o.out.estimate.recovery_share = 0.1;  // still drawing recovery particles: not good
  g.on_output(o.update(0.0, 1.0, 0.9));
  EXPECT_EQ(g.verdict().state, LocalizationState::Converging);
  o.out.estimate.recovery_share = 0.0;
  for (int i = 0; i < 7; ++i) g.on_output(o.update(0.0, 1.0, 0.9));
  EXPECT_EQ(g.verdict().state, LocalizationState::Converging);
  g.on_output(o.update(0.0, 1.0, 0.9));
  EXPECT_EQ(g.verdict().state, LocalizationState::Ok);
}

// --- The Navigator's response ---------------------------------------------------------------

constexpr double kDt = 0.025;

struct NavFixture {
  ServerParams params;
  Navigator nav{params, NavigatorConfig{}};
  TelemetryFrame frame;
  double t{100.0};
  std::uint64_t seq{1};
  Pose2 odom{0.0, 0.0, 0.0};
  Twist2 velocity{};

  Twist2 step(const LocalizationVerdict& v) {
    t += kDt;
    nav.set_localization(v, t);
    const auto scan = testing::open_field_scan(t, seq++);
    const Twist2 c = nav.step(t, testing::base_at(odom, t, velocity), &scan, &frame);
    velocity = c;  // an ideal base, for these few steps
    odom = compose(odom, Pose2{c.v * kDt, 0.0, c.omega * kDt});
    return c;
  }
  void goal(const Pose2& g) {
    NavCommand c;
    c.op = NavOp::Goal;
    c.pose = g;
    nav.handle(c, t);
  }
  void send(NavOp op) {
    NavCommand c;
    c.op = op;
    nav.handle(c, t);
  }
  bool answer_straight() {
    PlanRequest r;
    if (!nav.take_plan_request(&r)) return false;
    PlanOutcome o;
    o.id = r.id;
    o.status = PlanOutcomeStatus::Ok;
    o.count = 2;
    o.waypoints[0] = r.start;
    o.waypoints[1] = r.goal;
    nav.on_plan_outcome(o, t);
    return true;
  }
  std::string events() {
    std::string all;
    NavEvent e;
    while (nav.take_event(&e)) all += std::string(e.message.c_str()) + "\n";
    return all;
  }
};

LocalizationVerdict verdict(LocalizationState state, Pose2 map_to_odom = {}) {
  LocalizationVerdict v;
  v.state = state;
  v.has_estimate = true;
  v.map_to_odom = map_to_odom;
  if (state == LocalizationState::Lost) v.reason.assign("confidence 0.05 below 0.25");
  return v;
}

TEST(NavigatorLocalization, DrivesOnMapToOdomComposedWithOdometry) {
  NavFixture f;
  const Pose2 m2o{2.0, 1.0, 0.5};
  f.step(verdict(LocalizationState::Ok, m2o));
  const Pose2 expected = compose(m2o, f.odom);
  EXPECT_NEAR(f.nav.pose().x, expected.x, 1e-12);
  EXPECT_NEAR(f.nav.pose().y, expected.y, 1e-12);
  EXPECT_NEAR(f.nav.pose().yaw, expected.yaw, 1e-12);
}

TEST(NavigatorLocalization, NeverDrivesBeforeThePoseIsTrusted) {
  NavFixture f;
  f.step(verdict(LocalizationState::Converging));
  f.goal({5.0, 0.0, 0.0});
  f.answer_straight();
  for (int i = 0; i < 40; ++i) {
    const Twist2 c = f.step(verdict(LocalizationState::Converging));
    ASSERT_EQ(c.v, 0.0) << i;
    ASSERT_EQ(c.omega, 0.0) << i;
  }
  EXPECT_EQ(f.nav.state(), NavState::Paused);
  EXPECT_THAT(f.events(), HasSubstr("navigation waits for a trusted pose"));
  // Trusted: re-plans from the localized pose, then drives.
  f.step(verdict(LocalizationState::Ok));
  EXPECT_EQ(f.nav.state(), NavState::Planning);
  EXPECT_TRUE(f.answer_straight());
  double v = 0.0;
  for (int i = 0; i < 40; ++i) v = std::max(v, f.step(verdict(LocalizationState::Ok)).v);
  EXPECT_GT(v, 0.2);
}

TEST(NavigatorLocalization, LostPausesRefusesResumeAndResumesWhenTrustedAgain) {
  NavFixture f;
  f.step(verdict(LocalizationState::Ok));
  f.goal({8.0, 0.0, 0.0});
  f.answer_straight();
  for (int i = 0; i < 40; ++i) f.step(verdict(LocalizationState::Ok));
  ASSERT_EQ(f.nav.state(), NavState::Driving);
  ASSERT_GT(f.velocity.v, 0.2);
  f.events();

  const Twist2 c = f.step(verdict(LocalizationState::Lost));
  EXPECT_EQ(c.v, 0.0);
  EXPECT_EQ(f.nav.state(), NavState::Paused);
  EXPECT_THAT(f.events(), HasSubstr("localization lost: confidence 0.05 below 0.25: navigation "
                                    "paused until it re-converges"));
  f.send(NavOp::Resume);
  EXPECT_EQ(f.nav.state(), NavState::Paused);
  EXPECT_THAT(f.events(), HasSubstr("resume refused: localization lost"));
  for (int i = 0; i < 20; ++i) EXPECT_EQ(f.step(verdict(LocalizationState::Lost)).v, 0.0);

  f.step(verdict(LocalizationState::Ok));
  EXPECT_EQ(f.nav.state(), NavState::Planning);
  EXPECT_THAT(f.events(), HasSubstr("re-planning from the localized pose"));
  EXPECT_TRUE(f.answer_straight());
  f.step(verdict(LocalizationState::Ok));
  EXPECT_EQ(f.nav.state(), NavState::Driving);
}

TEST(NavigatorLocalization, DegradedCapsTheSpeed) {
  NavFixture f;
  f.step(verdict(LocalizationState::Ok));
  f.goal({20.0, 0.0, 0.0});
  f.answer_straight();
  for (int i = 0; i < 80; ++i) f.step(verdict(LocalizationState::Ok));
  ASSERT_GT(f.velocity.v, 0.5);
  LocalizationVerdict slow = verdict(LocalizationState::Ok);
  slow.degraded = true;
  for (int i = 0; i < 40; ++i) {
    EXPECT_LE(std::abs(f.step(slow).v), slow.degraded_speed + 1e-12) << i;
  }
  EXPECT_EQ(f.nav.state(), NavState::Driving);
}

TEST(NavigatorLocalization, EstopStillWorksWhileLost) {
  NavFixture f;
  f.step(verdict(LocalizationState::Lost));
  NavCommand c;
  c.op = NavOp::Estop;
  c.reason.assign("test");
  f.nav.handle(c, f.t);
  f.step(verdict(LocalizationState::Lost));
  EXPECT_TRUE(f.nav.estop_engaged());
  EXPECT_EQ(f.nav.state(), NavState::EStop);
}

// --- Closed loop on the simulated real base -------------------------------------------------

Mission depot_mission(double goal_timeout) {
  Mission m;
  m.initial_pose = Pose2{4.62, 7.73, 0.0};
  m.timeout = 600.0;
  for (const Pose2& g : {Pose2{12.0, 9.5, 0.0}, Pose2{4.0, 12.0, 3.14}, Pose2{3.5, 4.5, 3.14}}) {
    MissionStep s;
    s.goal = g;
    s.timeout = goal_timeout;
    m.steps.push_back(s);
  }
  return m;
}

std::string joined(const std::vector<std::string>& events) {
  std::string all;
  for (const auto& e : events) all += e + "\n";
  return all;
}

// Safety never depends on localization: with map<-odom off by 1 m and 30 degrees (either
// way) the Navigator follows routes planned for a place the robot is not, and the barriers,
// which read the laser in base_link, still keep the true clearance (simulator truth) at z_safe.
TEST(WrongPose, MapToOdomOffByAMetreAndThirtyDegreesViolatesNoClearance) {
  const auto map = maps::OccupancyMap::load(maps::default_map_yaml());
  for (const Pose2 error : {Pose2{1.0, 0.0, 0.5236}, Pose2{-0.7, 0.7, -0.5236}}) {
    OfflineOptions o;
    o.seed = 3;
    o.initial_pose_error = error;
    const MissionReport r = run_offline(depot_mission(60.0), map, o);
    SCOPED_TRACE("error (" + std::to_string(error.x) + ", " + std::to_string(error.y) + ", " +
                 std::to_string(error.yaw) + ")\n" + joined(r.events));
    EXPECT_TRUE(r.collision.empty()) << r.collision;
    ASSERT_FALSE(r.goals.empty());
    double driven = 0.0;
    for (const GoalReport& g : r.goals) {
      EXPECT_EQ(g.violations, 0) << "true min clearance " << g.min_clearance_m;
      EXPECT_GE(g.min_clearance_m, o.params.controller.z_safe - 1e-3);
      EXPECT_GT(g.pose_error_rms_m, 0.5);  // it really drove on a wrong pose
      driven += g.path_length_m;
    }
    EXPECT_GT(driven, 3.0);  // and it really drove
  }
}

// A kidnapped robot: carried back to its start (> 3 m) and turned while driving (odometry does
// not notice). The filter's fit collapses or its estimate jumps: navigation pauses with
// "localization lost" and no clearance is violated meanwhile, on every seed. Whether the
// no-motion updates and recovery particles then find the robot at rest depends on where the
// particles land (some kidnaps stay lost until an operator sends a pose estimate:
// docs/localization.md "What it cannot do"); the count is printed, not asserted (issue #17:
// after the seventh round's merge none of these seeds re-converged at rest).
TEST(Kidnap, InTheSimulatorPausesNavigationAndViolatesNothing) {
  const auto map = maps::OccupancyMap::load(maps::default_map_yaml());
  Mission m;
  m.initial_pose = Pose2{4.62, 7.73, 0.0};
  m.timeout = 300.0;
  MissionStep s;
  s.goal = {12.0, 9.5, 0.0};
  s.timeout = 60.0;
  m.steps.push_back(s);
  int recovered = 0;
  std::string outcomes;
  constexpr int kSeeds = 3;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    OfflineOptions o;
    o.seed = static_cast<std::uint64_t>(seed);
    o.localization = true;
    bool kidnapped = false;
    double kidnap_distance = 0.0;
    o.on_cycle = [&](double t, hardware::sim::SimulatedWorld& w) {
      if (kidnapped || t < 8.0) return;
      const Pose2 from = w.true_pose();
      const Pose2 to{4.62, 7.73, 1.0};  // back to the start, facing elsewhere
      kidnap_distance = std::hypot(from.x - to.x, from.y - to.y);
      w.kidnap(to);
      kidnapped = true;
    };
    const MissionReport r = run_offline(m, map, o);
    const std::string events = joined(r.events);
    SCOPED_TRACE("seed " + std::to_string(seed) + ": " + events);
    ASSERT_TRUE(kidnapped);
    EXPECT_GT(kidnap_distance, 3.0);
    EXPECT_THAT(events, HasSubstr("localization lost"));
    EXPECT_THAT(events, HasSubstr("navigation paused until it re-converges"));
    ASSERT_EQ(r.goals.size(), 1u);
    EXPECT_EQ(r.goals[0].violations, 0);
    EXPECT_TRUE(r.collision.empty());
    // The lost event comes after the kidnap and before the resumption.
    const auto lost = events.find("localization lost");
    const bool resumed =
        events.find("re-planning from the localized pose", lost) != std::string::npos;
    const bool reached = r.goals[0].result == "reached";
    if (resumed && reached) ++recovered;
    outcomes += "seed " + std::to_string(seed) + ": " + (resumed ? "resumed" : "stayed lost") +
                ", " + r.goals[0].result + "; ";
  }
  std::printf("kidnap: %d of %d seeds re-converged at rest and reached the goal (%s)\n", recovered,
              kSeeds, outcomes.c_str());
}

// With localization in the loop the Navigator's pose stays on the truth; on odometry alone the
// realistic base drifts. Same mission, same seed.
TEST(OfflineLocalization, DepotGoalsReachedAndThePoseErrorIsFarBelowOdometrys) {
  const auto map = maps::OccupancyMap::load(maps::default_map_yaml());
  OfflineOptions with;
  with.seed = 7;
  with.localization = true;
  OfflineOptions without = with;
  without.localization = false;
  const MissionReport a = run_offline(depot_mission(120.0), map, with);
  const MissionReport b = run_offline(depot_mission(120.0), map, without);
  SCOPED_TRACE(joined(a.events));
  EXPECT_EQ(a.localization, "on");
  ASSERT_EQ(a.goals.size(), 3u);
  double worst = 0.0, odometry_worst = 0.0;
  for (const GoalReport& g : a.goals) {
    EXPECT_EQ(g.result, "reached") << g.message;
    EXPECT_EQ(g.violations, 0);
    EXPECT_LT(g.pose_error_rms_m, 0.10);
    worst = std::max(worst, g.pose_error_max_m);
  }
  for (const GoalReport& g : b.goals) odometry_worst = std::max(odometry_worst, g.pose_error_max_m);
  EXPECT_LT(worst, 0.3);
  EXPECT_GT(odometry_worst, 2.0 * worst);
}

}  // namespace
}  // namespace safenav::server
