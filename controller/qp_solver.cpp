// Goldfarb-Idnani dual active-set method specialised to a diagonal Hessian.
// Method, tolerances and termination argument: docs/qp-solver.md.

#include "controller/qp_solver.hpp"

#include "controller/qp_row_scan.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace safenav::controller {

static_assert(detail::kQpCapacityVariables == kQpMaxVariables);
static_assert(detail::kQpCapacityRows == kQpMaxRows);

const char* to_string(QpStatus status) {
  switch (status) {
    case QpStatus::Optimal:
      return "Optimal";
    case QpStatus::Infeasible:
      return "Infeasible";
    case QpStatus::IterationLimit:
      return "IterationLimit";
    case QpStatus::InvalidInput:
      return "InvalidInput";
  }
  return "Unknown";
}

namespace {

using detail::QpWorkspace;
constexpr double kInf = std::numeric_limits<double>::infinity();
/// A dual-direction entry must exceed this to limit the dual step: R is built from unit
/// normals, so entries below it are rounding noise of dependent rows.
constexpr double kDualStepTolerance = 1e-13;
/// The final re-solve is skipped when the last point meets its active constraints and
/// stationarity to within this (relative, scaled space): a few rounding errors, far below
/// feasibility_tolerance, so skipping cannot change which constraints the answer satisfies.
constexpr double kDriftTolerance = 1e-14;

/// Checks sizes, h, f and the bounds. A and b are checked by the first violation scan, which
/// evaluates every row at a finite point: IEEE arithmetic turns any non-finite entry of a row
/// into a non-finite residual there (inf * 0 and NaN * anything are NaN).
bool sizes_and_vectors_valid(const QpProblem& p) {
  if (p.num_variables < 1 || p.num_variables > kQpMaxVariables || p.num_rows < 0 ||
      p.num_rows > kQpMaxRows) {
    return false;
  }
  for (int i = 0; i < p.num_variables; ++i) {
    const double h = p.hessian_diagonal[i];
    const double lo = p.lower_bound[i];
    const double hi = p.upper_bound[i];
    if (!std::isfinite(h) || !(h > 0.0) || !std::isfinite(p.linear_cost[i])) return false;
    // Bounds may be +-inf ("no bound" like +-kQpInfinity) but never NaN, and a lower bound
    // at +infinity or an upper bound at -infinity can never be met.
    if (std::isnan(lo) || std::isnan(hi) || lo >= kQpInfinity || hi <= -kQpInfinity || lo > hi) {
      return false;
    }
  }
  return true;
}

/// Outcome of a violation scan.
struct Violation {
  int id{-1};         ///< most violated inactive constraint, -1 if none
  bool finite{true};  ///< false if some residual was not finite (bad data or overflow)
};

/// The solver proper for exactly N variables (so every inner loop has a fixed trip count).
template <int N>
class DualActiveSet {
 public:
  DualActiveSet(QpWorkspace& ws, const QpProblem& problem, const QpSolverOptions& options)
      : ws_(ws), p_(problem), m_(problem.num_rows), options_(options) {}

  /// Scales h and f and reads the bounds; rows are scaled lazily. InvalidInput if the
  /// scaling overflows.
  QpStatus load() {
    for (int i = 0; i < N; ++i) {
      ws_.sqrt_h[i] = std::sqrt(p_.hessian_diagonal[i]);
      ws_.inv_sqrt_h[i] = 1.0 / ws_.sqrt_h[i];
      ws_.gradient[i] = p_.linear_cost[i] * ws_.inv_sqrt_h[i];
      if (!std::isfinite(ws_.gradient[i]) || !std::isfinite(ws_.inv_sqrt_h[i])) {
        return QpStatus::InvalidInput;
      }
      ws_.lower[i] = p_.lower_bound[i] > -kQpInfinity ? p_.lower_bound[i] : -kInf;
      ws_.upper[i] = p_.upper_bound[i] < kQpInfinity ? p_.upper_bound[i] : kInf;
    }
    for (int id = 0; id < m_ + 2 * N; ++id) ws_.is_active[id] = false;
    ws_.num_active = 0;
    return prepare_rows();
  }

  /// Cold start. For a diagonal H the minimiser with the bounds that the free optimum
  /// -f/h violates held active is that optimum clamped to the box, and those bounds'
  /// multipliers |h x + f| are positive: a dual-feasible start that the dual method would
  /// otherwise reach after one iteration per clamped bound. J is a signed permutation, R = I.
  void start_cold() {
    clear_active();
    int q = 0;
    int free_count = 0;
    std::array<int, N> free_vars{};
    for (int i = 0; i < N; ++i) {
      const double y_free = -ws_.gradient[i];
      const double x_free = y_free * ws_.inv_sqrt_h[i];
      int id = -1;
      double bound = 0.0;
      if (x_free < ws_.lower[i]) {
        id = m_ + 2 * i;
        bound = ws_.lower[i];
      } else if (x_free > ws_.upper[i]) {
        id = m_ + 2 * i + 1;
        bound = ws_.upper[i];
      }
      if (id < 0) {
        ws_.y[i] = y_free;
        free_vars[free_count++] = i;
        continue;
      }
      ws_.y[i] = bound * ws_.sqrt_h[i];
      const double sign = id == m_ + 2 * i ? 1.0 : -1.0;
      // Multiplier of m' y >= c:  y + g = u m  gives  u = sign (y_i + g_i) >= 0.
      ws_.multipliers[q] = sign * (ws_.y[i] + ws_.gradient[i]);
      for (int k = 0; k < N; ++k) ws_.J(k, q) = 0.0;
      ws_.J(i, q) = sign;
      ws_.active[q] = static_cast<std::int16_t>(id);
      set_active(id, true);
      ++q;
    }
    for (int f = 0; f < free_count; ++f) {
      for (int k = 0; k < N; ++k) ws_.J(k, q + f) = 0.0;
      ws_.J(free_vars[f], q + f) = 1.0;
    }
    for (int a = 0; a < q; ++a) {
      for (int b = 0; b <= a; ++b) ws_.R(b, a) = a == b ? 1.0 : 0.0;
      ws_.inv_R_diagonal[a] = 1.0;
    }
    ws_.num_active = q;
    moved_since_solve_ = false;
  }

  /// Warm start: re-adds the previous active set (skipping rows that vanished or became
  /// dependent), moves to the minimiser on that set, and drops constraints with negative
  /// multipliers until the point is dual feasible, as the dual method requires.
  void start_warm(const std::int16_t* ids, int count) {
    clear_active();
    for (int k = 0; k < count; ++k) {
      const int id = ids[k];
      if (id < 0 || id >= m_ + 2 * N || ws_.is_active[id] || !exists(id)) continue;
      compute_d(id);
      if (null_space_norm2() > dependency_threshold2()) add_constraint(id);
    }
    settle_on_active_set();
  }

  /// After start_cold: makes active those of the first `rows` rows that the start point
  /// violates (and that are independent of the active normals), then settles as a warm start
  /// does. The dual method would add them one scan and one dual step at a time.
  void add_cold_start_rows(int rows) {
    const int count = std::min(rows, m_);
    bool added = false;
    for (int id = 0; id < count && ws_.num_active < N; ++id) {
      if (!(slack(id) < 0.0)) continue;
      compute_d(id);
      if (null_space_norm2() > dependency_threshold2()) {
        add_constraint(id);
        added = true;
      }
    }
    if (added) settle_on_active_set();
  }

  /// Moves to the minimiser on the active set and drops constraints with negative
  /// multipliers (the most negative first) until the point is dual feasible, as the dual
  /// method requires of its start.
  void settle_on_active_set() {
    for (;;) {
      solve_on_active_set();
      int worst = -1;
      double worst_value = 0.0;
      for (int k = 0; k < ws_.num_active; ++k) {
        if (ws_.multipliers[k] < worst_value) {
          worst_value = ws_.multipliers[k];
          worst = k;
        }
      }
      if (worst < 0) break;
      drop_constraint(worst);
    }
    moved_since_solve_ = false;
  }

  /// Main loop of the dual method from the current dual-feasible point.
  QpStatus iterate(int& iterations) {
    for (;;) {
      const Violation violation = most_violated();
      if (!violation.finite) return QpStatus::InvalidInput;
      const int p = violation.id;
      if (p < 0) return QpStatus::Optimal;
      int q = ws_.num_active;
      ws_.multipliers[q] = 0.0;
      for (;;) {
        if (iterations >= options_.max_iterations) return QpStatus::IterationLimit;
        ++iterations;
        compute_d(p);
        const double z_norm2 = null_space_norm2();
        const bool dependent = z_norm2 <= dependency_threshold2();
        compute_r();
        // Largest dual step keeping the active multipliers non-negative.
        double t1 = kInf;
        int k_drop = -1;
        for (int k = 0; k < q; ++k) {
          if (ws_.r[k] > kDualStepTolerance) {
            const double ratio = ws_.multipliers[k] / ws_.r[k];
            if (ratio < t1) {
              t1 = ratio;
              k_drop = k;
            }
          }
        }
        // Primal step that makes constraint p active.
        const double t2 = dependent ? kInf : -slack(p) / z_norm2;
        // NaN only from data at the edge of the double range (an overflowed residual); it
        // would compare false against every t1 and send a drop with no constraint to drop.
        if (std::isnan(t2)) return QpStatus::InvalidInput;
        if (k_drop < 0 && dependent) return QpStatus::Infeasible;
        const double t = t1 < t2 ? t1 : t2;
        if (!dependent) {
          // y += t z with z = J2 d2, the projection of m_p on the active set's null space.
          for (int k = q; k < N; ++k) {
            const double step = t * ws_.d[k];
            for (int i = 0; i < N; ++i) ws_.y[i] += step * ws_.J(i, k);
          }
          moved_since_solve_ = true;
        }
        for (int k = 0; k < q; ++k) ws_.multipliers[k] -= t * ws_.r[k];
        ws_.multipliers[q] += t;
        if (t2 <= t1) {
          add_constraint(p);
          moved_since_solve_ = true;
          break;
        }
        ws_.multipliers[k_drop] = 0.0;
        drop_constraint(k_drop);
        q = ws_.num_active;
      }
    }
  }

  /// Re-solves the final active set directly if the steps left measurable drift (along
  /// ill-conditioned directions it accumulates, see docs/qp-solver.md), then writes
  /// x = y / sqrt(h).
  void write_solution(QpVector& x) {
    if (moved_since_solve_ && drifted()) solve_on_active_set();
    for (int i = 0; i < N; ++i) x[i] = ws_.y[i] * ws_.inv_sqrt_h[i];
  }

 private:
  void clear_active() {
    for (int k = 0; k < ws_.num_active; ++k) set_active(ws_.active[k], false);
    ws_.num_active = 0;
    ws_.J.setIdentity();
  }

  /// Whether y is off the minimiser on the active set by more than rounding: some active
  /// constraint not met with equality, or y + g with a component in the active normals' null
  /// space (stationarity). Both are measured in scaled space, like the tolerances.
  bool drifted() {
    for (int k = 0; k < ws_.num_active; ++k) {
      const int id = ws_.active[k];
      if (std::abs(slack(id)) > kDriftTolerance * (1.0 + std::abs(rhs(id)))) return true;
    }
    double g_norm = 0.0;
    for (int i = 0; i < N; ++i) g_norm = std::max(g_norm, std::abs(ws_.gradient[i]));
    for (int k = ws_.num_active; k < N; ++k) {
      double s = 0.0;
      for (int i = 0; i < N; ++i) s += ws_.J(i, k) * (ws_.y[i] + ws_.gradient[i]);
      if (std::abs(s) > kDriftTolerance * (1.0 + g_norm)) return true;
    }
    return false;
  }

  bool exists(int id) const {
    if (id < m_) return true;
    const int i = (id - m_) >> 1;
    return ((id - m_) & 1) != 0 ? ws_.upper[i] < kInf : ws_.lower[i] > -kInf;
  }

  double dependency_threshold2() const {
    return options_.dependency_tolerance * options_.dependency_tolerance;
  }

  /// Rows the violation scan sweeps: num_rows rounded up to its vector width.
  int padded_rows() const {
    return (m_ + detail::kRowScanPadding - 1) / detail::kRowScanPadding * detail::kRowScanPadding;
  }

  /// Transposes A into the workspace four rows at a time (zero padding up to padded_rows),
  /// with -b, the scaled row norms, their inverses and the violation thresholds. A row of
  /// zeros is vacuous if b >= -tol and makes the problem Infeasible otherwise; non-finite
  /// entries are left for the first scan to report.
  QpStatus prepare_rows() {
    using Block = Eigen::Array<double, 4, 1>;
    static_assert(detail::kRowScanPadding % 4 == 0);
    static_assert(detail::kQpCapacityRows % detail::kRowScanPadding == 0);
    const int end = padded_rows();
    const double tol = options_.feasibility_tolerance;
    bool zero_row = false;
    for (int j = 0; j < end; j += 4) {
      const int live = m_ - j;  // lanes below `live` are real rows
      Block norm2 = Block::Zero();
      Block neg_b;
      if (live >= 4) {
        for (int i = 0; i < N; ++i) {
          Block a(p_.A(j, i), p_.A(j + 1, i), p_.A(j + 2, i), p_.A(j + 3, i));
          Eigen::Map<Block, Eigen::Aligned16>(&ws_.columns(i, j)) = a;
          norm2 += (a * ws_.inv_sqrt_h[i]).square();
        }
        neg_b = -Eigen::Map<const Block>(&p_.b[j]);
        zero_row = zero_row || (norm2 == 0.0).any();
      } else {
        for (int i = 0; i < N; ++i) {
          Block a = Block::Zero();
          for (int l = 0; l < live; ++l) a[l] = p_.A(j + l, i);
          Eigen::Map<Block, Eigen::Aligned16>(&ws_.columns(i, j)) = a;
          norm2 += (a * ws_.inv_sqrt_h[i]).square();
        }
        neg_b.setZero();
        for (int l = 0; l < live; ++l) {
          neg_b[l] = -p_.b[j + l];
          zero_row = zero_row || norm2[l] == 0.0;
        }
      }
      const Block norm = norm2.sqrt();
      const Block inv_norm = norm.inverse();
      const Block threshold = tol * (1.0 + neg_b.abs() * inv_norm);
      Eigen::Map<Block, Eigen::Aligned16>(&ws_.neg_b[j]) = neg_b;
      Eigen::Map<Block, Eigen::Aligned16>(&ws_.row_norm[j]) = norm;
      Eigen::Map<Block, Eigen::Aligned16>(&ws_.inv_row_norm[j]) = inv_norm;
      Eigen::Map<Block, Eigen::Aligned16>(&ws_.row_threshold[j]) = threshold;
      Eigen::Map<Block, Eigen::Aligned16>(&ws_.row_gate[j]) = threshold;
    }
    for (int j = m_; j < end; ++j) ws_.row_gate[j] = kInf;
    if (zero_row) {
      for (int j = 0; j < m_; ++j) {
        if (ws_.row_norm[j] != 0.0) continue;
        if (ws_.neg_b[j] > tol) return QpStatus::Infeasible;
        ws_.row_gate[j] = kInf;  // 0 <= b holds: the row can never bind
        ws_.inv_row_norm[j] = 0.0;
      }
    }
    return QpStatus::Optimal;
  }

  void set_active(int id, bool active) {
    ws_.is_active[id] = active;
    if (id < m_) ws_.row_gate[id] = active ? kInf : ws_.row_threshold[id];
  }

  /// c_id of m_id' y >= c_id.
  double rhs(int id) {
    if (id < m_) return ws_.neg_b[id] * ws_.inv_row_norm[id];
    const int i = (id - m_) >> 1;
    return ((id - m_) & 1) != 0 ? -ws_.upper[i] * ws_.sqrt_h[i] : ws_.lower[i] * ws_.sqrt_h[i];
  }

  /// m_id' y - c_id, a distance in scaled space: negative means violated.
  double slack(int id) {
    if (id < m_) {
      double s = p_.b[id];
      for (int i = 0; i < N; ++i) s -= p_.A(id, i) * ws_.y[i] * ws_.inv_sqrt_h[i];
      return s * ws_.inv_row_norm[id];
    }
    const int i = (id - m_) >> 1;
    return ((id - m_) & 1) != 0 ? (ws_.upper[i] - ws_.y[i] * ws_.inv_sqrt_h[i]) * ws_.sqrt_h[i]
                                : (ws_.y[i] * ws_.inv_sqrt_h[i] - ws_.lower[i]) * ws_.sqrt_h[i];
  }

  /// The inactive constraint with the largest violation measured in scaled space (distance
  /// to its hyperplane in the metric of H), among those violated by more than
  /// feasibility_tolerance * (1 + |c|). Rows are evaluated as a'x - b on the caller's data,
  /// and normalised only when positive.
  Violation most_violated() {
    for (int i = 0; i < N; ++i) ws_.x[i] = ws_.y[i] * ws_.inv_sqrt_h[i];
    detail::RowScanInput rows;
    rows.columns = ws_.columns.data();
    rows.stride = static_cast<int>(ws_.columns.outerStride());
    rows.neg_b = ws_.neg_b.data();
    rows.inv_row_norm = ws_.inv_row_norm.data();
    rows.row_gate = ws_.row_gate.data();
    rows.x = ws_.x.data();
    rows.num_variables = N;
    rows.padded_rows = padded_rows();
    const detail::RowScanResult scan = detail::scan_rows(rows);
    Violation result;
    if (!scan.finite) {
      result.finite = false;
      return result;
    }
    double best = scan.score;
    int best_id = scan.row;
    const double tol = options_.feasibility_tolerance;
    for (int i = 0; i < N; ++i) {
      const int lo = m_ + 2 * i;
      const double below = (ws_.lower[i] - ws_.x[i]) * ws_.sqrt_h[i] -
                           tol * (1.0 + std::abs(ws_.lower[i]) * ws_.sqrt_h[i]);
      const double above = (ws_.x[i] - ws_.upper[i]) * ws_.sqrt_h[i] -
                           tol * (1.0 + std::abs(ws_.upper[i]) * ws_.sqrt_h[i]);
      if (below > best && !ws_.is_active[lo]) {
        best = below;
        best_id = lo;
      } else if (above > best && !ws_.is_active[lo + 1]) {
        best = above;
        best_id = lo + 1;
      }
    }
    result.id = best_id;
    return result;
  }

  /// d = J' m_id.
  void compute_d(int id) {
    if (id < m_) {
      const double scale = -ws_.inv_row_norm[id];
      QpWorkspace::Vector normal;
      for (int i = 0; i < N; ++i) normal[i] = p_.A(id, i) * ws_.inv_sqrt_h[i] * scale;
      for (int k = 0; k < N; ++k) {
        double s = 0.0;
        for (int i = 0; i < N; ++i) s += ws_.J(i, k) * normal[i];
        ws_.d[k] = s;
      }
      return;
    }
    const int i = (id - m_) >> 1;
    const double sign = ((id - m_) & 1) != 0 ? -1.0 : 1.0;
    for (int k = 0; k < N; ++k) ws_.d[k] = sign * ws_.J(i, k);
  }

  double null_space_norm2() const {
    double s = 0.0;
    for (int k = ws_.num_active; k < N; ++k) s += ws_.d[k] * ws_.d[k];
    return s;
  }

  /// r = R^-1 d1: how the active multipliers change per unit multiplier of p.
  void compute_r() {
    const int q = ws_.num_active;
    for (int k = q - 1; k >= 0; --k) {
      double s = ws_.d[k];
      for (int j = k + 1; j < q; ++j) s -= ws_.R(k, j) * ws_.r[j];
      ws_.r[k] = s * ws_.inv_R_diagonal[k];
    }
  }

  /// Rotates columns a, b of J by the Givens rotation (c, s).
  void rotate_J(int a, int b, double c, double s) {
    for (int i = 0; i < N; ++i) {
      const double ja = ws_.J(i, a);
      const double jb = ws_.J(i, b);
      ws_.J(i, a) = c * ja + s * jb;
      ws_.J(i, b) = -s * ja + c * jb;
    }
  }

  /// Appends `id` (whose d = J' m_id is current) to the active set.
  void add_constraint(int id) {
    const int q = ws_.num_active;
    for (int k = N - 1; k > q; --k) {
      const double a = ws_.d[k - 1];
      const double b = ws_.d[k];
      if (b == 0.0) continue;
      // |d| <= 1 (unit normal, orthogonal J): no overflow, so no need for hypot.
      const double h = std::sqrt(a * a + b * b);
      const double inv_h = 1.0 / h;
      const double c = a * inv_h;
      const double s = b * inv_h;
      ws_.d[k - 1] = h;
      ws_.d[k] = 0.0;
      rotate_J(k - 1, k, c, s);
    }
    for (int k = 0; k <= q; ++k) ws_.R(k, q) = ws_.d[k];
    ws_.inv_R_diagonal[q] = 1.0 / ws_.d[q];
    ws_.active[q] = static_cast<std::int16_t>(id);
    set_active(id, true);
    ws_.num_active = q + 1;
  }

  /// Removes the k-th active constraint; the multiplier array (including the entry of the
  /// constraint being added, at index q) shifts down with it.
  void drop_constraint(int k) {
    const int q = ws_.num_active;
    set_active(ws_.active[k], false);
    for (int j = k; j < q - 1; ++j) {
      ws_.active[j] = ws_.active[j + 1];
      for (int i = 0; i <= j + 1; ++i) ws_.R(i, j) = ws_.R(i, j + 1);
    }
    for (int j = k; j < q; ++j) ws_.multipliers[j] = ws_.multipliers[j + 1];
    // R is now upper Hessenberg from column k on: restore it with rotations of rows j, j+1.
    for (int j = k; j < q - 1; ++j) {
      const double a = ws_.R(j, j);
      const double b = ws_.R(j + 1, j);
      if (b == 0.0) continue;
      const double h = std::sqrt(a * a + b * b);
      const double inv_h = 1.0 / h;
      const double c = a * inv_h;
      const double s = b * inv_h;
      ws_.R(j, j) = h;
      ws_.R(j + 1, j) = 0.0;
      for (int col = j + 1; col < q - 1; ++col) {
        const double ra = ws_.R(j, col);
        const double rb = ws_.R(j + 1, col);
        ws_.R(j, col) = c * ra + s * rb;
        ws_.R(j + 1, col) = -s * ra + c * rb;
      }
      rotate_J(j, j + 1, c, s);
    }
    for (int j = k; j < q - 1; ++j) ws_.inv_R_diagonal[j] = 1.0 / ws_.R(j, j);
    ws_.num_active = q - 1;
  }

  /// Minimiser of 1/2 y'y + g'y on {m_k' y = c_k, k active} and its multipliers:
  /// with N_A = J1 R,  w = R^-T c_A,  y = J1 w - J2 J2' g,  u = R^-1 (w + J1' g).
  void solve_on_active_set() {
    const int q = ws_.num_active;
    QpWorkspace::Vector e;  // J' g
    for (int k = 0; k < N; ++k) {
      double s = 0.0;
      for (int i = 0; i < N; ++i) s += ws_.J(i, k) * ws_.gradient[i];
      e[k] = s;
    }
    QpWorkspace::Vector w;
    for (int k = 0; k < q; ++k) {
      double s = rhs(ws_.active[k]);
      for (int j = 0; j < k; ++j) s -= ws_.R(j, k) * w[j];
      w[k] = s * ws_.inv_R_diagonal[k];
    }
    for (int i = 0; i < N; ++i) {
      double s = 0.0;
      for (int k = 0; k < q; ++k) s += ws_.J(i, k) * w[k];
      for (int k = q; k < N; ++k) s -= ws_.J(i, k) * e[k];
      ws_.y[i] = s;
    }
    for (int k = q - 1; k >= 0; --k) {
      double s = w[k] + e[k];
      for (int j = k + 1; j < q; ++j) s -= ws_.R(k, j) * ws_.multipliers[j];
      ws_.multipliers[k] = s * ws_.inv_R_diagonal[k];
    }
  }

  QpWorkspace& ws_;
  const QpProblem& p_;
  const int m_;
  const QpSolverOptions& options_;
  bool moved_since_solve_{false};
};

template <int N>
QpStatus run(QpWorkspace& ws, const QpProblem& problem, const QpSolverOptions& options,
             bool try_warm, QpSolution& solution, bool& used_warm) {
  DualActiveSet<N> solver(ws, problem, options);
  const QpStatus loaded = solver.load();
  if (loaded != QpStatus::Optimal) return loaded;
  used_warm = false;
  QpStatus status = QpStatus::IterationLimit;
  if (try_warm) {
    solver.start_warm(ws.previous_active.data(), ws.previous_num_active);
    solution.iterations = 0;
    status = solver.iterate(solution.iterations);
    used_warm = status == QpStatus::Optimal;
  }
  // A warm start that met bad data would meet it again cold.
  if (!used_warm && status != QpStatus::InvalidInput) {
    solver.start_cold();
    if (options.cold_start_rows > 0) solver.add_cold_start_rows(options.cold_start_rows);
    solution.iterations = 0;
    status = solver.iterate(solution.iterations);
  }
  if (status == QpStatus::Optimal) solver.write_solution(solution.x);
  return status;
}

using RunFunction = QpStatus (*)(QpWorkspace&, const QpProblem&, const QpSolverOptions&, bool,
                                 QpSolution&, bool&);
constexpr RunFunction kRunBySize[kQpMaxVariables + 1] = {nullptr, run<1>, run<2>, run<3>, run<4>,
                                                         run<5>,  run<6>, run<7>, run<8>};

}  // namespace

QpSolution QpSolver::solve(const QpProblem& problem) {
  QpSolution solution;
  last_warm_ = false;
  if (!sizes_and_vectors_valid(problem)) {
    solution.status = QpStatus::InvalidInput;
    return solution;
  }
  const int n = problem.num_variables;
  const bool try_warm = options_.warm_start && ws_.previous_num_variables == n &&
                        ws_.previous_num_rows == problem.num_rows && ws_.previous_num_active > 0;
  bool used_warm = false;
  QpStatus status = kRunBySize[n](ws_, problem, options_, try_warm, solution, used_warm);
  if (status == QpStatus::Optimal && !solution.x.head(n).allFinite()) {
    // Cannot happen with validated finite data; kept so that no caller ever sees NaN.
    status = QpStatus::IterationLimit;
  }
  if (status != QpStatus::Optimal) {
    solution.x.setZero();
    solution.status = status;
    reset();
    return solution;
  }
  solution.status = QpStatus::Optimal;
  double objective = 0.0;
  for (int i = 0; i < n; ++i) {
    const double x = solution.x[i];
    objective += 0.5 * problem.hessian_diagonal[i] * x * x + problem.linear_cost[i] * x;
  }
  solution.objective = objective;
  ws_.previous_num_variables = n;
  ws_.previous_num_rows = problem.num_rows;
  ws_.previous_num_active = ws_.num_active;
  for (int k = 0; k < ws_.num_active; ++k) ws_.previous_active[k] = ws_.active[k];
  last_warm_ = used_warm;
  return solution;
}

void QpSolver::reset() {
  ws_.previous_num_active = 0;
  ws_.previous_num_variables = -1;
  ws_.previous_num_rows = -1;
}

int QpSolver::active_set(std::int16_t* ids_out, int capacity) const {
  const int count = ws_.previous_num_active < capacity ? ws_.previous_num_active : capacity;
  for (int k = 0; k < count; ++k) ids_out[k] = ws_.previous_active[k];
  return count;
}

}  // namespace safenav::controller
