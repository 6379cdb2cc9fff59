// The control loop's cycle never touches the heap: idle, planning, driving, arriving and
// driving by hand (teleop through the safety filter, then its expiry). The
// real ControlLoop runs on its thread with the simulated devices, the planner worker, the
// localization thread (laser localization in the loop) and a goal;
// operator new counts per thread, and the loop's wake-up hook (called once per cycle, on the
// control thread) records how many allocations that thread made since the previous cycle.
// The recorder's feed (FrameRing) is on, as in a recorded run.

#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <new>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "maps/default_map.hpp"
#include "maps/zone_mask.hpp"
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

/// A speed zone of `mps` over the whole of `map` (a raw-mode mask, Nav2 type 2).
std::shared_ptr<const maps::ZoneSet> speed_zone_everywhere(const maps::OccupancyMap& map,
                                                           double mps) {
  std::string pgm =
      "P5\n" + std::to_string(map.width()) + " " + std::to_string(map.height()) + "\n255\n";
  pgm.append(static_cast<std::size_t>(map.width()) * map.height(),
             static_cast<char>(std::lround(mps * 100.0)));
  const std::string yaml =
      "image: m.pgm\nmode: raw\nresolution: " + std::to_string(map.resolution()) + "\norigin: [" +
      std::to_string(map.origin().x) + ", " + std::to_string(map.origin().y) +
      ", 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";
  const std::span<const std::uint8_t> bytes(reinterpret_cast<const std::uint8_t*>(pgm.data()),
                                            pgm.size());
  std::vector<maps::ZoneMask> masks;
  masks.push_back(maps::ZoneMask::parse(
      yaml, bytes, {maps::ZoneFilterType::SpeedAbsolute, 0.0, 0.01}, "speed.yaml"));
  return std::make_shared<const maps::ZoneSet>(std::move(masks));
}

/// Idle -> planning -> driving -> reached with the control thread counting its allocations;
/// `zones` (may be null) are in use from the start.
void expect_allocation_free(std::shared_ptr<const maps::ZoneSet> zones);

TEST(ControlLoopNoAlloc, EveryCycleFromIdleToGoalReachedIsAllocationFree) {
  expect_allocation_free(nullptr);
}

// Zones: the speed limit looked up every driving cycle (and its event) allocate nothing either.
TEST(ControlLoopNoAlloc, WithASpeedZoneEveryCycleIsAllocationFree) {
  const auto map = maps::OccupancyMap::load(maps::default_map_yaml());
  expect_allocation_free(speed_zone_everywhere(map, 0.4));
}

void expect_allocation_free(std::shared_ptr<const maps::ZoneSet> zones) {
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
  if (zones) planner.set_initial_zones(zones);
  ControlLoop loop(navigator, *devices->base, *devices->laser, planner, store, 0.025);
  // Recording on (issue #18): every cycle also copies its frame into the recorder's ring,
  // drained here by a stand-in consumer thread (the Recorder's, in the server).
  FrameRing ring(64);
  loop.set_frame_ring(&ring);
  ring.enable();
  std::atomic<bool> consuming{true};
  std::thread consumer([&] {
    auto frame = std::make_unique<TelemetryFrame>();
    while (consuming.load()) {
      while (ring.pop(frame.get())) {
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  });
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
  // Then driving by hand: teleop at 10 Hz for 1.5 s (the safety filter every cycle), then the
  // command expires.
  const bool reached = loop.nav_state() == NavState::Reached;
  for (int i = 0; i < 15; ++i) {
    NavCommand teleop;
    teleop.op = NavOp::Teleop;
    teleop.twist = {0.3, 0.2};
    loop.submit(teleop);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(700));  // expired: stopped
  loop.stop();
  planner.stop();
  consuming.store(false);
  consumer.join();

  std::string events;
  for (NavEvent e; loop.take_event(&e);) events += std::string(e.message.c_str()) + "; ";
  std::string states;
  for (std::size_t i = 0; i < count; ++i) {
    if (i == 0 || records[i].state != records[i - 1].state)
      states += std::to_string(i) + ":" + to_string(records[i].state) + " ";
  }
  ASSERT_TRUE(drove) << "the robot never drove; events: " << events << "states: " << states;
  EXPECT_TRUE(reached);
  EXPECT_NE(loop.nav_state(), NavState::Teleop) << "teleop expired";
  ASSERT_GT(count, 20u);
  int driving = 0;
  int teleop = 0;
  // Cycle 0 includes the thread's start-up; from then on not one allocation.
  for (std::size_t i = 1; i < count; ++i) {
    driving += records[i].state == NavState::Driving ? 1 : 0;
    teleop += records[i].state == NavState::Teleop ? 1 : 0;
    EXPECT_EQ(records[i].allocations, 0)
        << "cycle " << i << " (state " << to_string(records[i].state) << ") allocated";
  }
  EXPECT_GT(driving, 10);
  if (zones) {
    EXPECT_NE(events.find("speed zone: limit 0.40 m/s"), std::string::npos) << events;
  }
  // Every cycle offered its frame to the ring (taken or, if the consumer lagged, dropped).
  EXPECT_EQ(ring.pushed() + ring.dropped(), loop.stats().cycles);
  EXPECT_GT(ring.pushed(), 20u);
  EXPECT_GT(teleop, 10);
}

}  // namespace
}  // namespace safenav::server
