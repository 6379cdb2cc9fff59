// Issue #18 item 2: a live recording has one frame per control cycle. The real ControlLoop
// runs with the simulated devices and hands every frame to the recorder through the FrameRing
// (no network thread involved); the file read back has exactly one /controller message per
// cycle, with consecutive frame seq numbers, and nothing dropped. Also: record_start /
// record_stop's rules (RecordingControl) and the sub-folder check.

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <thread>

#include <unistd.h>

#include "maps/default_map.hpp"
#include "server/nav/control_loop.hpp"
#include "server/recording/mcap_reader.hpp"
#include "server/runtime/devices.hpp"
#include "server/runtime/recording_control.hpp"

namespace safenav::server {
namespace {

namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("safenav_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  return dir;
}

TEST(RecordingFrames, EveryControlCycleIsOneRecordedFrame) {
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
  FrameRing ring(16);  // small on purpose: the recorder must keep up, not the ring absorb
  loop.set_frame_ring(&ring);

  const fs::path dir = fresh_dir("frames");
  RecordingControl control(dir, ring);
  const Reply started = control.start("", map, 0);
  ASSERT_TRUE(started.ok) << started.message;
  const std::string file = started.result["path"].get<std::string>();
  EXPECT_EQ(fs::path(file).parent_path(), dir);
  EXPECT_TRUE(control.status()["active"].get<bool>());

  planner.start();
  loop.start();
  // About 80 cycles; the count, not the duration, is what is checked.
  std::this_thread::sleep_for(std::chrono::seconds(2));
  loop.stop();
  planner.stop();
  const std::uint64_t cycles = loop.stats().cycles;
  const Reply stopped = control.stop();
  ASSERT_TRUE(stopped.ok) << stopped.message;
  EXPECT_FALSE(control.status()["active"].get<bool>());

  ASSERT_GT(cycles, 10u);
  EXPECT_EQ(ring.pushed() + ring.dropped(), cycles);
  EXPECT_EQ(stopped.result["frames"].get<std::uint64_t>(), ring.pushed());
  EXPECT_EQ(stopped.result["dropped"].get<std::uint64_t>(), 0u);

  recording::McapReader reader(file);
  recording::McapMessage m;
  std::uint16_t controller = 0, map_channel = 0;
  std::uint64_t frames = 0, maps_seen = 0, last_seq = 0;
  bool consecutive = true;
  while (reader.next(&m)) {
    if (controller == 0 || map_channel == 0) {
      for (const auto& [id, ch] : reader.channels()) {
        if (ch.topic == "/controller") controller = id;
        if (ch.topic == "/map") map_channel = id;
      }
    }
    if (m.channel_id == map_channel) ++maps_seen;
    if (m.channel_id != controller) continue;
    const auto seq = nlohmann::json::parse(m.data)["seq"].get<std::uint64_t>();
    if (frames > 0 && seq != last_seq + 1) consecutive = false;
    last_seq = seq;
    ++frames;
  }
  EXPECT_TRUE(reader.reached_data_end()) << reader.error();
  EXPECT_EQ(frames, cycles) << "one /controller message per control cycle";
  EXPECT_TRUE(consecutive) << "frame seq numbers must follow one another (none skipped)";
  EXPECT_EQ(last_seq, cycles);
  EXPECT_EQ(maps_seen, 1u) << "the map is written once, at the start";
  fs::remove_all(dir);
}

TEST(RecordingControlRules, OneRecordingAtATimeAndStopNeedsOne) {
  FrameRing ring(4);
  const fs::path dir = fresh_dir("rules");
  RecordingControl control(dir, ring);
  EXPECT_FALSE(control.stop().ok);
  const Reply a = control.start("run-1", nullptr, 0);
  ASSERT_TRUE(a.ok) << a.message;
  EXPECT_EQ(fs::path(a.result["path"].get<std::string>()).parent_path(), dir / "run-1");
  EXPECT_TRUE(ring.enabled());
  const Reply b = control.start("", nullptr, 0);
  EXPECT_FALSE(b.ok);
  EXPECT_EQ(b.code, protocol::ErrorCode::Busy);
  EXPECT_NE(b.message.find("already recording"), std::string::npos) << b.message;
  const Reply s = control.stop();
  ASSERT_TRUE(s.ok);
  EXPECT_FALSE(ring.enabled());
  EXPECT_EQ(s.result["file"], a.result["file"]);
  EXPECT_TRUE(fs::exists(a.result["path"].get<std::string>()));
  EXPECT_GT(s.result["bytes"].get<std::uint64_t>(), 0u);
  // The status keeps the last file for the UI.
  EXPECT_EQ(control.status()["file"], a.result["file"]);
  fs::remove_all(dir);
}

TEST(RecordingControlRules, ARemoteDirCannotLeaveTheRecordingFolder) {
  EXPECT_EQ(check_recording_subdir(""), "");
  EXPECT_EQ(check_recording_subdir("run-1"), "");
  EXPECT_EQ(check_recording_subdir("2026/12/21"), "");
  for (const char* bad : {"..", "../etc", "a/../../b", "/tmp", "a//b", "a/", ".", "a b", "a/b/c/d",
                          "x\\y", "~root"}) {
    EXPECT_NE(check_recording_subdir(bad), "") << bad;
  }
  EXPECT_NE(check_recording_subdir(std::string(101, 'a')), "");
  FrameRing ring(4);
  const fs::path dir = fresh_dir("escape");
  RecordingControl control(dir, ring);
  const Reply r = control.start("../outside", nullptr, 0);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.code, protocol::ErrorCode::InvalidField);
  EXPECT_FALSE(fs::exists(dir.parent_path() / "outside"));
  EXPECT_FALSE(ring.enabled());
}

TEST(FrameRingTest, KeepsOrderDropsWhenFullAndCounts) {
  FrameRing ring(3);
  TelemetryFrame f;
  for (std::uint64_t i = 1; i <= 5; ++i) {
    f.seq = i;
    ring.try_push(f);
  }
  EXPECT_EQ(ring.pushed(), 3u);
  EXPECT_EQ(ring.dropped(), 2u);
  TelemetryFrame out;
  for (std::uint64_t i = 1; i <= 3; ++i) {
    ASSERT_TRUE(ring.pop(&out));
    EXPECT_EQ(out.seq, i);
  }
  EXPECT_FALSE(ring.pop(&out));
  ring.enable();  // a new consumer starts from an empty ring with fresh counters
  EXPECT_EQ(ring.pushed(), 0u);
  EXPECT_EQ(ring.dropped(), 0u);
}

}  // namespace
}  // namespace safenav::server
