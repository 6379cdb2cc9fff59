// The device emulator's core: one simulated world moved by the RMP emulator (WorldPlant) and
// observed by the laser. A driver on the pty drives the world's robot; its odometry matches
// the world's true displacement and the laser sees the wall come closer by the same amount.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "hardware/rmp/world_plant.hpp"
#include "maps/occupancy_map.hpp"
#include "rmp_link_fixture.hpp"

namespace safenav::hardware::rmp {
namespace {

using test::eventually;
using test::faults_text;

/// A 10 m x 6 m room with 0.1 m walls (0.05 m cells), origin at the lower-left corner.
maps::OccupancyMap room() {
  const int w = 200, h = 120;
  std::vector<maps::CellState> cells(static_cast<std::size_t>(w * h), maps::CellState::Free);
  for (int r = 0; r < h; ++r) {
    for (int c = 0; c < w; ++c) {
      if (c < 2 || c >= w - 2 || r < 2 || r >= h - 2) {
        cells[static_cast<std::size_t>(r * w + c)] = maps::CellState::Occupied;
      }
    }
  }
  return maps::OccupancyMap::from_cells(std::move(cells), w, h, 0.05);
}

float front_range(sim::SharedWorld& world) {
  LaserScan scan;
  world.with([&](sim::SimulatedWorld& w) { w.scan_now(scan); });
  const auto beam = static_cast<std::size_t>(std::lround(-scan.angle_min / scan.angle_increment));
  return scan.ranges.at(beam);
}

TEST(RmpDeviceEmulator, OneWorldMovesUnderTheDriverAndTheLaserSeesIt) {
  const maps::OccupancyMap map = room();
  RmpModelParams model;  // the realistic base: delay, lag, wheel odometry errors
  sim::SimulationConfig cfg = world_config_for_plant(model);
  cfg.laser_noise = {};
  auto world = std::make_shared<sim::SharedWorld>(map, cfg);
  const Pose2 start{2.0, 3.0, 0.0};
  world->with([&](sim::SimulatedWorld& w) { w.set_pose(start); });
  const float range_before = front_range(*world);

  RmpEmulatorConfig ec;
  ec.pty_link = test::unique_link("world");
  ec.model = model;
  RmpEmulator emulator(ec, std::make_unique<WorldPlant>(world));
  RmpDriver driver(std::make_unique<SerialTransport>(ec.pty_link));
  ASSERT_TRUE(eventually([&] { return driver.state().link == LinkState::Ok; }))
      << faults_text(driver.state());

  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(1500);
  while (std::chrono::steady_clock::now() < end) {
    driver.command({0.6, 0.0});
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_TRUE(eventually([&] {
    driver.stop();
    return world->with([](const sim::SimulatedWorld& w) { return w.true_velocity().v == 0.0; }) &&
           driver.state().velocity.v == 0.0;
  }));
  std::this_thread::sleep_for(std::chrono::milliseconds(100));

  const Pose2 truth = world->with([](const sim::SimulatedWorld& w) { return w.true_pose(); });
  const Pose2 odom = driver.state().odom_pose;
  const double moved = truth.x - start.x;
  EXPECT_GT(moved, 0.4);
  EXPECT_FALSE(world->with([](const sim::SimulatedWorld& w) { return w.collision().has_value(); }));
  // odom starts at the driver's first reading; the world started at `start` with yaw 0. The
  // base reads its travel through tyres 1.75 % small (the realistic default), end to end.
  const double scale =
      1.0 + 0.5 * (model.odometry.left_wheel_scale_error + model.odometry.right_wheel_scale_error);
  EXPECT_NEAR(odom.x, moved * scale, 0.005);
  EXPECT_GT(std::abs(odom.x - moved), 0.005) << "the odometry error must show";
  EXPECT_NEAR(odom.y, truth.y - start.y, 0.005);
  // The scan sweeps over the world's recent poses (scan skew), so right after the stop it can
  // still hold poses from the deceleration; once the world has run a sweep at rest it must
  // agree. A persistent disagreement still fails here.
  float range_after = 0.0f;
  EXPECT_TRUE(eventually([&] {
    range_after = front_range(*world);
    return std::abs(range_after - (range_before - moved)) <= 0.03;
  })) << "front range "
      << range_after << " m, expected " << range_before - moved << " m";
  EXPECT_EQ(emulator.snapshot().pose.x, truth.x);  // the emulator reports the world's pose
}

TEST(RmpDeviceEmulator, HardwareLimitsAreTheRmp200Envelope) {
  RmpModelParams p;
  p.linear_acceleration = 1.5;
  const auto l = rmp200_hardware_limits(p);
  EXPECT_DOUBLE_EQ(l.max_forward_speed, 3.54);
  EXPECT_DOUBLE_EQ(l.max_reverse_speed, 3.54);
  EXPECT_DOUBLE_EQ(l.max_yaw_rate, 1024 / (7.8 * 180 / std::numbers::pi));
  EXPECT_DOUBLE_EQ(l.max_linear_acceleration, 1.5);
  EXPECT_THAT([] { WorldPlant plant(nullptr); }, ::testing::ThrowsMessage<std::invalid_argument>(
                                                     ::testing::HasSubstr("world is null")));
}

}  // namespace
}  // namespace safenav::hardware::rmp
