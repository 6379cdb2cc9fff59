// Every instance of the project's qp-bench set (the controller's own QPs, written by the
// controller.qp_bench_generate fixture, see qpb_set.hpp) against its certified reference
// optimum, both cold-started and warm-started along each trajectory, plus the independent KKT
// checker.

#include <gtest/gtest.h>

#include <cmath>
#include <ostream>
#include <string>
#include <vector>

#include "controller/qp_solver.hpp"
#include "tests/controller/qp_kkt.hpp"
#include "tests/controller/qpb_reader.hpp"
#include "tests/controller/qpb_set.hpp"

namespace safenav::controller {
namespace {

using testing::check_kkt;
using testing::load_qpb;
using testing::QpbFile;

/// One file of the set: the go-to-target or the avoid-mode steps among N obstacles.
struct BenchFile {
  bool avoid{false};
  int n{0};
  std::string name() const { return testing::qpb_file_name(avoid, n); }
  std::string path() const { return std::string(SAFENAV_QPB_FIXTURE_DIR) + "/" + name() + ".qpb"; }
  std::size_t instances() const {
    return avoid ? testing::kQpbAvoidInstances : testing::kQpbGoToTargetInstances;
  }
};

void PrintTo(const BenchFile& f, std::ostream* os) { *os << f.name(); }

/// The file, checked to be what the generator promises: N obstacles, 2 CLF rows plus one or two
/// barrier rows per obstacle, and the mode's fixed alpha1 in the avoid files.
QpbFile load_checked(const BenchFile& f) {
  QpbFile file = load_qpb(f.path());
  EXPECT_EQ(file.obstacles, f.n);
  EXPECT_EQ(file.instances.size(), f.instances());
  int starts = 0;
  for (const auto& inst : file.instances) {
    EXPECT_GE(inst.problem.num_rows, 2 + f.n);
    EXPECT_LE(inst.problem.num_rows, 2 + 2 * f.n);
    EXPECT_EQ(inst.problem.lower_bound[4] == inst.problem.upper_bound[4], f.avoid);
    starts += inst.trajectory_start;
  }
  EXPECT_TRUE(file.instances.empty() || file.instances[0].trajectory_start);
  // Runs long enough for warm starts to matter.
  EXPECT_LT(starts, static_cast<int>(file.instances.size()) / 10) << f.name();
  return file;
}

struct Totals {
  int failures{0};
  double max_vw_error{0.0};
  double max_objective_error{0.0};
  double max_kkt{0.0};
  int warm_solves{0};
};

Totals check_file(const QpbFile& file, bool warm, int cold_start_rows = 0) {
  QpSolverOptions options;
  options.warm_start = warm;
  options.cold_start_rows = cold_start_rows;
  QpSolver solver(options);
  Totals totals;
  for (std::size_t k = 0; k < file.instances.size(); ++k) {
    const auto& inst = file.instances[k];
    if (inst.trajectory_start) solver.reset();
    const QpSolution sol = solver.solve(inst.problem);
    totals.warm_solves += solver.last_solve_was_warm() ? 1 : 0;
    if (sol.status != QpStatus::Optimal) {
      ++totals.failures;
      ADD_FAILURE() << "instance " << k << ": status " << to_string(sol.status);
      continue;
    }
    const double dv = std::abs(sol.x[0] - inst.reference_x[0]);
    const double dw = std::abs(sol.x[1] - inst.reference_x[1]);
    const double dvw = std::max(dv, dw);
    const double dobj = std::abs(sol.objective - inst.reference_objective) /
                        std::max(1.0, std::abs(inst.reference_objective));
    const double kkt = check_kkt(inst.problem, sol.x).max();
    totals.max_vw_error = std::max(totals.max_vw_error, dvw);
    totals.max_objective_error = std::max(totals.max_objective_error, dobj);
    totals.max_kkt = std::max(totals.max_kkt, kkt);
    EXPECT_LE(dvw, 1e-8) << "instance " << k << ": v = " << sol.x[0] << " (ref "
                         << inst.reference_x[0] << "), omega = " << sol.x[1] << " (ref "
                         << inst.reference_x[1] << ")";
    EXPECT_LE(dobj, 1e-6) << "instance " << k << ": objective " << sol.objective << " vs "
                          << inst.reference_objective;
    EXPECT_LE(kkt, 1e-8) << "instance " << k;
  }
  return totals;
}

class QpBenchFile : public ::testing::TestWithParam<BenchFile> {};

TEST_P(QpBenchFile, ColdStartMatchesReference) {
  const QpbFile file = load_checked(GetParam());
  ASSERT_EQ(file.instances.size(), GetParam().instances());
  const Totals t = check_file(file, false);
  EXPECT_EQ(t.failures, 0);
  EXPECT_EQ(t.warm_solves, 0);
  RecordProperty("max_vw_error", std::to_string(t.max_vw_error));
  std::printf("%s cold: max|d(v,w)| = %.3g, max rel obj = %.3g, max KKT = %.3g\n",
              GetParam().name().c_str(), t.max_vw_error, t.max_objective_error, t.max_kkt);
}

// Rows 0 and 1 are the soft CLF rows (qp_problem.hpp), and the controller starts cold solves
// with them active.
TEST_P(QpBenchFile, ColdStartWithTheClfRowsActiveMatchesReference) {
  const QpbFile file = load_checked(GetParam());
  const Totals t = check_file(file, false, 2);
  EXPECT_EQ(t.failures, 0);
  std::printf("%s cold, CLF rows first: max|d(v,w)| = %.3g, max rel obj = %.3g, max KKT = %.3g\n",
              GetParam().name().c_str(), t.max_vw_error, t.max_objective_error, t.max_kkt);
}

TEST_P(QpBenchFile, WarmStartAlongTrajectoriesWithClfColdStartsMatchesReference) {
  const QpbFile file = load_checked(GetParam());
  const Totals t = check_file(file, true, 2);
  EXPECT_EQ(t.failures, 0);
  EXPECT_GT(t.warm_solves, static_cast<int>(file.instances.size()) / 2);
}

TEST_P(QpBenchFile, WarmStartAlongTrajectoriesMatchesReference) {
  const QpbFile file = load_checked(GetParam());
  const Totals t = check_file(file, true);
  EXPECT_EQ(t.failures, 0);
  // Warm starts must actually be taken (all but the trajectory starts can be).
  EXPECT_GT(t.warm_solves, static_cast<int>(file.instances.size()) / 2);
  std::printf("%s warm: max|d(v,w)| = %.3g, max rel obj = %.3g, max KKT = %.3g, warm %d\n",
              GetParam().name().c_str(), t.max_vw_error, t.max_objective_error, t.max_kkt,
              t.warm_solves);
}

std::vector<BenchFile> all_files() {
  std::vector<BenchFile> out;
  for (const bool avoid : {false, true}) {
    for (const int n : testing::kQpbObstacleCounts) out.push_back({avoid, n});
  }
  return out;
}

INSTANTIATE_TEST_SUITE_P(AllFiles, QpBenchFile, ::testing::ValuesIn(all_files()),
                         [](const auto& info) {
                           return std::string(info.param.avoid ? "Avoid" : "GoToTarget") + "N" +
                                  std::to_string(info.param.n);
                         });

TEST(QpbReader, RejectsMissingFileNamingIt) {
  try {
    load_qpb("/nonexistent/clf_cbf_N0.qpb");
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("clf_cbf_N0.qpb: cannot open"), std::string::npos);
  }
}

}  // namespace
}  // namespace safenav::controller
