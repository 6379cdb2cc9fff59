// Writes an MCAP recording of synthetic frames through the real Recorder, for the tests that
// read it back with the independent reader @mcap/core (mcap_read.test.mjs).
//
//   mcap_fixture OUT.mcap --frames N [--compression none|zstd]
//       N frames as fast as possible, then a clean close; prints the expected counts as JSON.
//   mcap_fixture OUT.mcap --live [--rate HZ]
//       frames at HZ in real time until killed; prints "pushed N" after every frame, so a test
//       can kill -9 it and know how much was handed to the recorder.

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <string>
#include <thread>

#include "maps/occupancy_map.hpp"
#include "server/recording/foxglove_encode.hpp"
#include "server/recording/recorder.hpp"

using namespace safenav;

namespace {

server::TelemetryFrame make_frame(std::uint64_t i) {
  server::TelemetryFrame f;
  f.seq = i + 1;
  f.t = 0.025 * static_cast<double>(i);
  f.pose = {1.0 + 0.01 * i, 2.0, 0.1};
  f.velocity = {0.4, 0.05};
  f.command = {0.45, 0.04};
  f.nav = server::NavState::Driving;
  f.mode_z2 = i % 2 == 1;
  f.qp_solve_us = 1.5;
  f.V1 = 3.0;
  f.V2 = 0.2;
  f.min_clearance = i % 5 == 0 ? INFINITY : 0.8;
  f.z_safe = 0.3;
  f.robot_radius = 0.35;
  f.obstacle_count = 3;
  for (int k = 0; k < 3; ++k) f.obstacles[k] = {3.0 + k, 1.0, 0.1, k == 0 ? 0.5 : 0.0, 0.0};
  // Two people: one walking (its arrow), one standing (no arrow).
  f.track_count = 2;
  f.tracks[0] = {7, 4.0 + 0.02 * i, 1.5, 0.8, 0.1};
  f.tracks[1] = {9, 6.0, -0.5, 0.0, 0.0};
  f.scan_seq = i + 1;
  f.scan_angle_min = -2.35;
  f.scan_angle_increment = 0.00436;
  f.scan_range_max = 30.0;
  f.laser_pose = {f.pose.x + 0.2, f.pose.y, f.pose.yaw};
  f.beam_count = 1081;
  for (int k = 0; k < f.beam_count; ++k) f.ranges[k] = k % 100 == 0 ? INFINITY : 5.0f;
  f.has_goal = true;
  f.goal = {8.0, 2.0, 0.0};
  f.route_count = 4;
  for (int k = 0; k < 4; ++k) f.route[k] = {1.0 + 2.0 * k, 2.0, 0.0};
  return f;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: mcap_fixture OUT.mcap --frames N | --live [--rate HZ]\n";
    return 2;
  }
  recording::RecorderConfig cfg;
  cfg.file = argv[1];
  long frames = 0;
  bool live = false;
  double rate = 40.0;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--frames" && i + 1 < argc) frames = std::stol(argv[++i]);
    if (a == "--live") live = true;
    if (a == "--rate" && i + 1 < argc) rate = std::stod(argv[++i]);
    if (a == "--compression" && i + 1 < argc) {
      cfg.compression = std::strcmp(argv[++i], "none") == 0 ? recording::Compression::None
                                                            : recording::Compression::Zstd;
    }
  }
  // Big enough for a burst of --frames without drops; the live mode pushes at the frame rate.
  cfg.queue_capacity = static_cast<std::size_t>(std::max(512L, 2 * frames + 64));
  const std::uint64_t epoch = 1'700'000'000'000'000'000ull;
  std::vector<maps::CellState> cells(40 * 30, maps::CellState::Free);
  for (int c = 0; c < 40; ++c) cells[static_cast<std::size_t>(c)] = maps::CellState::Occupied;
  auto map = std::make_shared<const maps::OccupancyMap>(
      maps::OccupancyMap::from_cells(cells, 40, 30, 0.05, Pose2{-1.0, -0.5, 0.0}));

  recording::Recorder rec(cfg);
  rec.record_map(map, epoch);
  if (!live) {
    long events = 0, commands = 0, params = 0;
    for (long i = 0; i < frames; ++i) {
      const auto f = make_frame(static_cast<std::uint64_t>(i));
      const std::uint64_t ns = recording::frame_time_ns(epoch, f.t);
      rec.record_frame(f, ns);
      if (i % 10 == 0) {
        rec.record_message(recording::Topic::Events,
                           recording::log_message("info", "frame " + std::to_string(i), ns), ns);
        ++events;
      }
      if (i % 25 == 0) {
        rec.record_message(recording::Topic::Commands,
                           recording::command_message("s1", "operator", "goal", true, "",
                                                      {{"op", "goal"}, {"x", 8.0}}, ns),
                           ns);
        ++commands;
      }
      if (i % 50 == 0) {
        rec.record_message(recording::Topic::Params,
                           recording::params_message({{"z_safe", 0.3}}, ns), ns);
        ++params;
      }
    }
    rec.stop();
    const auto st = rec.stats();
    std::cout << nlohmann::json{{"frames", frames},      {"events", events},
                                {"commands", commands},  {"params", params},
                                {"dropped", st.dropped}, {"messages", st.messages},
                                {"chunks", st.chunks}}
                     .dump()
              << std::endl;
    return st.dropped == 0 && st.write_errors == 0 ? 0 : 1;
  }
  const auto period = std::chrono::duration<double>(1.0 / rate);
  auto next = std::chrono::steady_clock::now();
  for (std::uint64_t i = 0;; ++i) {
    const auto f = make_frame(i);
    rec.record_frame(f, recording::frame_time_ns(epoch, f.t));
    std::printf("pushed %llu\n", static_cast<unsigned long long>(i + 1));
    std::fflush(stdout);
    next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
    std::this_thread::sleep_until(next);
  }
}
