// Simulator benchmarks: the cost of one 25 ms control period of SimulatedWorld::advance on the
// depot map (robot circling in its most open spot, one UTM-30LX scan per period), for the ideal
// simulator and the realistic models (per-beam sweep, delivery latency, delayed and lagged
// base, wheel odometry). Figures only, no timed assertions (docs/hardware.md § Simulator).

#include <benchmark/benchmark.h>

#include <cstddef>
#include <filesystem>

#include "hardware/sim/simulated_world.hpp"
#include "maps/clearance_map.hpp"
#include "maps/occupancy_map.hpp"

namespace {

using safenav::Pose2;
using safenav::Twist2;
using safenav::hardware::sim::SimulatedWorld;
using safenav::hardware::sim::SimulationConfig;

const safenav::maps::OccupancyMap& depot() {
  static const auto map =
      safenav::maps::OccupancyMap::load(std::filesystem::path(SAFENAV_DEFAULT_MAP_YAML));
  return map;
}

Pose2 most_open(const safenav::maps::OccupancyMap& map) {
  const safenav::maps::ClearanceMap c(map);
  const auto& cells = c.cells();
  std::size_t best = 0;
  for (std::size_t i = 1; i < cells.size(); ++i) {
    if (cells[i] > cells[best]) best = i;
  }
  const auto& f = c.frame();
  const auto p =
      f.grid_to_world(static_cast<double>(best % static_cast<std::size_t>(f.width)) + 0.5,
                      static_cast<double>(best / static_cast<std::size_t>(f.width)) + 0.5);
  return {p.x, p.y, 0.0};
}

void run(benchmark::State& state, const SimulationConfig& cfg) {
  const auto& map = depot();
  SimulatedWorld w(map, cfg);
  w.set_pose(most_open(map));
  for (int i = 0; i < 40; ++i) {  // settle into the circle (0.5 m radius)
    w.set_command({0.3, 0.6});
    w.advance(0.025);
  }
  for (auto _ : state) {
    w.set_command({0.3, 0.6});
    w.advance(0.025);
    benchmark::DoNotOptimize(w.latest_scan());
  }
  state.counters["collided"] = w.collision() ? 1 : 0;
}

void BM_SimPeriodIdeal(benchmark::State& state) { run(state, SimulationConfig::ideal()); }
BENCHMARK(BM_SimPeriodIdeal)->Unit(benchmark::kMicrosecond);

void BM_SimPeriodDefault(benchmark::State& state) { run(state, SimulationConfig{}); }
BENCHMARK(BM_SimPeriodDefault)->Unit(benchmark::kMicrosecond);

/// The realistic base and odometry with the ideal laser: what the base models cost alone.
void BM_SimPeriodRealisticBaseIdealLaser(benchmark::State& state) {
  SimulationConfig c;
  c.laser_timing = SimulationConfig::ideal().laser_timing;
  run(state, c);
}
BENCHMARK(BM_SimPeriodRealisticBaseIdealLaser)->Unit(benchmark::kMicrosecond);

/// Realistic defaults but the scan cast in one instant (sweep = false), delivered late.
void BM_SimPeriodInstantScanWithLatency(benchmark::State& state) {
  SimulationConfig c;
  c.laser_timing.sweep = false;
  run(state, c);
}
BENCHMARK(BM_SimPeriodInstantScanWithLatency)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
