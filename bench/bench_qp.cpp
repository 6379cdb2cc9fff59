// QP solver on the qp-bench files: one benchmark per file, instances in stored order,
// warm-started along each trajectory (reset at traj_start), plus a cold-start variant.
// The files: by default the project's set, which the ctest fixture controller.qp_bench_generate
// writes into the build tree (`ctest -R qp_bench_generate` first); the environment variable
// SAFENAV_QPB_DIR names another folder of QPB1 files instead, e.g. a set other solvers were
// measured on. clf_cbf_N{1,4,16,32}.qpb must be there; clf_cbf_avoid_N*.qpb are run if present.
// See docs/benchmarks.md. Every solve is timed on its own (steady_clock) into a histogram; the
// counters report its median and p99 [us], the failures (status not Optimal or |d(v, omega)| >
// 1e-8) and the worst |d(v, omega)| against the reference.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "controller/qp_solver.hpp"
#include "tests/controller/qpb_reader.hpp"
#include "tests/controller/qpb_set.hpp"

namespace {

using safenav::controller::QpSolution;
using safenav::controller::QpSolver;
using safenav::controller::QpSolverOptions;
using safenav::controller::QpStatus;
using safenav::controller::testing::load_qpb;
using safenav::controller::testing::QpbFile;
using Clock = std::chrono::steady_clock;

double percentile(std::vector<double>& v, double q) {
  const auto k = static_cast<std::ptrdiff_t>(q * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[static_cast<std::size_t>(k)];
}

void run_file(benchmark::State& state, const QpbFile& file, bool warm) {
  QpSolverOptions options;
  options.warm_start = warm;
  // Rows 0 and 1 of every qp-bench instance are the two soft CLF rows (qp_problem.hpp), and the
  // controller starts cold solves with them active.
  options.cold_start_rows = 2;
  QpSolver solver(options);
  std::vector<double> samples;
  samples.reserve(1 << 22);
  std::size_t k = 0;
  int failures = 0;
  double max_dvw = 0.0;
  double iterations = 0.0;
  for (auto _ : state) {
    const auto& inst = file.instances[k];
    if (inst.trajectory_start) solver.reset();
    const auto t0 = Clock::now();
    const QpSolution sol = solver.solve(inst.problem);
    const auto t1 = Clock::now();
    benchmark::DoNotOptimize(sol);
    samples.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    const double dvw = std::max(std::abs(sol.x[0] - inst.reference_x[0]),
                                std::abs(sol.x[1] - inst.reference_x[1]));
    if (sol.status != QpStatus::Optimal || !(dvw <= 1e-8)) ++failures;
    iterations += sol.iterations;
    if (sol.status == QpStatus::Optimal) max_dvw = std::max(max_dvw, dvw);
    if (++k == file.instances.size()) k = 0;
  }
  state.counters["median_us"] = percentile(samples, 0.5);
  state.counters["p99_us"] = percentile(samples, 0.99);
  state.counters["failures"] = failures;
  state.counters["max_dvw"] = max_dvw;
  state.counters["mean_iterations"] = iterations / static_cast<double>(samples.size());
}

/// Cost of the two clock reads alone, to read the histograms against.
void clock_overhead(benchmark::State& state) {
  std::vector<double> samples;
  samples.reserve(1 << 22);
  for (auto _ : state) {
    const auto t0 = Clock::now();
    const auto t1 = Clock::now();
    samples.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
  }
  state.counters["median_us"] = percentile(samples, 0.5);
  state.counters["p99_us"] = percentile(samples, 0.99);
}

}  // namespace

int main(int argc, char** argv) {
  const char* external = std::getenv("SAFENAV_QPB_DIR");
  const std::filesystem::path dir =
      external != nullptr && *external != '\0' ? external : SAFENAV_QPB_FIXTURE_DIR;
  static std::vector<std::pair<std::string, QpbFile>> files;  // (benchmark suffix, file)
  for (const bool avoid : {false, true}) {
    for (const int n : safenav::controller::testing::kQpbObstacleCounts) {
      const std::string name = safenav::controller::testing::qpb_file_name(avoid, n);
      const std::filesystem::path path = dir / (name + ".qpb");
      if (avoid && !std::filesystem::exists(path)) continue;  // optional in an external set
      if (!std::filesystem::exists(path)) {
        std::fprintf(stderr,
                     "%s is missing: run `ctest -R controller.qp_bench_generate` in the build "
                     "folder, or set SAFENAV_QPB_DIR to a folder of QPB1 files\n",
                     path.c_str());
        return 1;
      }
      files.emplace_back((avoid ? "avoid_N" : "N") + std::to_string(n), load_qpb(path.string()));
    }
  }
  std::printf("qp-bench set: %s\n", dir.c_str());
  for (const auto& [suffix, file] : files) {
    const QpbFile* f = &file;
    benchmark::RegisterBenchmark(("qp_bench/" + suffix).c_str(), [f](benchmark::State& s) {
      run_file(s, *f, true);
    })->Iterations(200000);
    benchmark::RegisterBenchmark(("qp_bench_cold/" + suffix).c_str(), [f](benchmark::State& s) {
      run_file(s, *f, false);
    })->Iterations(200000);
  }
  benchmark::RegisterBenchmark("clock_overhead", clock_overhead)->Iterations(200000);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
