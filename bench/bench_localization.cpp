// Localization benchmarks.
//   build/release/bench/bench_localization --benchmark_filter='Update|GlobalFirst|Field'
//     one update of the filter on the depot map: a 1081-beam UTM-30LX scan subsampled to 60
//     beams, motion + sensor + resampling when due; /2000 = 2000 particles fixed (min = max),
//     /0 = KLD-adaptive (the defaults, 500..2000), GlobalFirstUpdate = the first update after a
//     global spread (50000 particles). CPU time per update; the median over repetitions with
//     --benchmark_repetitions=N --benchmark_report_aggregates_only=true.
//   build/release/bench/bench_localization --benchmark_filter=Accuracy [--maps_dir=DIR]
//     a 120 m PRM tour at 0.8 m/s on every map under DIR (default tests/data/maps: one folder per
//     map with its YAML) and on maps/default/depot.yaml, with the default odometry errors
//     (tests/localization/drive_scenario.hpp), the localizer started at the true pose: RMS and
//     max position [cm] and heading [deg] errors of the localized pose and of pure odometry,
//     the CPU per second of driving [ms/s] and the median update [ms]. Time column: wall time
//     of the whole run (read the counters).
//   build/release/bench/bench_localization --benchmark_filter=GlobalLocalization [--maps_dir=DIR]
//     10 trials per map (seeds 1..10, a 40 s tour each) from the uniform spread: success_pct =
//     share within 15 cm / 5 deg for good within 20 s of driving; median_s; first_update_ms =
//     CPU of the first update (50,000 particles).

#include <benchmark/benchmark.h>

#include <time.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "localization/monte_carlo_localizer.hpp"
#include "maps/default_map.hpp"
#include "maps/laser_simulator.hpp"
#include "tests/localization/drive_scenario.hpp"

namespace safenav::localization {
namespace {

const maps::OccupancyMap& depot() {
  static const maps::OccupancyMap map = maps::OccupancyMap::load(SAFENAV_DEFAULT_MAP_YAML);
  return map;
}

/// Update points of a drive: odometry, truth and the scan there, every 0.25 m of a depot tour.
struct Recorded {
  std::vector<Pose2> odom;
  std::vector<Pose2> truth;
  std::vector<std::vector<float>> scans;
};

const Recorded& recorded() {
  static const Recorded rec = [] {
    Recorded r;
    const std::vector<Pose2> tour = test::plan_tour(depot(), 100.0, 3);
    maps::LaserSimulator laser(depot(), maps::LaserGeometry::utm_30lx());
    test::OdometrySimulator odo(test::OdometryErrors{}, 1);
    // Straight segments between the tour's waypoints, 0.25 m steps, heading along each.
    Pose2 prev = tour.front();
    for (std::size_t i = 1; i < tour.size(); ++i) {
      const double dx = tour[i].x - prev.x, dy = tour[i].y - prev.y;
      const double len = std::hypot(dx, dy);
      const double yaw = std::atan2(dy, dx);
      for (double s = 0.25; s <= len; s += 0.25) {
        const Pose2 next{prev.x + dx * s / len, prev.y + dy * s / len, yaw};
        const Pose2 last = r.truth.empty() ? tour.front() : r.truth.back();
        r.odom.push_back(odo.advance(last, next));
        r.truth.push_back(next);
        std::vector<float> ranges(static_cast<std::size_t>(laser.geometry().beams()));
        laser.scan(compose(next, {0.25, 0.0, 0.0}), {}, ranges);
        r.scans.push_back(std::move(ranges));
      }
      prev = {prev.x + dx, prev.y + dy, yaw};
    }
    return r;
  }();
  return rec;
}

void BM_Update(benchmark::State& state) {
  const Recorded& rec = recorded();
  LocalizationParams p;
  if (state.range(0) > 0) p.min_particles = p.max_particles = static_cast<int>(state.range(0));
  const auto field = std::make_shared<const LikelihoodField>(depot());
  MonteCarloLocalizer mcl(field, p, 1);
  const maps::LaserGeometry g = maps::LaserGeometry::utm_30lx();
  auto view = [&](std::size_t i) {
    return controller::ScanView{rec.scans[i], g.angle_min(), g.angle_increment(),
                                g.range_min,  g.range_max,   Pose2{0.25, 0.0, 0.0}};
  };
  std::size_t i = 0;
  auto restart = [&] {
    mcl.set_pose(rec.truth[0], rec.odom[0]);
    mcl.update(rec.odom[0], view(0));
    i = 1;
  };
  restart();
  double particles = 0.0;
  for (auto _ : state) {
    if (i == rec.odom.size()) {
      state.PauseTiming();
      restart();
      state.ResumeTiming();
    }
    benchmark::DoNotOptimize(mcl.update(rec.odom[i], view(i)));
    particles += mcl.estimate().particles;
    ++i;
  }
  state.counters["particles"] = particles / static_cast<double>(state.iterations());
  state.counters["beams"] = mcl.estimate().beams;
}
BENCHMARK(BM_Update)->Arg(2000)->Arg(0)->Unit(benchmark::kMicrosecond)->MeasureProcessCPUTime();

void BM_GlobalFirstUpdate(benchmark::State& state) {
  const Recorded& rec = recorded();
  const auto field = std::make_shared<const LikelihoodField>(depot());
  MonteCarloLocalizer mcl(field, {}, 1);
  const maps::LaserGeometry g = maps::LaserGeometry::utm_30lx();
  const controller::ScanView view{rec.scans[0], g.angle_min(), g.angle_increment(),
                                  g.range_min,  g.range_max,   Pose2{0.25, 0.0, 0.0}};
  for (auto _ : state) {
    state.PauseTiming();
    mcl.global_localization(rec.odom[0]);
    state.ResumeTiming();
    benchmark::DoNotOptimize(mcl.update(rec.odom[0], view));
  }
  state.counters["particles_after"] = mcl.estimate().particles;
}
BENCHMARK(BM_GlobalFirstUpdate)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();

void BM_LikelihoodFieldBuild(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(LikelihoodField(depot()));
}
BENCHMARK(BM_LikelihoodFieldBuild)->Unit(benchmark::kMillisecond);

void accuracy(benchmark::State& state, std::filesystem::path yaml) {
  const maps::OccupancyMap map = maps::OccupancyMap::load(yaml);
  test::DriveConfig cfg;
  cfg.legs = {test::plan_tour(map, 120.0, 3)};
  if (cfg.legs[0].size() < 2) {
    state.SkipWithError("no tour on this map");
    return;
  }
  std::vector<test::DriveRecord> recs;
  for (auto _ : state) recs = test::drive(map, cfg);
  const test::ErrorStats e = test::errors_of(recs, false);
  const test::ErrorStats o = test::errors_of(recs, true);
  std::vector<double> update_ms;
  double cpu = 0.0;
  for (const test::DriveRecord& r : recs)
    if (r.updated) {
      update_ms.push_back(1e3 * r.update_seconds);
      cpu += r.update_seconds;
    }
  std::nth_element(update_ms.begin(), update_ms.begin() + update_ms.size() / 2, update_ms.end());
  constexpr double kDeg = 180.0 / 3.14159265358979323846;
  state.counters["rms_cm"] = 100 * e.rms_position;
  state.counters["max_cm"] = 100 * e.max_position;
  state.counters["rms_deg"] = kDeg * e.rms_yaw;
  state.counters["max_deg"] = kDeg * e.max_yaw;
  state.counters["odo_rms_cm"] = 100 * o.rms_position;
  state.counters["odo_max_cm"] = 100 * o.max_position;
  state.counters["odo_rms_deg"] = kDeg * o.rms_yaw;
  state.counters["odo_max_deg"] = kDeg * o.max_yaw;
  state.counters["driven_s"] = recs.back().t;
  state.counters["cpu_ms_per_s"] = 1e3 * cpu / recs.back().t;
  state.counters["update_ms_median"] = update_ms.empty() ? 0.0 : update_ms[update_ms.size() / 2];
}

/// Global localization: `trials` drives of a 40 s tour from the uniform spread; a trial
/// succeeds if the pose is within 15 cm / 5 deg for good within 20 s of driving.
void global(benchmark::State& state, std::filesystem::path yaml) {
  const maps::OccupancyMap map = maps::OccupancyMap::load(yaml);
  constexpr int kTrials = 10;
  int ok = 0;
  std::vector<double> times;
  double first_update_ms = 0.0;
  for (auto _ : state) {
    for (int trial = 1; trial <= kTrials; ++trial) {
      test::DriveConfig cfg;
      cfg.seed = static_cast<std::uint64_t>(trial);
      cfg.start = test::DriveConfig::Start::Global;
      cfg.time_limit = 40.0;
      cfg.legs = {test::plan_tour(map, 40.0, 1000 + trial)};
      if (cfg.legs[0].size() < 2) continue;
      const std::vector<test::DriveRecord> recs = test::drive(map, cfg);
      const double t = test::settle_time(recs, 0.15, 5.0 * 3.14159265358979323846 / 180.0);
      times.push_back(t);
      ok += t <= 20.0 ? 1 : 0;
      for (const test::DriveRecord& r : recs)
        if (r.updated) {
          first_update_ms += 1e3 * r.update_seconds / kTrials;
          break;
        }
    }
  }
  std::sort(times.begin(), times.end());
  state.counters["trials"] = static_cast<double>(times.size());
  state.counters["success_pct"] = times.empty() ? 0.0 : 100.0 * ok / times.size();
  state.counters["median_s"] = times.empty() ? 0.0 : times[times.size() / 2];
  state.counters["first_update_ms"] = first_update_ms;
}

/// Registers one accuracy run per map YAML in `dir` (one level of folders) plus the depot.
void register_accuracy(const std::filesystem::path& dir) {
  std::vector<std::pair<std::string, std::filesystem::path>> maps{
      {"default_depot", SAFENAV_DEFAULT_MAP_YAML}};
  std::error_code ec;
  if (std::filesystem::is_directory(dir, ec)) {
    std::vector<std::filesystem::path> folders;
    for (const auto& entry : std::filesystem::directory_iterator(dir))
      if (entry.is_directory()) folders.push_back(entry.path());
    std::sort(folders.begin(), folders.end());
    for (const auto& folder : folders)
      for (const auto& f : std::filesystem::directory_iterator(folder))
        if (f.path().extension() == ".yaml")
          maps.emplace_back(folder.filename().string(), f.path());
  } else {
    std::fprintf(stderr, "bench_localization: no map folder %s; accuracy on the depot only\n",
                 dir.c_str());
  }
  for (const auto& [name, yaml] : maps)
    benchmark::RegisterBenchmark(("BM_Accuracy/" + name).c_str(), accuracy, yaml)
        ->Iterations(1)
        ->Unit(benchmark::kSecond);
  for (const auto& [name, yaml] : maps)
    benchmark::RegisterBenchmark(("BM_GlobalLocalization/" + name).c_str(), global, yaml)
        ->Iterations(1)
        ->Unit(benchmark::kSecond);
}

}  // namespace
}  // namespace safenav::localization

int main(int argc, char** argv) {
  std::filesystem::path maps_dir = std::filesystem::path(SAFENAV_SOURCE_DIR) / "tests/data/maps";
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    if (std::strncmp(argv[i], "--maps_dir=", 11) == 0)
      maps_dir = argv[i] + 11;
    else
      args.push_back(argv[i]);
  }
  int n = static_cast<int>(args.size());
  safenav::localization::register_accuracy(maps_dir);
  benchmark::Initialize(&n, args.data());
  if (benchmark::ReportUnrecognizedArguments(n, args.data())) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
