// set_pose(), global_localization() and update() never touch the heap: every buffer is sized
// at construction (a counting operator new, as in tests/controller).
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "localization/monte_carlo_localizer.hpp"
#include "maps/laser_simulator.hpp"
#include "tests/controller/counting_new.hpp"

namespace safenav::localization {
namespace {

using safenav::testing::g_allocations;

maps::OccupancyMap room_with_pillars() {
  const int w = 200, h = 140;  // 10 m x 7 m
  std::vector<maps::CellState> cells(static_cast<std::size_t>(w * h), maps::CellState::Free);
  auto set = [&](int x, int y) {
    cells[static_cast<std::size_t>(y * w + x)] = maps::CellState::Occupied;
  };
  for (int x = 0; x < w; ++x) set(x, 0), set(x, h - 1);
  for (int y = 0; y < h; ++y) set(0, y), set(w - 1, y);
  for (int y = 30; y < 40; ++y)
    for (int x = 50; x < 58; ++x) set(x, y);
  for (int y = 90; y < 96; ++y)
    for (int x = 120; x < 150; ++x) set(x, y);
  return maps::OccupancyMap::from_cells(std::move(cells), w, h, 0.05);
}

TEST(LocalizerNoAlloc, UpdatesResamplingAndRecoveryAllocateNothing) {
  const maps::OccupancyMap map = room_with_pillars();
  LocalizationParams p;
  p.global_particles = 5000;
  const auto field = std::make_shared<const LikelihoodField>(map);
  MonteCarloLocalizer mcl(field, p, 3);
  maps::LaserSimulator laser(map, maps::LaserGeometry::utm_30lx());
  const maps::LaserGeometry& g = laser.geometry();
  std::vector<float> ranges(static_cast<std::size_t>(g.beams()));
  const Pose2 mount{0.25, 0.0, 0.0};

  Pose2 truth{3.0, 2.0, 0.3};
  Pose2 odom{};
  const long before = g_allocations.load();
  mcl.set_pose(truth, odom);
  int updates = 0;
  auto step = [&](double ds, double dyaw) {
    truth = compose(truth, {ds, 0.0, dyaw});
    odom = compose(odom, {ds, 0.0, dyaw});
    laser.scan(compose(truth, mount), {}, ranges);
    const controller::ScanView view{ranges,      g.angle_min(), g.angle_increment(),
                                    g.range_min, g.range_max,   mount};
    updates += mcl.update(odom, view) ? 1 : 0;
  };
  for (int i = 0; i < 30; ++i) step(0.1, 0.02);
  // Kidnapped: the scans no longer fit, recovery particles are drawn.
  truth = {7.0, 5.0, -2.0};
  double most_random = 0.0;
  for (int i = 0; i < 30; ++i) {
    step(0.1, 0.05);
    most_random = std::max(most_random, mcl.estimate().recovery_share);
  }
  mcl.global_localization(odom);
  for (int i = 0; i < 10; ++i) step(0.1, 0.0);
  const long allocations = g_allocations.load() - before;
  EXPECT_EQ(allocations, 0);
  EXPECT_GE(updates, 20);  // every 0.25 m or 0.2 rad of the 7 m driven
  EXPECT_GT(most_random, 0.0) << "the recovery path must have run";
  EXPECT_LE(mcl.estimate().particles, p.max_particles) << "the global spread was resampled";
}

}  // namespace
}  // namespace safenav::localization
