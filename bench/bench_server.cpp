// Server micro and macro benchmarks: command parsing, state serialisation (the lws thread's
// per-frame cost), and an offline mission (simulated seconds per wall second).

#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "maps/default_map.hpp"
#include "server/mission/mission.hpp"
#include "server/protocol/command.hpp"
#include "server/protocol/telemetry.hpp"
#include "server/runtime/devices.hpp"

namespace safenav::server {
namespace {

void BM_ParseGoal(benchmark::State& state) {
  const std::string text = R"({"op":"goal","id":17,"pose":{"x":1.25,"y":-3.5,"yaw":0.7}})";
  for (auto _ : state) benchmark::DoNotOptimize(parse_command(text));
}
BENCHMARK(BM_ParseGoal);

void BM_SerialiseState(benchmark::State& state) {
  auto frame = std::make_unique<TelemetryFrame>();
  frame->scan_seq = 1;
  frame->beam_count = 1081;
  for (int i = 0; i < frame->beam_count; ++i) frame->ranges[i] = 2.0f + 0.001f * i;
  frame->obstacle_count = 32;
  frame->route_count = 20;
  const bool with_scan = state.range(0) != 0;
  std::size_t bytes = 0;
  for (auto _ : state) {
    const std::string s = state_message(*frame, with_scan).dump();
    bytes = s.size();
    benchmark::DoNotOptimize(s.data());
  }
  state.counters["bytes"] = static_cast<double>(bytes);
}
BENCHMARK(BM_SerialiseState)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

// Offline missions on the bundled map, the whole run_offline (clearance field, roadmap,
// simulation) per iteration. Counters: `speedup` = simulated time / wall time, `speedup_cpu` =
// simulated time / the run's thread CPU time (what the coordinator compares on a loaded
// machine), `sim_s` simulated seconds per run, `all_reached` 1 if every run reached every goal.
// Arg 0: three short goals from the most open point (tests/server/missions/depot_tour.yaml
// without its wait); Arg 1: the five Fig. 3 waypoints across the map (missions/depot_long.yaml).
void BM_OfflineMission(benchmark::State& state) {
  const auto map = maps::OccupancyMap::load(maps::default_map_yaml());
  const Pose2 s = most_open_pose(map);
  Mission mission;
  const std::vector<Pose2> goals =
      state.range(0) == 0
          ? std::vector<Pose2>{{s.x + 2.0, s.y, 1.0}, {s.x + 2.0, s.y + 1.5, 3.0}, {s.x, s.y, 0.0}}
          : std::vector<Pose2>{{12.0, 9.5, 0.0},
                               {24.0, 9.6, 0.0},
                               {28.4, 4.0, -1.57},
                               {4.0, 12.0, 3.14},
                               {3.5, 4.5, 3.14}};
  for (const Pose2& g : goals) {
    MissionStep step;
    step.goal = g;
    step.timeout = 200;
    mission.steps.push_back(step);
  }
  mission.timeout = 900;
  double sim = 0.0;
  double wall = 0.0;
  double cpu = 0.0;
  bool ok = true;
  for (auto _ : state) {
    const MissionReport r = run_offline(mission, map, OfflineOptions{});
    sim += r.sim_time_s;
    wall += r.wall_time_s;
    cpu += r.cpu_time_s;
    ok = ok && r.ok;
  }
  state.counters["speedup"] = sim / wall;
  state.counters["speedup_cpu"] = sim / cpu;
  state.counters["sim_s"] = sim / static_cast<double>(state.iterations());
  state.counters["all_reached"] = ok ? 1 : 0;
}
BENCHMARK(BM_OfflineMission)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
}  // namespace safenav::server

BENCHMARK_MAIN();
