#pragma once
// Independent KKT checker for  min 1/2 x'diag(h)x + f'x  s.t.  lower <= x <= upper, A x <= b.
// It shares nothing with the solver: it finds the constraints that are active at x, recovers
// non-negative multipliers by Lawson-Hanson NNLS on the stationarity equation, and reports
// the residuals. Uses dynamic Eigen (allocates); for tests only. Compiled once, in qp_kkt.cpp
// (library safenav_test_qp_kkt): its decompositions are the heaviest templates of the tests.

#include <Eigen/Core>
#include <algorithm>

#include "controller/qp_solver.hpp"

namespace safenav::controller::testing {

struct KktReport {
  double primal_violation{0.0};  ///< max over rows of max(0, a'x - b) / |a|, and bound excess
  double stationarity{0.0};      ///< |h.x + f + sum multiplier * normal|_inf / scale
  double complementarity{0.0};   ///< max multiplier * slack over the near-active constraints
  double max() const { return std::max({primal_violation, stationarity, complementarity}); }
};

/// Non-negative least squares min |C l - d| s.t. l >= 0 (Lawson and Hanson, 1974, ch. 23).
Eigen::VectorXd nnls(const Eigen::MatrixXd& C, const Eigen::VectorXd& d);

/// Residuals of the KKT conditions at x. A constraint is taken as active when its slack,
/// relative to its row norm, is below `active_threshold`.
KktReport check_kkt(const QpProblem& p, const QpVector& x, double active_threshold = 1e-8);

}  // namespace safenav::controller::testing
