// One full controller step as the control loop runs it: a 1081-beam scan is reduced to N
// obstacle rows (N = number of sectors), then Controller::step builds and solves the QP.
// BM_ObstacleTracker: the moving-obstacle tracker alone on the same room with four walkers;
// BM_ControllerStepTracked: rows -> tracker -> Controller::step, as the navigator runs it.
//   build/bench/bench_controller --benchmark_repetitions=5 --benchmark_report_aggregates_only=true

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "controller/controller.hpp"
#include "controller/delay_estimator.hpp"
#include "controller/obstacle_tracker.hpp"
#include "controller/obstacles.hpp"

using namespace safenav::controller;

namespace {

/// A cluttered room: returns everywhere between 1.4 and 3.0 m, so every sector has a point and
/// the nearest ones ahead constrain the speed.
std::vector<float> room_scan() {
  std::vector<float> ranges(1081);
  for (std::size_t i = 0; i < ranges.size(); ++i) {
    const double t = static_cast<double>(i);
    ranges[i] = static_cast<float>(2.2 + 0.8 * std::sin(0.013 * t) * std::cos(0.031 * t));
  }
  return ranges;
}

constexpr double kAngleMin = -2.35619449;     // [rad] UTM-30LX
constexpr double kIncrement = 0.00436332313;  // [rad]

/// The room with four person-sized discs (radius 0.25 m) in front of it, each shifted by
/// `walked` [m] sideways: consecutive frames are people walking at walked / 25 ms.
std::vector<float> room_with_people(double walked) {
  std::vector<float> ranges = room_scan();
  const double centres[4][2] = {{1.2, -0.8}, {1.0, 0.6}, {0.6, -1.1}, {-0.2, 1.3}};
  for (const auto& c : centres) {
    const double cx = c[0] + walked, cy = c[1] - walked;
    for (std::size_t i = 0; i < ranges.size(); ++i) {
      const double a = kAngleMin + kIncrement * static_cast<double>(i);
      const double b = cx * std::cos(a) + cy * std::sin(a);
      const double disc = b * b - (cx * cx + cy * cy - 0.25 * 0.25);
      if (disc >= 0.0 && b - std::sqrt(disc) > 0.0) {
        ranges[i] = std::min(ranges[i], static_cast<float>(b - std::sqrt(disc)));
      }
    }
  }
  return ranges;
}

/// 40 frames of the walkers at 1 m/s (25 mm per 25 ms scan), replayed in a loop.
std::vector<std::vector<float>> walking_frames() {
  std::vector<std::vector<float>> frames;
  for (int k = 0; k < 40; ++k) frames.push_back(room_with_people(0.025 * k));
  return frames;
}

void BM_ControllerStep(benchmark::State& state) {
  ControllerParams params;
  params.scan_sectors = static_cast<int>(state.range(0));
  Controller controller(params);
  const std::vector<float> ranges = room_scan();
  const ScanView scan{ranges, -2.35619449, 0.00436332313, 0.023, 30.0, {}};
  const ExtractionSettings extraction{params.scan_sectors, params.scan_influence_range,
                                      params.point_radius};
  ControlInput in;
  in.pose = {0.0, 0.0, 0.0};
  in.velocity = {0.5, 0.1};
  in.goal = {6.0, 1.0, 0.0};
  int rows = 0;
  for (auto _ : state) {
    in.obstacles = extract_obstacles(scan, extraction);
    const ControlOutput out = controller.step(in);
    benchmark::DoNotOptimize(out.command);
    rows = in.obstacles.size;
    // The same input every iteration: after stuck_timeout of them the monitor says Stuck.
    if (out.status != ControlStatus::Ok && out.status != ControlStatus::Stuck) {
      state.SkipWithError("controller step not Ok");
    }
  }
  state.counters["obstacles"] = rows;
}
BENCHMARK(BM_ControllerStep)->Arg(1)->Arg(4)->Arg(16)->Arg(32)->Unit(benchmark::kMicrosecond);

// The same step with the loop as it runs: 100 ms actuation delay (four commands in flight,
// predicted over) and a 75 ms old scan (every row compensated for ego-motion), the bounds of
// docs/controller.md §7.
void BM_ControllerStepPredicted(benchmark::State& state) {
  ControllerParams params;
  params.scan_sectors = static_cast<int>(state.range(0));
  Controller controller(params);
  const std::vector<float> ranges = room_scan();
  const ScanView scan{ranges, -2.35619449, 0.00436332313, 0.023, 30.0, {}};
  const ExtractionSettings extraction{params.scan_sectors, params.scan_influence_range,
                                      params.point_radius};
  ControlInput in;
  in.pose = {0.0, 0.0, 0.0};
  in.velocity = {0.5, 0.1};
  in.goal = {6.0, 1.0, 0.0};
  in.command_delay = params.max_actuation_delay;
  in.scan_age = params.max_scan_age;
  const safenav::Twist2 sent[4] = {{0.5, 0.1}, {0.51, 0.12}, {0.52, 0.14}, {0.53, 0.16}};
  in.sent_commands = sent;
  int rows = 0;
  for (auto _ : state) {
    in.obstacles = extract_obstacles(scan, extraction);
    const ControlOutput out = controller.step(in);
    benchmark::DoNotOptimize(out.command);
    rows = in.obstacles.size;
    // The same input every iteration: after stuck_timeout of them the monitor says Stuck.
    if (out.status != ControlStatus::Ok && out.status != ControlStatus::Stuck) {
      state.SkipWithError("controller step not Ok");
    }
  }
  state.counters["obstacles"] = rows;
}
BENCHMARK(BM_ControllerStepPredicted)->Arg(32)->Unit(benchmark::kMicrosecond);

void BM_ExtractObstaclesOnly(benchmark::State& state) {
  const std::vector<float> ranges = room_scan();
  const ScanView scan{ranges, -2.35619449, 0.00436332313, 0.023, 30.0, {}};
  const ExtractionSettings extraction{static_cast<int>(state.range(0)), 4.0, 0.02};
  for (auto _ : state) benchmark::DoNotOptimize(extract_obstacles(scan, extraction));
}
BENCHMARK(BM_ExtractObstaclesOnly)->Arg(32)->Unit(benchmark::kMicrosecond);

void BM_ObstacleTracker(benchmark::State& state) {
  const auto frames = walking_frames();
  ObstacleTracker tracker(TrackerSettings{});
  RowBeams beams;
  double t = 0.0;
  std::size_t k = 0;
  for (auto _ : state) {
    const ScanView scan{frames[k % frames.size()], kAngleMin, kIncrement, 0.023, 30.0, {}};
    if (++k % frames.size() == 0) tracker.reset();  // the replay jumps back: start over
    ObstacleSet rows = extract_obstacles(scan, {32, 4.0, 0.02}, &beams);
    t += 0.025;
    tracker.update(scan, {}, t);
    tracker.annotate(rows, beams);
    benchmark::DoNotOptimize(rows);
  }
  state.counters["tracks"] = static_cast<double>(tracker.tracks().size());
  state.counters["small_clusters"] = tracker.stats().small_clusters;
}
BENCHMARK(BM_ObstacleTracker)->Unit(benchmark::kMicrosecond);

void BM_ControllerStepTracked(benchmark::State& state) {
  const auto frames = walking_frames();
  const ControllerParams params;
  Controller controller(params);
  ObstacleTracker tracker(tracker_settings(params));
  const ExtractionSettings extraction{params.scan_sectors, params.scan_influence_range,
                                      params.point_radius};
  RowBeams beams;
  ControlInput in;
  in.pose = {0.0, 0.0, 0.0};
  in.velocity = {0.5, 0.1};
  in.goal = {6.0, 1.0, 0.0};
  double t = 0.0;
  std::size_t k = 0;
  int moving_rows = 0;
  double steps = 0.0, infeasible = 0.0;
  for (auto _ : state) {
    const ScanView scan{frames[k % frames.size()], kAngleMin, kIncrement, 0.023, 30.0, {}};
    if (++k % frames.size() == 0) tracker.reset();
    in.obstacles = extract_obstacles(scan, extraction, &beams);
    t += 0.025;
    tracker.update(scan, in.pose, t);
    tracker.annotate(in.obstacles, beams);
    const ControlOutput out = controller.step(in);
    benchmark::DoNotOptimize(out.command);
    steps += 1.0;
    infeasible += out.status == ControlStatus::Infeasible;
    if (out.status != ControlStatus::Ok && out.status != ControlStatus::Infeasible &&
        out.status != ControlStatus::Stuck) {
      state.SkipWithError("controller step failed");
    }
    moving_rows = 0;
    for (const Obstacle& o : in.obstacles.view()) moving_rows += o.vx != 0.0 || o.vy != 0.0;
  }
  state.counters["rows_with_velocity"] = moving_rows;
  // Share of Infeasible steps: those also run the fallback's braking-path simulation.
  state.counters["infeasible_share"] = steps > 0.0 ? infeasible / steps : 0.0;
}
BENCHMARK(BM_ControllerStepTracked)->Unit(benchmark::kMicrosecond);

}  // namespace

// The navigator's on-line delay measurement (controller/delay_estimator.hpp): one control
// cycle = one odometry measurement + one command, the commands changing every 40 cycles.
static void BM_DelayEstimatorCycle(benchmark::State& state) {
  safenav::controller::DelayEstimator estimator(safenav::controller::DelayEstimatorSettings{});
  double t = 0.0;
  int k = 0;
  for (auto _ : state) {
    const double v = (k / 40) % 2 == 0 ? 0.5 : 0.1;
    estimator.measured(t, {0.9 * v, 0.0});
    estimator.command_sent(t, {v, 0.2});
    benchmark::DoNotOptimize(estimator.estimate());
    t += 0.025;
    ++k;
  }
}
BENCHMARK(BM_DelayEstimatorCycle)->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
