// The QP solver against python3-cvxopt on random instances of the controller's QP shape,
// written by qp_cvxopt_oracle.py (a ctest fixture) into the directory named by the
// environment variable SAFENAV_CVXOPT_ORACLE_DIR. An instance whose reference objective is
// NaN was certified infeasible by cvxopt's LP solver.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <string>

#include "controller/qp_solver.hpp"
#include "tests/controller/qp_kkt.hpp"
#include "tests/controller/qpb_reader.hpp"

namespace safenav::controller {
namespace {

using testing::check_kkt;
using testing::load_qpb;

constexpr int kVariants = 4;

std::string oracle_dir() {
  const char* dir = std::getenv("SAFENAV_CVXOPT_ORACLE_DIR");
  return dir != nullptr ? dir : "";
}

double relative_error(double value, double reference) {
  return std::abs(value - reference) / std::max(1.0, std::abs(reference));
}

TEST(QpSolverVsCvxopt, AgreesOnOptimaAndInfeasibility) {
  const std::string dir = oracle_dir();
  ASSERT_FALSE(dir.empty()) << "SAFENAV_CVXOPT_ORACLE_DIR is not set (run through ctest)";
  int compared = 0;
  int infeasible = 0;
  double worst_vw = 0.0;
  double worst_objective = 0.0;
  double worst_kkt = 0.0;
  // One solver across all instances, so every warm start comes from an unrelated problem and
  // must fall back or recover; a cold solver checks the same instance independently.
  QpSolver warm_solver(QpSolverOptions{.cold_start_rows = 2});
  for (int v = 0; v < kVariants; ++v) {
    const std::string path = dir + "/cvxopt_variant" + std::to_string(v) + ".qpb";
    const auto file = load_qpb(path);
    for (std::size_t k = 0; k < file.instances.size(); ++k) {
      const auto& inst = file.instances[k];
      QpSolverOptions cold_options;
      cold_options.warm_start = false;
      QpSolver cold_solver(cold_options);
      // The controller's cold start: rows 0 and 1 (its CLF rows; any rows would do) first.
      cold_options.cold_start_rows = 2;
      QpSolver crash_solver(cold_options);
      for (QpSolver* solver : {&cold_solver, &crash_solver, &warm_solver}) {
        const QpSolution s = solver->solve(inst.problem);
        const char* mode = solver == &cold_solver    ? "cold"
                           : solver == &crash_solver ? "cold, rows 0-1 first"
                                                     : "warm";
        if (std::isnan(inst.reference_objective)) {
          EXPECT_EQ(s.status, QpStatus::Infeasible)
              << path << " instance " << k << " (" << mode << "): cvxopt certified infeasible";
          continue;
        }
        ASSERT_EQ(s.status, QpStatus::Optimal)
            << path << " instance " << k << " (" << mode << "): " << to_string(s.status);
        const double dvw = std::max(relative_error(s.x[0], inst.reference_x[0]),
                                    relative_error(s.x[1], inst.reference_x[1]));
        const double dobj = relative_error(s.objective, inst.reference_objective);
        const double kkt = check_kkt(inst.problem, s.x).max();
        worst_vw = std::max(worst_vw, dvw);
        worst_objective = std::max(worst_objective, dobj);
        worst_kkt = std::max(worst_kkt, kkt);
        EXPECT_LE(dvw, 1e-6) << path << " instance " << k << " (" << mode << "): v = " << s.x[0]
                             << " vs " << inst.reference_x[0] << ", omega = " << s.x[1] << " vs "
                             << inst.reference_x[1];
        EXPECT_LE(dobj, 1e-6) << path << " instance " << k << " (" << mode << ")";
        EXPECT_LE(kkt, 1e-8) << path << " instance " << k << " (" << mode << ")";
      }
      ++compared;
      infeasible += std::isnan(inst.reference_objective) ? 1 : 0;
    }
  }
  std::printf(
      "cvxopt oracle: %d instances (%d infeasible); worst rel (v, omega) %.3g, "
      "objective %.3g, KKT %.3g\n",
      compared, infeasible, worst_vw, worst_objective, worst_kkt);
  EXPECT_GE(compared, 9500) << "the oracle dropped too many instances";
  EXPECT_GE(infeasible, 500) << "too few certified infeasible instances";
}

}  // namespace
}  // namespace safenav::controller
