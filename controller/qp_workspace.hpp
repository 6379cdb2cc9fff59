#pragma once
// Fixed-capacity state of the dual active-set QP solver (internal to controller/qp_solver).
//
// Everything lives in the scaled space y = diag(sqrt(h)) x, where the Hessian is the identity.
// Each constraint is read in ">=" form with a unit normal there, m_j' y >= c_j, but only the
// rows that enter the active set are ever scaled and normalised (lazily, see row_norm); the
// violation test evaluates A x - b on the caller's data directly.
// General rows are ids j = 0 .. num_rows-1; the box bound on variable i is the pair of ids
// lower = num_rows + 2 i and upper = num_rows + 2 i + 1 with normals +e_i and -e_i, so they
// need no dense row and their products with J are plain row reads.

#include <Eigen/Core>
#include <array>
#include <cstdint>

namespace safenav::controller::detail {

inline constexpr int kQpCapacityVariables = 8;
inline constexpr int kQpCapacityRows = 80;
inline constexpr int kQpCapacityConstraints = kQpCapacityRows + 2 * kQpCapacityVariables;

struct QpWorkspace {
  using Square = Eigen::Matrix<double, kQpCapacityVariables, kQpCapacityVariables>;
  using Vector = Eigen::Matrix<double, kQpCapacityVariables, 1>;

  /// Per-row data prepared once per solve, padded with zeros to a multiple of kRowScanPadding rows:
  /// A transposed (row i = column i of A), so the violation scan sweeps contiguous memory
  /// a vector of rows at a time; -b; the row norms |a_j / sqrt(h)| in scaled space and their
  /// inverses; each row's violation threshold tol (1 + |b_j| / norm_j); and the gate used by
  /// the scan, equal to the threshold, or +inf for active rows and padding.
  Eigen::Matrix<double, kQpCapacityVariables, kQpCapacityRows, Eigen::RowMajor> columns{
      Eigen::Matrix<double, kQpCapacityVariables, kQpCapacityRows, Eigen::RowMajor>::Zero()};
  alignas(16) std::array<double, kQpCapacityRows> neg_b{};
  alignas(16) std::array<double, kQpCapacityRows> row_norm{};
  alignas(16) std::array<double, kQpCapacityRows> inv_row_norm{};
  alignas(16) std::array<double, kQpCapacityRows> row_threshold{};
  alignas(16) std::array<double, kQpCapacityRows> row_gate{};
  /// True where the constraint is in the active set.
  std::array<bool, kQpCapacityConstraints> is_active{};

  Vector sqrt_h;          ///< sqrt(h_i): x_i = y_i / sqrt_h_i
  Vector inv_sqrt_h;      ///< 1 / sqrt(h_i)
  Vector gradient;        ///< scaled linear cost g = f / sqrt(h); the free optimum is y = -g
  Vector y;               ///< current primal point (scaled)
  Vector x;               ///< y / sqrt(h), refreshed by each violation scan
  Vector lower;           ///< lower bounds [units of x], -inf where absent
  Vector upper;           ///< upper bounds [units of x], +inf where absent
  Vector d;               ///< J' m_p of the constraint being added
  Vector z;               ///< primal step direction
  Vector r;               ///< dual step direction (first q entries)
  Square J;               ///< orthogonal: first q columns span the active normals
  Square R;               ///< upper triangular q x q:  [active normals] = J(:, 0:q) R
  Vector inv_R_diagonal;  ///< 1 / R(k, k): the triangular solves multiply instead of divide
  std::array<double, kQpCapacityVariables + 1> multipliers{};   ///< of the active set (+ p)
  std::array<std::int16_t, kQpCapacityVariables + 1> active{};  ///< constraint ids, in order
  int num_active{0};

  /// Active set of the last successful solve, replayed by the next warm start.
  std::array<std::int16_t, kQpCapacityVariables> previous_active{};
  int previous_num_active{0};
  int previous_num_variables{-1};
  int previous_num_rows{-1};
};

}  // namespace safenav::controller::detail
