// The control thread's side of the localization thread allocates nothing: offer() and
// try_latest() copy fixed-size values (own executable: counting operator new).
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "maps/default_map.hpp"
#include "server/runtime/localization_worker.hpp"
#include "tests/controller/counting_new.hpp"

namespace safenav::server {
namespace {

TEST(LocalizationWorkerNoAlloc, OfferAndTryLatestAllocateNothing) {
  LocalizationWorker worker;
  ASSERT_TRUE(worker.set_map(std::make_shared<const maps::OccupancyMap>(
      maps::OccupancyMap::load(SAFENAV_DEFAULT_MAP_YAML))));
  ASSERT_TRUE(worker.set_pose({5.0, 5.0, 0.0}, {}, 0.5, 0.26));
  std::uint64_t seen = 0;
  LocalizationOutput out;
  // Wait until the worker has built the field and spread the pose (that allocates).
  for (int i = 0; i < 5000 && !out.estimate.valid; ++i) {
    worker.try_latest(&seen, &out);
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ASSERT_TRUE(out.estimate.valid);
  static LocalizationInput in;  // static: the test's stack need not hold 6 kB twice
  in.beams = 1081;
  in.angle_min = -2.356;
  in.angle_increment = 0.00436;
  in.range_max = 30.0;
  in.ranges.fill(3.0f);
  // The counter is the process's: the worker's updates allocate nothing either
  // (tests/localization/test_no_alloc.cpp), so any count here is the hand-off's.
  const std::uint64_t first_seen = seen;
  long during = 0;
  for (int i = 0; i < 200; ++i) {
    in.odom.x = 0.01 * i;
    const long before = safenav::testing::g_allocations.load();
    worker.offer(in);
    worker.try_latest(&seen, &out);
    (void)LocalizationWorker::scan_due(out, in.odom, worker.params());
    during += safenav::testing::g_allocations.load() - before;
    std::this_thread::sleep_for(std::chrono::microseconds(500));
  }
  EXPECT_EQ(during, 0);
  EXPECT_GT(seen, first_seen) << "the worker used some of the inputs";
}

}  // namespace
}  // namespace safenav::server
