// The control loop's cycle never touches the heap: idle, planning, driving and arriving. The
// real ControlLoop runs on its thread with the simulated devices, the planner worker, the
// localization thread (laser localization in the loop) and a goal;
// operator new counts per thread, and the loop's wake-up hook (called once per cycle, on the
// control thread) records how many allocations that thread made since the previous cycle.

#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <new>
#include <string>
#include <thread>

#include "maps/default_map.hpp"
#include "server/nav/control_loop.hpp"
#include "server/runtime/devices.hpp"
#include "server/runtime/localization_worker.hpp"

namespace {
thread_local long t_allocations = 0;
}  // namespace

void* operator new(std::size_t size) {
  ++t_allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace safenav::server {
namespace {

struct CycleRecord {
  long allocations{0};
  NavState state{NavState::Idle};
};

TEST(ControlLoopNoAlloc, EveryCycleFromIdleToGoalReachedIsAllocationFree) {
  const auto map = std::make_shared<const maps::OccupancyMap>(
      maps::OccupancyMap::load(maps::default_map_yaml()));
  RuntimeConfig config;  // simulated base and laser
  const Pose2 start = most_open_pose(*map);
  auto devices = open_devices(config, *map, start);
  ServerParams params;
  params.controller.control_period = 0.025;
  ParamStore store(params);
  NavigatorConfig nav_config;
  nav_config.laser_mount = devices->laser_mount;
  Navigator navigator(params, nav_config);
  PlannerWorker planner(map, params, 1);
  ControlLoop loop(navigator, *devices->base, *devices->laser, planner, store, 0.025);
  // Localization in the loop, as the Runtime runs it: scans offered, estimates read and judged,
  // the Navigator steered by the verdict, every cycle (its own thread may allocate).
  LocalizationWorker localization(localization::LocalizationParams{}, 1);
  localization.set_map(map);
  localization.set_pose(start, devices->base->state().odom_pose, 0.5, 0.26);
  loop.set_localization(&localization, devices->laser_mount);

  // Written only by the control thread (in the wake hook), read after stop() joined it.
  static std::array<CycleRecord, 4096> records;
  static std::size_t count = 0;
  static long last = 0;
  count = 0;
  loop.set_wake([&loop] {
    const long now = t_allocations;
    if (count < records.size()) records[count++] = {now - last, loop.nav_state()};
    last = now;
  });
  planner.start();
  loop.start();
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(90);
  while (!planner.roadmap_ready() && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_TRUE(planner.roadmap_ready());
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // idle cycles with scans
  NavCommand goal;
  goal.op = NavOp::Goal;
  goal.pose = {start.x + 1.0, start.y, 0.0};
  ASSERT_TRUE(loop.submit(goal));
  bool drove = false;
  while (std::chrono::steady_clock::now() < deadline) {
    const NavState s = loop.nav_state();
    drove = drove || s == NavState::Driving;
    if (s == NavState::Failed || (drove && s != NavState::Driving && s != NavState::Planning))
      break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(100));  // a few cycles after arriving
  loop.stop();
  planner.stop();

  std::string events;
  for (NavEvent e; loop.take_event(&e);) events += std::string(e.message.c_str()) + "; ";
  std::string states;
  for (std::size_t i = 0; i < count; ++i) {
    if (i == 0 || records[i].state != records[i - 1].state)
      states += std::to_string(i) + ":" + to_string(records[i].state) + " ";
  }
  ASSERT_TRUE(drove) << "the robot never drove; events: " << events << "states: " << states;
  EXPECT_EQ(loop.nav_state(), NavState::Reached);
  ASSERT_GT(count, 20u);
  int driving = 0;
  // Cycle 0 includes the thread's start-up; from then on not one allocation.
  for (std::size_t i = 1; i < count; ++i) {
    driving += records[i].state == NavState::Driving ? 1 : 0;
    EXPECT_EQ(records[i].allocations, 0)
        << "cycle " << i << " (state " << to_string(records[i].state) << ") allocated";
  }
  EXPECT_GT(driving, 10);
}

}  // namespace
}  // namespace safenav::server
