// People (docs/controller.md §3.2, §7 assumption 7): the braking bound keeps the stopping
// distance to a person who may walk toward the robot at up to person_speed_bound, whatever the
// tracker estimates, checked against a direct simulation of the plan with a person walking
// straight at the robot; and the closed loop within the people assumption keeps z_safe_person
// whenever the robot moves toward a person.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "controller/controller.hpp"
#include "controller/tools/sim_world.hpp"
#include "controller/unicycle_model.hpp"

using namespace safenav::controller;
using safenav::Pose2;
using safenav::Twist2;

namespace {

/// Smallest gap - z_safe_person while the robot follows `first` for one period, then the
/// backup v = 0 to a stop, and a person (disc of `radius` at x = `ahead`) walks straight at it
/// at `person_speed`.
double worst_gap_of_the_plan(const ControllerParams& p, double v0, double first, double ahead,
                             double radius, double person_speed) {
  UnicycleModel robot(p.limits(), Pose2{}, Twist2{v0, 0.0});
  double person_x = ahead;
  double worst = std::numeric_limits<double>::infinity();
  constexpr double h = 1e-3;
  for (double t = 0.0; t < 5.0; t += h) {
    robot.step({t < p.control_period ? first : 0.0, 0.0}, h);
    if (robot.velocity().v <= 0.0) break;  // stopped: from here the person walks into it
    person_x -= person_speed * h;
    const double gap = std::abs(person_x - robot.pose().x) - p.robot_radius - radius;
    worst = std::min(worst, gap - p.z_safe_person);
  }
  return worst;
}

ControlInput person_ahead(double ahead, double radius, double v0) {
  ControlInput in;
  in.goal = {10.0, 0.0, 0.0};
  in.velocity = {v0, 0.0};
  in.command_delay = 0.0;
  // The tracker has confirmed the person but estimates no approach (it just turned toward us).
  in.obstacles.push({ahead, 0.0, radius, 0.0, 0.0, true});
  return in;
}

}  // namespace

TEST(People, BrakingBoundKeepsTheStoppingDistanceToAWalkerAtTheSpeedBound) {
  ControllerParams p;
  p.velocity_lag = 0.0;  // the plan simulated below has no lag
  p.speed_measurement_error = 0.0;
  int checked = 0;
  for (double ahead : {2.0, 2.5, 3.0, 3.5, 4.0, 5.0}) {
    Controller c(p);
    const ControlOutput out = c.step(person_ahead(ahead, 0.25, 0.6));
    ASSERT_TRUE(out.status == ControlStatus::Ok || out.status == ControlStatus::Infeasible)
        << ahead;
    if (out.status != ControlStatus::Ok) continue;
    ++checked;
    // Commanding the step's own speed, then braking, keeps the margin against a person walking
    // at the bound straight at the robot.
    EXPECT_GE(worst_gap_of_the_plan(p, 0.6, out.command.v, ahead, 0.25, p.person_speed_bound),
              p.safety_margin - 1e-3)
        << "person " << ahead << " m ahead, command " << out.command.v;
  }
  EXPECT_GE(checked, 3);
}

TEST(People, WithoutTheSpeedBoundTheSameWalkerBreaksZSafePerson) {
  // Negative control: the bound of the tracker's estimate alone (0 here) lets the robot keep
  // its speed, and a person walking at 1 m/s comes within z_safe_person before it stops.
  ControllerParams p;
  p.velocity_lag = 0.0;
  p.speed_measurement_error = 0.0;
  p.person_speed_bound = 0.0;
  Controller c(p);
  const double ahead = 2.5;
  const ControlOutput out = c.step(person_ahead(ahead, 0.25, 0.6));
  ASSERT_EQ(out.status, ControlStatus::Ok);
  EXPECT_LT(worst_gap_of_the_plan(p, 0.6, out.command.v, ahead, 0.25, 1.0), 0.0);
}

TEST(People, TheSpeedBoundOnlyAppliesToPeople) {
  // The same point as a static laser return: the bound is the static one.
  ControllerParams p;
  Controller with(p), without(p);
  ControlInput person = person_ahead(2.5, 0.25, 0.6);
  ControlInput point = person;
  point.obstacles.items[0].person = false;
  p.z_safe_person = p.z_safe;  // same clearance, so only the closing speed differs
  with.set_params(p);
  without.set_params(p);
  EXPECT_LT(with.step(person).speed_bound, without.step(point).speed_bound);
}

TEST(MonteCarlo, PeopleWithinTheAssumptionKeepZSafePersonWhileTheRobotMoves) {
  // A subset of `safenav_montecarlo --scenario people --max-person-speed 1.0` (docs §9):
  // people at 0.3-1.0 m/s, loop conditions within the bounds, the robot's own tracker.
  const std::uint64_t seed = 20261223;
  int within = 0;
  for (int e = 0; e < 40; ++e) {
    sim::Episode ep = sim::scenario_episode(sim::Scenario::People, seed + e, 1.0);
    ep.loop = sim::random_conditions(seed + e, 4, 0.05, 0.1, 3);
    const sim::EpisodeResult r = sim::run_episode(ep);
    EXPECT_FALSE(r.violated);
    EXPECT_EQ(r.failed_steps, 0);
    if (!r.person_assumption_held) continue;
    ++within;
    EXPECT_FALSE(r.violated_person_moving)
        << "seed " << seed + e << ": "
        << r.min_clearance_person_moving - std::max(ep.params.z_safe, ep.params.z_safe_person);
  }
  EXPECT_GE(within, 10);  // the check must have something to check
}
