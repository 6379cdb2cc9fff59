// The localization thread fed as the control loop would feed it: scans offered without waiting
// when scan_due() says so, the estimate read back without waiting. On the depot, with the
// simulated laser on the true pose and drifting odometry (tests/localization/drive_scenario).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <thread>

#include "maps/default_map.hpp"
#include "maps/laser_simulator.hpp"
#include "server/runtime/localization_worker.hpp"
#include "tests/localization/drive_scenario.hpp"

namespace safenav::server {
namespace {

using localization::test::OdometryErrors;
using localization::test::OdometrySimulator;
using localization::test::plan_tour;

std::shared_ptr<const maps::OccupancyMap> depot() {
  static const auto map = std::make_shared<const maps::OccupancyMap>(
      maps::OccupancyMap::load(SAFENAV_DEFAULT_MAP_YAML));
  return map;
}

/// Waits (this is the test, not the control thread) until the worker has published past *seen.
bool wait_for_output(const LocalizationWorker& w, std::uint64_t* seen, LocalizationOutput* out,
                     std::uint64_t min_inputs = 0) {
  for (int i = 0; i < 2000; ++i) {
    if (w.try_latest(seen, out) && out->inputs_used >= min_inputs) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return false;
}

LocalizationInput scan_at(maps::LaserSimulator& laser, const Pose2& truth, const Pose2& odom) {
  const maps::LaserGeometry& g = laser.geometry();
  LocalizationInput in;
  in.odom = odom;
  in.angle_min = g.angle_min();
  in.angle_increment = g.angle_increment();
  in.range_min = g.range_min;
  in.range_max = g.range_max;
  in.laser_mount = {0.25, 0.0, 0.0};
  in.beams = g.beams();
  laser.scan(compose(truth, in.laser_mount), {},
             std::span<float>(in.ranges.data(), static_cast<std::size_t>(in.beams)));
  return in;
}

TEST(LocalizationWorker, TracksADriveFedWithoutWaiting) {
  LocalizationWorker worker;
  ASSERT_TRUE(worker.set_map(depot()));
  const std::vector<Pose2> tour = plan_tour(*depot(), 30.0, 5);
  ASSERT_GT(tour.size(), 2u);
  maps::LaserSimulator laser(*depot(), maps::LaserGeometry::utm_30lx());
  OdometrySimulator odometry(OdometryErrors{}, 2);

  // The pose given is 0.3 m and 8 deg off.
  Pose2 truth = tour.front();
  ASSERT_TRUE(worker.set_pose(compose(truth, {0.3, 0.0, 0.14}), odometry.odom(), 0.5, 0.26));
  std::uint64_t seen = 0;
  LocalizationOutput out;
  do ASSERT_TRUE(wait_for_output(worker, &seen, &out));  // the map's output, then the pose's
  while (!out.estimate.valid);
  ASSERT_TRUE(out.has_map);
  ASSERT_TRUE(out.needs_scan);

  // Along the tour's straight segments in 5 cm steps, heading along each.
  std::uint64_t offered = 0;
  for (std::size_t i = 1; i < tour.size(); ++i) {
    const double dx = tour[i].x - truth.x, dy = tour[i].y - truth.y;
    const double len = std::hypot(dx, dy);
    const Pose2 from = truth;
    for (double s = 0.05; s <= len; s += 0.05) {
      const Pose2 next{from.x + dx * s / len, from.y + dy * s / len, std::atan2(dy, dx)};
      const Pose2& odom = odometry.advance(truth, next);
      truth = next;
      worker.try_latest(&seen, &out);
      if (!LocalizationWorker::scan_due(out, odom, worker.params())) continue;
      ASSERT_TRUE(worker.offer(scan_at(laser, truth, odom)));
      ++offered;
      // The test waits for the update so that the run is deterministic; a control loop would not.
      ASSERT_TRUE(wait_for_output(worker, &seen, &out, offered));
    }
  }
  ASSERT_GT(offered, 40u);
  const Pose2 estimate = compose(out.estimate.map_to_odom, odometry.odom());
  EXPECT_LT(std::hypot(estimate.x - truth.x, estimate.y - truth.y), 0.15);
  EXPECT_LT(std::abs(wrap_angle(estimate.yaw - truth.yaw)), 0.05);
  EXPECT_GT(out.estimate.confidence, 0.7);
  EXPECT_GT(out.last_update_cpu_s, 0.0);
  EXPECT_EQ(worker.dropped_inputs(), 0u);
}

TEST(LocalizationWorker, InputsOfferedWhileBusyAreDroppedNotQueued) {
  LocalizationWorker worker;
  ASSERT_TRUE(worker.set_map(depot()));
  ASSERT_TRUE(worker.global_localization({}));  // 50,000 particles: the first update is slow
  std::uint64_t seen = 0;
  LocalizationOutput out;
  do ASSERT_TRUE(wait_for_output(worker, &seen, &out));
  while (!out.estimate.valid);
  maps::LaserSimulator laser(*depot(), maps::LaserGeometry::utm_30lx());
  const LocalizationInput in = scan_at(laser, {5.0, 5.0, 0.0}, {});
  int accepted = 0;
  for (int i = 0; i < 20; ++i) accepted += worker.offer(in) ? 1 : 0;
  EXPECT_GE(accepted, 1);
  EXPECT_LT(accepted, 20);
  EXPECT_EQ(worker.dropped_inputs(), static_cast<std::uint64_t>(20 - accepted));
}

TEST(LocalizationWorker, NoScanIsDueWithoutAMapOrAPose) {
  LocalizationWorker worker;
  LocalizationOutput none;
  EXPECT_FALSE(LocalizationWorker::scan_due(none, {}, worker.params()));
  ASSERT_TRUE(worker.set_map(depot()));
  std::uint64_t seen = 0;
  LocalizationOutput out;
  ASSERT_TRUE(wait_for_output(worker, &seen, &out));
  EXPECT_TRUE(out.has_map);
  EXPECT_FALSE(out.estimate.valid);
  EXPECT_FALSE(LocalizationWorker::scan_due(out, {1.0, 0.0, 0.0}, worker.params()));
}

}  // namespace
}  // namespace safenav::server
