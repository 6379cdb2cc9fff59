// Maps benchmarks: map load + clearance field (largest test map, synthetic 4000 x 4000),
// roadmap build (5000 milestones) and query latency (median / p99), one 1081-beam scan.
//   build/bench/bench_maps --benchmark_min_time=1
// Roadmap rows: --benchmark_filter='Roadmap' (algorithm:0/1/2 = PRM / PRM* / LazyPRM; the
// LazyPRM query row is its cold case, the ...Warm row the same pairs after 1000 other queries;
// the ...Interleaved rows compare PRM, PRM* and LazyPRM build by build and query by query, at the
// same moment; their Time column is the whole run, read the counters).
// The synthetic map: 200 m x 200 m at 0.05 m, 20 m halls with 0.1 m walls, a 2 m door in
// every wall and 1500 random shelves (a quarter drawn unknown); deterministic.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <filesystem>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "bench/arrival/building_maps.hpp"
#include "maps/clearance_map.hpp"
#include "maps/default_map.hpp"
#include "maps/laser_simulator.hpp"
#include "maps/occupancy_map.hpp"
#include "maps/roadmap_planner.hpp"

namespace safenav::maps {
namespace {

constexpr int kSide = 4000;
constexpr double kRes = 0.05;

std::vector<std::uint8_t> synthetic_pixels() {
  std::vector<std::uint8_t> px(static_cast<std::size_t>(kSide) * kSide, 254);
  auto set = [&](int c, int r, std::uint8_t v) {
    if (c >= 0 && r >= 0 && c < kSide && r < kSide) px[static_cast<std::size_t>(r) * kSide + c] = v;
  };
  const int room = 400, wall = 2, door = 40;
  for (int r = 0; r < kSide; ++r) {
    for (int c = 0; c < kSide; ++c) {
      const bool on_wall_x = c % room < wall, on_wall_y = r % room < wall;
      const bool door_x = std::abs(r % room - room / 2) < door / 2;
      const bool door_y = std::abs(c % room - room / 2) < door / 2;
      if ((on_wall_x && !door_x) || (on_wall_y && !door_y)) set(c, r, 0);
    }
  }
  std::mt19937 rng(4000);
  std::uniform_int_distribution<int> pos(0, kSide - 1), len(10, 60);
  for (int k = 0; k < 1500; ++k) {  // shelves, some unknown (grey) like SLAM maps draw them
    const int c0 = pos(rng), r0 = pos(rng), w = len(rng) / 5, h = len(rng);
    const std::uint8_t v = k % 4 == 0 ? 205 : 0;
    for (int r = r0; r < r0 + h; ++r) {
      for (int c = c0; c < c0 + w; ++c) set(c, r, v);
    }
  }
  return px;
}

std::vector<std::uint8_t> synthetic_pgm() {
  const std::string header = "P5\n4000 4000\n255\n";
  std::vector<std::uint8_t> out(header.begin(), header.end());
  const auto px = synthetic_pixels();
  out.insert(out.end(), px.begin(), px.end());
  return out;
}

const std::string kYaml =
    "image: synthetic.pgm\nresolution: 0.05\norigin: [-100.0, -100.0, 0.0]\nnegate: 0\n"
    "occupied_thresh: 0.65\nfree_thresh: 0.196\n";

const OccupancyMap& synthetic_map() {
  static const OccupancyMap map = OccupancyMap::parse(kYaml, synthetic_pgm(), "synthetic.yaml");
  return map;
}

std::shared_ptr<const ClearanceMap> synthetic_clearance() {
  static const auto c = std::make_shared<const ClearanceMap>(synthetic_map());
  return c;
}

PlannerConfig segway_config(PlannerAlgorithm algorithm) {
  PlannerConfig c;  // defaults: Segway radius 0.35 m, z_safe 0.15 m, margin 0.05 m
  c.algorithm = algorithm;
  c.milestones = 5000;
  return c;
}

/// A map of the repository's test set (tests/data/maps/SOURCES.md).
std::filesystem::path test_map(const char* relative) {
  return std::filesystem::path(SAFENAV_SOURCE_DIR) / "tests/data/maps" / relative;
}

/// The largest real map of the test set: 1006 x 1674 px (1.7 MB PGM).
const std::filesystem::path kLargestTestMap = test_map("nav2_warehouse/warehouse.yaml");

void BM_LoadLargestTestMap(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(OccupancyMap::load(kLargestTestMap));
}
BENCHMARK(BM_LoadLargestTestMap)->Unit(benchmark::kMillisecond);

void BM_LoadAndClearanceLargestTestMap(benchmark::State& state) {
  for (auto _ : state) {
    const OccupancyMap map = OccupancyMap::load(kLargestTestMap);
    benchmark::DoNotOptimize(ClearanceMap(map));
  }
}
BENCHMARK(BM_LoadAndClearanceLargestTestMap)->Unit(benchmark::kMillisecond);

void BM_ParseSynthetic4000(benchmark::State& state) {
  const auto pgm = synthetic_pgm();
  for (auto _ : state) benchmark::DoNotOptimize(OccupancyMap::parse(kYaml, pgm, "synthetic.yaml"));
}
BENCHMARK(BM_ParseSynthetic4000)->Unit(benchmark::kMillisecond);

void BM_ClearanceSynthetic4000(benchmark::State& state) {
  const OccupancyMap& map = synthetic_map();
  for (auto _ : state) benchmark::DoNotOptimize(ClearanceMap(map));
}
BENCHMARK(BM_ClearanceSynthetic4000)->Unit(benchmark::kMillisecond);

/// CPU time of the calling thread [us] (immune to preemption by other processes).
double thread_cpu_us() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e6 + static_cast<double>(ts.tv_nsec) * 1e-3;
}

void BM_RoadmapBuildSynthetic4000(benchmark::State& state) {
  const auto algorithm = static_cast<PlannerAlgorithm>(state.range(0));
  const auto clearance = synthetic_clearance();
  BuildReport report;
  for (auto _ : state) {
    const RoadmapPlanner planner(clearance, segway_config(algorithm));
    report = planner.build_report();
  }
  state.counters["milestones"] = static_cast<double>(report.milestones);
  state.counters["edges"] = static_cast<double>(report.edges);
  state.counters["repair_edges"] = static_cast<double>(report.repair_edges);
  state.counters["split_regions"] = static_cast<double>(report.split_regions);
  state.counters["checked_at_build"] = static_cast<double>(report.build_checked_edges);
  state.counters["sampled_invalid_at_build"] = static_cast<double>(report.build_sampled_invalid);
  state.counters["unchecked_edges"] = static_cast<double>(report.unchecked_edges);
}
BENCHMARK(BM_RoadmapBuildSynthetic4000)
    ->Arg(static_cast<int>(PlannerAlgorithm::PRM))
    ->Arg(static_cast<int>(PlannerAlgorithm::PRMstar))
    ->Arg(static_cast<int>(PlannerAlgorithm::LazyPRM))
    ->ArgName("algorithm")
    ->Unit(benchmark::kMillisecond);

/// Builds PRM, PRM* and LazyPRM in turn, 7 rounds: CPU min and median [ms] of each, compared at
/// the same moment (robust to a load that drifts between benchmark rows).
void BM_RoadmapBuildInterleaved(benchmark::State& state) {
  const auto clearance = synthetic_clearance();
  const PlannerAlgorithm algorithms[3] = {PlannerAlgorithm::PRM, PlannerAlgorithm::PRMstar,
                                          PlannerAlgorithm::LazyPRM};
  std::vector<double> cpu_ms[3];
  for (auto _ : state) {
    for (int round = 0; round < 7; ++round) {
      for (int i = 0; i < 3; ++i) {
        const double c0 = thread_cpu_us();
        const RoadmapPlanner planner(clearance, segway_config(algorithms[i]));
        cpu_ms[i].push_back(1e-3 * (thread_cpu_us() - c0));
        benchmark::DoNotOptimize(planner.build_report().edges);
      }
    }
  }
  const char* names[3] = {"prm", "prmstar", "lazy"};
  for (int i = 0; i < 3; ++i) {
    std::sort(cpu_ms[i].begin(), cpu_ms[i].end());
    state.counters[std::string(names[i]) + "_cpu_min_ms"] = cpu_ms[i].front();
    state.counters[std::string(names[i]) + "_cpu_median_ms"] = cpu_ms[i][cpu_ms[i].size() / 2];
  }
}
BENCHMARK(BM_RoadmapBuildInterleaved)->Iterations(1)->Unit(benchmark::kMillisecond);

/// 1000 seeded random pairs of valid points.
std::vector<std::pair<Pose2, Pose2>> random_pairs(const RoadmapPlanner& planner,
                                                  const GridFrame& frame, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> gx(0, frame.width), gy(0, frame.height);
  std::vector<std::pair<Pose2, Pose2>> pairs;
  while (pairs.size() < 1000) {
    const Point2 a = frame.grid_to_world(gx(rng), gy(rng)),
                 b = frame.grid_to_world(gx(rng), gy(rng));
    if (planner.is_valid(a.x, a.y) && planner.is_valid(b.x, b.y)) {
      pairs.push_back({{a.x, a.y, 0.0}, {b.x, b.y, 0.0}});
    }
  }
  return pairs;
}

/// Query latency over 1000 seeded random valid pairs: median and p99 as counters [us].
void query_latency(benchmark::State& state, const RoadmapPlanner& planner, const GridFrame& frame) {
  const auto pairs = random_pairs(planner, frame, 7);
  std::vector<double> us, cpu_us;
  std::size_t k = 0, fallbacks = 0, exact = 0, unreachable = 0;
  for (auto _ : state) {
    const auto& [s, g] = pairs[k++ % pairs.size()];
    const double c0 = thread_cpu_us();
    const auto t0 = std::chrono::steady_clock::now();
    const PlanResult r = planner.plan(s, g);
    us.push_back(
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
    cpu_us.push_back(thread_cpu_us() - c0);
    fallbacks += r.used_grid_fallback;
    exact += r.status == PlanStatus::Exact;
    unreachable += r.status == PlanStatus::Unreachable;
  }
  std::sort(us.begin(), us.end());
  std::sort(cpu_us.begin(), cpu_us.end());
  const std::size_t p99 = std::min(us.size() - 1, us.size() * 99 / 100);
  state.counters["median_us"] = us[us.size() / 2];
  state.counters["p99_us"] = us[p99];
  state.counters["max_us"] = us.back();
  state.counters["cpu_median_us"] = cpu_us[cpu_us.size() / 2];
  state.counters["cpu_p99_us"] = cpu_us[p99];
  state.counters["exact_pct"] = 100.0 * static_cast<double>(exact) / static_cast<double>(us.size());
  state.counters["unreachable_pct"] =
      100.0 * static_cast<double>(unreachable) / static_cast<double>(us.size());
  state.counters["grid_fallback_pct"] =
      100.0 * static_cast<double>(fallbacks) / static_cast<double>(us.size());
}

void BM_RoadmapQuerySynthetic4000(benchmark::State& state) {
  const auto algorithm = static_cast<PlannerAlgorithm>(state.range(0));
  const RoadmapPlanner planner(synthetic_clearance(), segway_config(algorithm));
  query_latency(state, planner, synthetic_clearance()->frame());
}
BENCHMARK(BM_RoadmapQuerySynthetic4000)
    ->Arg(static_cast<int>(PlannerAlgorithm::PRM))
    ->Arg(static_cast<int>(PlannerAlgorithm::PRMstar))
    ->Arg(static_cast<int>(PlannerAlgorithm::LazyPRM))
    ->ArgName("algorithm")
    ->Iterations(1000)
    ->Unit(benchmark::kMicrosecond);

/// LazyPRM after 1000 other random queries (seed 8, untimed) have checked the edges they used:
/// the same 1000 timed pairs as BM_RoadmapQuerySynthetic4000, whose LazyPRM row is the cold case.
void BM_RoadmapQuerySynthetic4000Warm(benchmark::State& state) {
  const auto algorithm = static_cast<PlannerAlgorithm>(state.range(0));
  const RoadmapPlanner planner(synthetic_clearance(), segway_config(algorithm));
  for (const auto& [s, g] : random_pairs(planner, synthetic_clearance()->frame(), 8)) {
    benchmark::DoNotOptimize(planner.plan(s, g));
  }
  query_latency(state, planner, synthetic_clearance()->frame());
}
BENCHMARK(BM_RoadmapQuerySynthetic4000Warm)
    ->Arg(static_cast<int>(PlannerAlgorithm::LazyPRM))
    ->ArgName("algorithm")
    ->Iterations(1000)
    ->Unit(benchmark::kMicrosecond);

/// PRM, PRM* and a fresh LazyPRM answer each of the 1000 pairs in turn, then LazyPRM answers them
/// all again: their CPU medians / p99 [us] are compared at the same moment, robust to a load that
/// drifts between benchmark rows. lazy_cold = LazyPRM's first pass, lazy_warm = its second.
void BM_RoadmapQueryInterleaved(benchmark::State& state) {
  const auto clearance = synthetic_clearance();
  const RoadmapPlanner prm(clearance, segway_config(PlannerAlgorithm::PRM));
  const RoadmapPlanner star(clearance, segway_config(PlannerAlgorithm::PRMstar));
  const RoadmapPlanner lazy(clearance, segway_config(PlannerAlgorithm::LazyPRM));
  const auto pairs = random_pairs(lazy, clearance->frame(), 7);
  std::vector<double> cpu[4];  // PRM, PRM*, LazyPRM cold, LazyPRM warm
  std::size_t exact = 0;
  auto time_one = [&](const RoadmapPlanner& planner, const std::pair<Pose2, Pose2>& q, int slot) {
    const double c0 = thread_cpu_us();
    exact += planner.plan(q.first, q.second).status == PlanStatus::Exact;
    cpu[slot].push_back(thread_cpu_us() - c0);
  };
  for (auto _ : state) {
    for (const auto& q : pairs) {
      time_one(prm, q, 0);
      time_one(star, q, 1);
      time_one(lazy, q, 2);
    }
    for (const auto& q : pairs) time_one(lazy, q, 3);
  }
  const char* names[4] = {"prm", "prmstar", "lazy_cold", "lazy_warm"};
  for (int i = 0; i < 4; ++i) {
    std::sort(cpu[i].begin(), cpu[i].end());
    state.counters[std::string(names[i]) + "_cpu_median_us"] = cpu[i][cpu[i].size() / 2];
    state.counters[std::string(names[i]) + "_cpu_p99_us"] = cpu[i][cpu[i].size() * 99 / 100];
  }
  state.counters["exact_pct"] = 100.0 * static_cast<double>(exact) / (4.0 * pairs.size());
}
BENCHMARK(BM_RoadmapQueryInterleaved)->Iterations(1)->Unit(benchmark::kMillisecond);

void BM_RoadmapQueryDepot(benchmark::State& state) {
  const OccupancyMap map = OccupancyMap::load(default_map_yaml());  // the depot
  const RoadmapPlanner planner(map, segway_config(PlannerAlgorithm::PRM));
  query_latency(state, planner, map.frame());
}
BENCHMARK(BM_RoadmapQueryDepot)->Iterations(1000)->Unit(benchmark::kMicrosecond);

/// Scans from 256 seeded random poses with >= 0.3 m clearance, cycled: every scan starts cold.
/// Noise as the simulator's default (1 cm Gaussian), or off to time the ray casting alone.
void scan_benchmark(benchmark::State& state, const OccupancyMap& map,
                    LaserNoise noise = {0.01, 0.0}) {
  LaserSimulator laser(map, LaserGeometry::utm_30lx(), noise, 1);
  const ClearanceMap clearance(map);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> gx(0, map.width()), gy(0, map.height()), yaw(-3.14, 3.14);
  std::vector<Pose2> poses;
  while (poses.size() < 256) {
    const Point2 p = map.frame().grid_to_world(gx(rng), gy(rng));
    if (clearance.clearance(p.x, p.y) > 0.3) poses.push_back({p.x, p.y, yaw(rng)});
  }
  std::vector<float> ranges(static_cast<std::size_t>(laser.geometry().beams()));
  std::size_t k = 0;
  for (auto _ : state) {
    laser.scan(poses[k++ % poses.size()], {}, ranges);
    benchmark::DoNotOptimize(ranges.data());
  }
  state.counters["beams"] = static_cast<double>(ranges.size());
}

void BM_Scan1081Synthetic4000(benchmark::State& state) { scan_benchmark(state, synthetic_map()); }
BENCHMARK(BM_Scan1081Synthetic4000)->Unit(benchmark::kMicrosecond);

void BM_Scan1081Synthetic4000NoNoise(benchmark::State& state) {
  scan_benchmark(state, synthetic_map(), {0.0, 0.0});
}
BENCHMARK(BM_Scan1081Synthetic4000NoNoise)->Unit(benchmark::kMicrosecond);

/// The robot's case: consecutive scans from a pose moving 2.5 cm and turning 0.01 rad per scan
/// (1 m/s at 40 Hz) along a 20 m straight hall, so the field around the robot stays in cache.
void BM_Scan1081Synthetic4000Driving(benchmark::State& state) {
  const OccupancyMap& map = synthetic_map();
  LaserSimulator laser(map, LaserGeometry::utm_30lx(), {0.01, 0.0}, 1);
  std::vector<float> ranges(static_cast<std::size_t>(laser.geometry().beams()));
  std::size_t k = 0;
  for (auto _ : state) {
    const double s = 0.025 * static_cast<double>(k % 720);  // 18 m, then back to the start
    laser.scan({-98.0 + s, -90.0, 0.01 * static_cast<double>(k % 720)}, {}, ranges);
    ++k;
    benchmark::DoNotOptimize(ranges.data());
  }
  state.counters["beams"] = static_cast<double>(ranges.size());
}
BENCHMARK(BM_Scan1081Synthetic4000Driving)->Unit(benchmark::kMicrosecond);

void BM_Scan1081Willow(benchmark::State& state) {
  scan_benchmark(state,
                 OccupancyMap::load(test_map("willow_garage_2010/willow-2010-02-18-0.10.yaml")));
}
BENCHMARK(BM_Scan1081Willow)->Unit(benchmark::kMicrosecond);

/// Issue #15: the server's route settings (robot 0.4 + z_safe 0.3 + margin 0.07 = 0.77 m, routes
/// smoothed up to 1.22 m, 3000 milestones as the density cap gives on a 200 m floor) on a
/// generated floor of 20 m rooms with 1.5-2.0 m doors, shelves and an unknown band
/// (bench/arrival/building_maps.hpp, seed 101: a reporting seed).
PlannerConfig server_route_config() {
  PlannerConfig c;
  c.robot_radius = 0.40;
  c.z_safe = 0.30;
  c.margin = 0.07;
  c.milestones = 3000;
  c.preferred_clearance = 1.22;
  c.query_time_limit = 60.0;
  return c;
}

std::shared_ptr<const ClearanceMap> floor_clearance(int side) {
  static std::map<int, std::shared_ptr<const ClearanceMap>> cache;
  auto& c = cache[side];
  if (!c) c = std::make_shared<const ClearanceMap>(arrival::floor_map(101, side).map);
  return c;
}

/// Roadmap ready (free space, OMPL build, repair, compaction) on the generated 200 m floor.
void BM_RoadmapReadyFloor(benchmark::State& state) {
  const auto clearance = floor_clearance(static_cast<int>(state.range(0)));
  BuildReport report;
  for (auto _ : state) {
    const RoadmapPlanner planner(clearance, server_route_config());
    report = planner.build_report();
  }
  state.counters["milestones"] = static_cast<double>(report.milestones);
  state.counters["split_regions"] = static_cast<double>(report.split_regions);
}
BENCHMARK(BM_RoadmapReadyFloor)
    ->Arg(4000)
    ->Arg(10000)
    ->ArgName("side")
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

/// Route queries (smoothing included) over 1000 random valid pairs of the generated floor:
/// median / p99 / max, the share answered, and how many needed the complete grid search.
void BM_RouteFloor(benchmark::State& state) {
  const auto clearance = floor_clearance(static_cast<int>(state.range(0)));
  const RoadmapPlanner planner(clearance, server_route_config());
  query_latency(state, planner, clearance->frame());
}
BENCHMARK(BM_RouteFloor)
    ->Arg(4000)
    ->ArgName("side")
    ->Iterations(1000)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_RouteFloor)
    ->Arg(10000)
    ->ArgName("side")
    ->Iterations(100)
    ->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace safenav::maps

BENCHMARK_MAIN();
