// solve() must not touch the heap (it runs inside the control step). This binary replaces
// the global operator new with a counting one and solves qp-bench instances (the set of the
// controller.qp_bench_generate fixture), cold and warm.

#include <gtest/gtest.h>

#include "tests/controller/counting_new.hpp"

#include <atomic>
#include <cstdlib>
#include <limits>
#include <new>
#include <string>

#include "controller/qp_solver.hpp"
#include "tests/controller/qpb_reader.hpp"
#include "tests/controller/qpb_set.hpp"

using safenav::testing::g_allocations;

namespace safenav::controller {
namespace {

TEST(QpSolverAllocation, SolveNeverAllocates) {
  const auto file = testing::load_qpb(std::string(SAFENAV_QPB_FIXTURE_DIR) + "/" +
                                      testing::qpb_file_name(false, 32) + ".qpb");
  QpSolver solver;
  QpProblem broken = file.instances[0].problem;
  broken.b[3] = std::numeric_limits<double>::quiet_NaN();
  const long before = g_allocations.load();
  int optimal = 0;
  for (const auto& inst : file.instances) {
    if (inst.trajectory_start) solver.reset();
    optimal += solver.solve(inst.problem).status == QpStatus::Optimal ? 1 : 0;
  }
  const QpStatus bad = solver.solve(broken).status;
  const long after = g_allocations.load();
  EXPECT_EQ(after - before, 0);
  EXPECT_EQ(optimal, static_cast<int>(file.instances.size()));
  EXPECT_EQ(bad, QpStatus::InvalidInput);
}

}  // namespace
}  // namespace safenav::controller
