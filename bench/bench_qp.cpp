// QP solver on the qp-bench files (shared/qp-bench): one benchmark per file, instances in
// stored order, warm-started along each trajectory (reset at traj_start), plus a cold-start
// variant. Every solve is timed on its own (steady_clock) into a histogram; the counters
// report its median and p99 [us], the failures (status not Optimal or |d(v, omega)| > 1e-8)
// and the worst |d(v, omega)| against the reference.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "controller/qp_solver.hpp"
#include "tests/controller/qpb_reader.hpp"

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
  // Rows 0 and 1 of every qp-bench instance are the two soft CLF rows (its README), as in the
  // controller, which starts cold solves with them active.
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
  static std::vector<QpbFile> files;
  for (int n : {1, 4, 16, 32}) {
    const std::string path =
        std::string(SAFENAV_SHARED_DIR) + "/qp-bench/clf_cbf_N" + std::to_string(n) + ".qpb";
    files.push_back(load_qpb(path));
    const QpbFile* file = &files.back();
    (void)file;
  }
  const int sizes[] = {1, 4, 16, 32};
  for (std::size_t f = 0; f < files.size(); ++f) {
    const QpbFile* file = &files[f];
    const std::string n = std::to_string(sizes[f]);
    benchmark::RegisterBenchmark(("qp_bench/N" + n).c_str(), [file](benchmark::State& s) {
      run_file(s, *file, true);
    })->Iterations(200000);
    benchmark::RegisterBenchmark(("qp_bench_cold/N" + n).c_str(), [file](benchmark::State& s) {
      run_file(s, *file, false);
    })->Iterations(200000);
  }
  benchmark::RegisterBenchmark("clock_overhead", clock_overhead)->Iterations(200000);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
