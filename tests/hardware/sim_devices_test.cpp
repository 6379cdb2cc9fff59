// SimulatedBase / SimulatedLaser over a SharedWorld, stepped offline and by RealTimeSimulation.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <thread>

#include "hardware/sim/real_time_simulation.hpp"
#include "hardware/sim/simulated_devices.hpp"
#include "sim_test_map.hpp"

namespace safenav::hardware::sim {
namespace {

using ::testing::HasSubstr;

TEST(SimDevices, AdaptersDriveAndObserveOneWorld) {
  const auto map = test::walled_room();
  auto world = std::make_shared<SharedWorld>(map, SimulationConfig::ideal());
  world->with([](SimulatedWorld& w) { w.set_pose({3.0, 5.0, 0.0}); });
  SimulatedBase base(world);
  SimulatedLaser laser(world);
  EXPECT_FALSE(laser.latest_scan());
  EXPECT_EQ(laser.status().link, LinkState::Connecting);
  for (int i = 0; i < 200; ++i) {
    base.command({0.5, 0.0});
    world->advance(0.01);
  }
  const BaseState s = base.state();
  EXPECT_EQ(s.link, LinkState::Ok);
  EXPECT_EQ(s.mode, "simulated");
  EXPECT_NEAR(s.velocity.v, 0.5, 1e-9);
  EXPECT_GT(s.odom_pose.x, 3.5);
  // Without odometry noise the odom pose is the true pose.
  const Pose2 truth = world->with([](const SimulatedWorld& w) { return w.true_pose(); });
  EXPECT_DOUBLE_EQ(s.odom_pose.x, truth.x);
  EXPECT_DOUBLE_EQ(s.odom_pose.y, truth.y);
  ASSERT_TRUE(laser.latest_scan());
  EXPECT_EQ(laser.status().link, LinkState::Ok);
  EXPECT_THAT(laser.status().model, HasSubstr("UTM-30LX"));
  base.stop();
  world->advance(1.0);
  EXPECT_NEAR(base.state().velocity.v, 0.0, 1e-9);
}

TEST(SimDevices, OdometryDriftIsOptionalAndSeeded) {
  const auto map = test::walled_room();
  SimulationConfig cfg = SimulationConfig::ideal();
  cfg.odometry_noise.linear_stddev = 0.05;
  cfg.odometry_noise.angular_stddev = 0.05;
  cfg.seed = 7;
  auto a = std::make_shared<SharedWorld>(map, cfg);
  auto b = std::make_shared<SharedWorld>(map, cfg);
  for (auto& w : {a, b}) {
    w->with([](SimulatedWorld& sw) { sw.set_pose({2.0, 5.0, 0.0}); });
    for (int i = 0; i < 300; ++i) {
      w->with([](SimulatedWorld& sw) { sw.set_command({0.5, 0.3}); });
      w->advance(0.01);
    }
  }
  const BaseState sa = a->base_state(), sb = b->base_state();
  EXPECT_EQ(sa.odom_pose.x, sb.odom_pose.x);
  const Pose2 truth = a->with([](const SimulatedWorld& w) { return w.true_pose(); });
  EXPECT_NE(sa.odom_pose.x, truth.x) << "5 % drift must move odometry off the true pose";
  EXPECT_NEAR(sa.odom_pose.x, truth.x, 0.2);
}

TEST(SimDevices, RealTimeSimulationAdvancesAndStampsOnTheSteadyClock) {
  const auto map = test::walled_room();
  auto world = std::make_shared<SharedWorld>(map, SimulationConfig{});
  world->with([](SimulatedWorld& w) { w.set_pose({3.0, 5.0, 0.0}); });
  SimulatedLaser laser(world);
  RealTimeSimulation sim(world);
  const double before = steady_seconds();
  sim.start();
  EXPECT_TRUE(sim.running());
  // Wait (bounded) for some scans; no timing assertion, only ordering of stamps.
  for (int i = 0; i < 500 && (!laser.latest_scan() || laser.latest_scan()->sequence < 3); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  sim.stop();
  EXPECT_FALSE(sim.running());
  const auto scan = laser.latest_scan();
  ASSERT_TRUE(scan);
  EXPECT_GE(scan->sequence, 3u);
  EXPECT_GE(scan->stamp, before - 1e-3);
  EXPECT_LE(scan->stamp, steady_seconds() + 1e-3);
  const double t = world->with([](const SimulatedWorld& w) { return w.time(); });
  world->advance(0.0);  // stopped: nothing else moves the world
  EXPECT_EQ(t, world->with([](const SimulatedWorld& w) { return w.time(); }));
  EXPECT_THROW(RealTimeSimulation(world, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace safenav::hardware::sim
