#pragma once
// A dense strictly convex QP solver sized for the CLF-CBF controller:
//
//   minimise 1/2 x' diag(h) x + f' x   subject to   lower <= x <= upper,   A x <= b
//
// with at most kQpMaxVariables variables and kQpMaxRows general rows. Storage is fixed
// capacity (no heap allocation in solve()), the diagonal Hessian must be strictly positive
// (the controller regularises its alpha curvature, see docs/controller.md), and the result
// always carries an explicit status: a caller never sees NaN.

#include <Eigen/Core>
#include <cstdint>

#include "controller/qp_workspace.hpp"

namespace safenav::controller {

inline constexpr int kQpMaxVariables = 8;
inline constexpr int kQpMaxRows = 80;

using QpVector = Eigen::Matrix<double, kQpMaxVariables, 1>;
using QpRowVector = Eigen::Matrix<double, kQpMaxRows, 1>;
using QpMatrix = Eigen::Matrix<double, kQpMaxRows, kQpMaxVariables, Eigen::RowMajor>;

/// One QP instance. Only the leading num_variables entries / num_rows rows are read.
/// A bound of +-kQpInfinity (or beyond) means "no bound".
struct QpProblem {
  int num_variables{0};
  int num_rows{0};
  QpVector hessian_diagonal{QpVector::Ones()};
  QpVector linear_cost{QpVector::Zero()};
  QpVector lower_bound{QpVector::Constant(-1e20)};
  QpVector upper_bound{QpVector::Constant(1e20)};
  QpMatrix A{QpMatrix::Zero()};
  QpRowVector b{QpRowVector::Zero()};
};

inline constexpr double kQpInfinity = 1e20;

enum class QpStatus : std::uint8_t {
  Optimal,         ///< x satisfies the KKT conditions to the solver's tolerance
  Infeasible,      ///< the constraints admit no point (x is not meaningful)
  IterationLimit,  ///< gave up; x is not meaningful
  InvalidInput,    ///< sizes out of range, non-finite data, h <= 0 or lower > upper
};

const char* to_string(QpStatus status);

struct QpSolution {
  QpStatus status{QpStatus::InvalidInput};
  QpVector x{QpVector::Zero()};  ///< zero unless status == Optimal
  double objective{0.0};
  int iterations{0};
};

}  // namespace safenav::controller

namespace safenav::controller {

/// Tuning of QpSolver. The defaults are what docs/qp-solver.md analyses; change them only with
/// a reason (tests use them to provoke IterationLimit).
struct QpSolverOptions {
  /// A constraint counts as violated when its slack, measured as a distance in the metric of
  /// H (rows normalised to unit length there), is below -feasibility_tolerance * (1 + |rhs|).
  double feasibility_tolerance{1e-12};
  /// A violated constraint whose normal lies within this distance of the span of the active
  /// normals (unit normals, so the threshold is an angle [rad]) is treated as dependent.
  double dependency_tolerance{1e-10};
  /// Additions plus removals of active constraints allowed per solve (each attempt).
  int max_iterations{200};
  /// Replay the previous call's active set first (same sizes only).
  bool warm_start{true};
  /// A cold start also makes active, at once, those of rows 0 .. cold_start_rows-1 that the
  /// start point violates, and then drops any whose multiplier is negative (as a warm start
  /// does). Meant for rows known to bind at almost every optimum, such as the controller's two
  /// soft CLF rows: each one saves a violation scan and a dual step. Any value gives the same
  /// optimum; 0 is the plain dual method. Valid range 0 .. kQpMaxRows (larger is clamped to
  /// the problem's rows, negative counts as 0).
  int cold_start_rows{0};
};

/// Goldfarb-Idnani dual active-set solver (implementation: qp_solver.cpp). Exploits the
/// diagonal Hessian: works in y = sqrt(h) x, where the metric is Euclidean, the
/// unconstrained optimum is -f/sqrt(h), and the factorisation is an orthogonal J with
/// J(:, 0:q) R = [active normals], updated by Givens rotations. Box bounds are unit-normal
/// constraints that never enter the dense row storage.
/// Not thread safe: one instance per control loop.
class QpSolver {
 public:
  QpSolver() = default;
  explicit QpSolver(const QpSolverOptions& options) : options_(options) {}

  /// Solves `problem`. Warm-starts from the previous call's active set when the problem
  /// has the same size; falls back to a cold start if the warm start fails.
  QpSolution solve(const QpProblem& problem);

  /// Forgets the warm start (after a new goal, a mode switch or a failure).
  void reset();

  /// Options in use.
  const QpSolverOptions& options() const { return options_; }

  /// Ids of the active constraints of the last Optimal solve: rows 0..m-1, then the lower
  /// and upper bound of variable i as m + 2i and m + 2i + 1 (used by tests and diagnostics).
  int active_set(std::int16_t* ids_out, int capacity) const;

  /// True if the last solve() finished from the warm start (false: cold start was used).
  bool last_solve_was_warm() const { return last_warm_; }

 private:
  QpSolverOptions options_{};
  detail::QpWorkspace ws_{};
  bool last_warm_{false};
};

}  // namespace safenav::controller
