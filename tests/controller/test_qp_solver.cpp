// Small QPs whose solutions are derived by hand (in the comments), the input checks, the
// warm start, and seeded random problems checked by the independent KKT checker.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "controller/qp_solver.hpp"
#include "tests/controller/qp_kkt.hpp"

namespace safenav::controller {
namespace {

using testing::check_kkt;
using ::testing::HasSubstr;

QpProblem make_problem(int n, int m) {
  QpProblem p;
  p.num_variables = n;
  p.num_rows = m;
  return p;
}

void add_row(QpProblem& p, int row, std::initializer_list<double> a, double b) {
  int i = 0;
  for (double v : a) p.A(row, i++) = v;
  p.b[row] = b;
}

void expect_solution(const QpSolution& s, std::initializer_list<double> x, double objective) {
  ASSERT_EQ(s.status, QpStatus::Optimal) << to_string(s.status);
  int i = 0;
  for (double v : x) {
    EXPECT_NEAR(s.x[i], v, 1e-12) << "x[" << i << "]";
    ++i;
  }
  EXPECT_NEAR(s.objective, objective, 1e-12);
}

TEST(QpStatusNames, AreTheEnumeratorNames) {
  EXPECT_STREQ(to_string(QpStatus::Optimal), "Optimal");
  EXPECT_STREQ(to_string(QpStatus::Infeasible), "Infeasible");
  EXPECT_STREQ(to_string(QpStatus::IterationLimit), "IterationLimit");
  EXPECT_STREQ(to_string(QpStatus::InvalidInput), "InvalidInput");
}

TEST(QpSolverExact, UnconstrainedIsMinusFOverH) {
  // x = -f / h = (1, -2);  objective = 1/2 (2 + 16) - 2 - 16 = -9.
  QpProblem p = make_problem(2, 0);
  p.hessian_diagonal.head(2) << 2.0, 4.0;
  p.linear_cost.head(2) << -2.0, 8.0;
  QpSolver solver;
  const QpSolution s = solver.solve(p);
  expect_solution(s, {1.0, -2.0}, -9.0);
  EXPECT_EQ(s.iterations, 0);
}

TEST(QpSolverExact, OneActiveRowWithUnequalCurvature) {
  // min 1/2 (x1^2 + 3 x2^2)  s.t.  x1 + x2 >= 2:  x1 = l, 3 x2 = l, so x1 = 3 x2, x2 = 1/2.
  // x = (3/2, 1/2), objective = 1/2 (9/4 + 3/4) = 3/2.
  QpProblem p = make_problem(2, 1);
  p.hessian_diagonal.head(2) << 1.0, 3.0;
  add_row(p, 0, {-1.0, -1.0}, -2.0);
  QpSolver solver;
  expect_solution(solver.solve(p), {1.5, 0.5}, 1.5);
}

TEST(QpSolverExact, InactiveRowIsIgnored) {
  // Same as above with the row relaxed to x1 + x2 >= -2: the free optimum x = 0 satisfies it.
  QpProblem p = make_problem(2, 1);
  p.hessian_diagonal.head(2) << 1.0, 3.0;
  add_row(p, 0, {-1.0, -1.0}, 2.0);
  QpSolver solver;
  expect_solution(solver.solve(p), {0.0, 0.0}, 0.0);
}

TEST(QpSolverExact, DuplicateAndScaledRowsGiveTheSameOptimum) {
  // The row of OneActiveRowWithUnequalCurvature three times, once scaled by 2 and once by
  // 1e-3: the optimum does not change.
  QpProblem p = make_problem(2, 4);
  p.hessian_diagonal.head(2) << 1.0, 3.0;
  add_row(p, 0, {-1.0, -1.0}, -2.0);
  add_row(p, 1, {-1.0, -1.0}, -2.0);
  add_row(p, 2, {-2.0, -2.0}, -4.0);
  add_row(p, 3, {-1e-3, -1e-3}, -2e-3);
  QpSolver solver;
  expect_solution(solver.solve(p), {1.5, 0.5}, 1.5);
}

TEST(QpSolverExact, DegenerateVertexWithMoreActiveConstraintsThanVariables) {
  // min 1/2 |x - (2, 2)|^2 s.t. x1 <= 1 (row), x2 <= 1 (bound), x1 + x2 <= 2 (row), and
  // x1 - x2 <= 0 (row): all four are active at the optimum (1, 1); objective = 1 - 4 = -3.
  QpProblem p = make_problem(2, 3);
  p.linear_cost.head(2) << -2.0, -2.0;
  p.upper_bound[1] = 1.0;
  add_row(p, 0, {1.0, 0.0}, 1.0);
  add_row(p, 1, {1.0, 1.0}, 2.0);
  add_row(p, 2, {1.0, -1.0}, 0.0);
  QpSolver solver;
  const QpSolution s = solver.solve(p);
  expect_solution(s, {1.0, 1.0}, -3.0);
  EXPECT_LE(check_kkt(p, s.x).max(), 1e-12);
}

TEST(QpSolverExact, BoxOnlyClampsTheFreeOptimum) {
  // Free optimum (5, -5, 0.3) clamped to the box [-1, 1]^3: (1, -1, 0.3);
  // objective = 1/2 (1 + 1 + 0.09) - 5 - 5 - 0.09 = -9.045.
  QpProblem p = make_problem(3, 0);
  p.linear_cost.head(3) << -5.0, 5.0, -0.3;
  p.lower_bound.head(3).setConstant(-1.0);
  p.upper_bound.head(3).setConstant(1.0);
  QpSolver solver;
  expect_solution(solver.solve(p), {1.0, -1.0, 0.3}, -9.045);
}

TEST(QpSolverExact, EqualBoundsFixTheVariable) {
  // lower = upper = 0.25 on x1; x2 is free with optimum 1: objective 1/2 0.0625 - 1/2.
  QpProblem p = make_problem(2, 0);
  p.linear_cost.head(2) << 0.0, -1.0;
  p.lower_bound[0] = p.upper_bound[0] = 0.25;
  QpSolver solver;
  expect_solution(solver.solve(p), {0.25, 1.0}, 0.03125 - 0.5);
}

TEST(QpSolverExact, TinyCurvatureVariableRestsOnItsBound) {
  // The controller's alpha: h = 1e-6, f = 10, alpha in [0.1, 10]. The free optimum is -1e7,
  // so alpha = 0.1; objective = 1/2 1e-6 0.01 + 1.
  QpProblem p = make_problem(1, 0);
  p.hessian_diagonal[0] = 1e-6;
  p.linear_cost[0] = 10.0;
  p.lower_bound[0] = 0.1;
  p.upper_bound[0] = 10.0;
  QpSolver solver;
  expect_solution(solver.solve(p), {0.1}, 0.5e-8 + 1.0);
}

TEST(QpSolverExact, InfinityMeansNoBound) {
  QpProblem p = make_problem(1, 0);
  p.linear_cost[0] = -3.0;
  p.lower_bound[0] = -std::numeric_limits<double>::infinity();
  p.upper_bound[0] = 2.0 * kQpInfinity;
  QpSolver solver;
  expect_solution(solver.solve(p), {3.0}, -4.5);
}

TEST(QpSolverInfeasible, ContradictoryPairOfRows) {
  // x1 <= -1 and x1 >= 1.
  QpProblem p = make_problem(2, 2);
  add_row(p, 0, {1.0, 0.0}, -1.0);
  add_row(p, 1, {-1.0, 0.0}, -1.0);
  QpSolver solver;
  const QpSolution s = solver.solve(p);
  EXPECT_EQ(s.status, QpStatus::Infeasible);
  EXPECT_TRUE(s.x.isZero());
}

TEST(QpSolverInfeasible, RowOutsideTheBox) {
  // x1 + x2 >= 5 with x in [0, 1]^2.
  QpProblem p = make_problem(2, 1);
  p.lower_bound.head(2).setZero();
  p.upper_bound.head(2).setOnes();
  add_row(p, 0, {-1.0, -1.0}, -5.0);
  QpSolver solver;
  EXPECT_EQ(solver.solve(p).status, QpStatus::Infeasible);
}

TEST(QpSolverInfeasible, ZeroRowWithNegativeRightHandSide) {
  QpProblem p = make_problem(2, 1);
  add_row(p, 0, {0.0, 0.0}, -1e-3);
  QpSolver solver;
  EXPECT_EQ(solver.solve(p).status, QpStatus::Infeasible);
  add_row(p, 0, {0.0, 0.0}, 0.0);  // 0 <= 0 holds: the row is vacuous
  expect_solution(solver.solve(p), {0.0, 0.0}, 0.0);
}

TEST(QpSolverInfeasible, ThreeRowsEachPairFeasible) {
  // x1 >= 1, x2 >= 1, x1 + x2 <= 1.5: every pair is feasible, the triple is not.
  QpProblem p = make_problem(2, 3);
  add_row(p, 0, {-1.0, 0.0}, -1.0);
  add_row(p, 1, {0.0, -1.0}, -1.0);
  add_row(p, 2, {1.0, 1.0}, 1.5);
  QpSolver solver;
  EXPECT_EQ(solver.solve(p).status, QpStatus::Infeasible);
}

class QpSolverInvalid : public ::testing::Test {
 protected:
  void expect_invalid(const QpProblem& p) {
    const QpSolution s = solver_.solve(p);
    EXPECT_EQ(s.status, QpStatus::InvalidInput);
    EXPECT_TRUE(s.x.allFinite());
    EXPECT_TRUE(s.x.isZero());
    EXPECT_THAT(to_string(s.status), HasSubstr("Invalid"));
  }
  QpProblem valid_ = [] {
    QpProblem p = make_problem(2, 1);
    add_row(p, 0, {1.0, 1.0}, 1.0);
    return p;
  }();
  QpSolver solver_;
};

TEST_F(QpSolverInvalid, SizesOutOfRange) {
  for (int n : {0, -1, kQpMaxVariables + 1}) {
    QpProblem p = valid_;
    p.num_variables = n;
    expect_invalid(p);
  }
  for (int m : {-1, kQpMaxRows + 1}) {
    QpProblem p = valid_;
    p.num_rows = m;
    expect_invalid(p);
  }
}

TEST_F(QpSolverInvalid, NonFiniteData) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (double bad : {nan, inf, -inf}) {
    QpProblem p = valid_;
    p.A(0, 1) = bad;
    expect_invalid(p);
    p = valid_;
    p.b[0] = bad;
    expect_invalid(p);
    p = valid_;
    p.linear_cost[0] = bad;
    expect_invalid(p);
    p = valid_;
    p.hessian_diagonal[1] = bad;
    expect_invalid(p);
  }
  QpProblem p = valid_;
  p.lower_bound[0] = nan;
  expect_invalid(p);
  p = valid_;
  p.upper_bound[1] = nan;
  expect_invalid(p);
}

TEST_F(QpSolverInvalid, NonPositiveCurvature) {
  for (double h : {0.0, -1.0, -0.0}) {
    QpProblem p = valid_;
    p.hessian_diagonal[0] = h;
    expect_invalid(p);
  }
}

TEST_F(QpSolverInvalid, LowerAboveUpperOrUnreachableBounds) {
  QpProblem p = valid_;
  p.lower_bound[0] = 1.0;
  p.upper_bound[0] = 0.5;
  expect_invalid(p);
  p = valid_;
  p.lower_bound[1] = kQpInfinity;  // a lower bound at +infinity cannot be met
  expect_invalid(p);
  p = valid_;
  p.upper_bound[1] = -std::numeric_limits<double>::infinity();
  expect_invalid(p);
}

TEST_F(QpSolverInvalid, EntriesBeyondTheSizesAreNotRead) {
  QpProblem p = valid_;
  p.A(1, 0) = std::numeric_limits<double>::quiet_NaN();
  p.hessian_diagonal[2] = -1.0;
  p.linear_cost[3] = std::numeric_limits<double>::quiet_NaN();
  const QpSolution s = solver_.solve(p);
  // min 1/2 |x|^2 s.t. x1 + x2 <= 1: x = 0.
  expect_solution(s, {0.0, 0.0}, 0.0);
}

TEST(QpSolverLimits, IterationLimitIsReported) {
  // Two rows x1 <= 1 and x2 >= -1 both bind the free optimum (5, -5): two additions; allow one.
  QpSolverOptions options;
  options.max_iterations = 1;
  QpSolver solver(options);
  QpProblem p = make_problem(2, 2);
  p.linear_cost.head(2) << -5.0, 5.0;
  add_row(p, 0, {1.0, 0.0}, 1.0);
  add_row(p, 1, {0.0, -1.0}, 1.0);
  const QpSolution s = solver.solve(p);
  EXPECT_EQ(s.status, QpStatus::IterationLimit);
  EXPECT_TRUE(s.x.isZero());
  QpSolver unlimited;
  const QpSolution u = unlimited.solve(p);
  expect_solution(u, {1.0, -1.0}, 1.0 - 10.0);
  EXPECT_EQ(u.iterations, 2);
}

TEST(QpSolverLimits, FullCapacityProblem) {
  // 8 variables, 80 rows x_i <= 1 + k/100 (rows repeat each coordinate 10 times with
  // growing slack), free optimum x = 2: the tightest copy, b = 1, binds each coordinate.
  QpProblem p = make_problem(kQpMaxVariables, kQpMaxRows);
  p.linear_cost.head(kQpMaxVariables).setConstant(-2.0);
  for (int j = 0; j < kQpMaxRows; ++j) {
    p.A(j, j % kQpMaxVariables) = 1.0;
    p.b[j] = 1.0 + (kQpMaxRows - 1 - j) / 100.0 / kQpMaxVariables;
  }
  QpSolver solver;
  const QpSolution s = solver.solve(p);
  ASSERT_EQ(s.status, QpStatus::Optimal);
  for (int i = 0; i < kQpMaxVariables; ++i) {
    EXPECT_NEAR(s.x[i], p.b[kQpMaxRows - kQpMaxVariables + i], 1e-12);
  }
  EXPECT_LE(check_kkt(p, s.x).max(), 1e-12);
}

TEST(QpSolverWarmStart, ReplaysTheActiveSetAndMatchesCold) {
  QpProblem p = make_problem(2, 1);
  p.hessian_diagonal.head(2) << 1.0, 3.0;
  add_row(p, 0, {-1.0, -1.0}, -2.0);
  QpSolver solver;
  expect_solution(solver.solve(p), {1.5, 0.5}, 1.5);
  EXPECT_FALSE(solver.last_solve_was_warm());
  std::int16_t ids[kQpMaxVariables];
  ASSERT_EQ(solver.active_set(ids, kQpMaxVariables), 1);
  EXPECT_EQ(ids[0], 0);
  // Same active set, new right-hand side: x1 + x2 >= 4 gives twice the solution, 4x objective.
  p.b[0] = -4.0;
  const QpSolution warm = solver.solve(p);
  EXPECT_TRUE(solver.last_solve_was_warm());
  EXPECT_EQ(warm.iterations, 0);
  expect_solution(warm, {3.0, 1.0}, 6.0);
  // The row turns inactive: the warm start drops it (negative multiplier) and finds x = 0.
  p.b[0] = 1.0;
  expect_solution(solver.solve(p), {0.0, 0.0}, 0.0);
  // A size change forces a cold start; so does reset().
  // (An empty previous active set is the cold start.)
  p.b[0] = -4.0;
  solver.solve(p);
  EXPECT_FALSE(solver.last_solve_was_warm());
  solver.solve(p);
  ASSERT_TRUE(solver.last_solve_was_warm());
  p.num_rows = 2;
  add_row(p, 1, {0.0, 0.0}, 1.0);
  expect_solution(solver.solve(p), {3.0, 1.0}, 6.0);
  EXPECT_FALSE(solver.last_solve_was_warm());
  solver.reset();
  solver.solve(p);
  EXPECT_FALSE(solver.last_solve_was_warm());
}

TEST(QpSolverWarmStart, FallsBackToColdWhenTheProblemBecomesInfeasibleAndRecovers) {
  QpProblem p = make_problem(2, 2);
  add_row(p, 0, {1.0, 0.0}, -1.0);
  add_row(p, 1, {-1.0, 0.0}, 3.0);  // x1 >= -3: with x1 <= -1 feasible
  QpSolver solver;
  expect_solution(solver.solve(p), {-1.0, 0.0}, 0.5);
  p.b[1] = -1.0;  // x1 >= 1: contradicts x1 <= -1
  EXPECT_EQ(solver.solve(p).status, QpStatus::Infeasible);
  p.b[1] = 3.0;
  const QpSolution s = solver.solve(p);
  EXPECT_FALSE(solver.last_solve_was_warm());  // the failure reset the warm start
  expect_solution(s, {-1.0, 0.0}, 0.5);
}

TEST(QpSolverColdStartRows, AHintedRowTheOptimumDoesNotNeedIsDropped) {
  // min 1/2 |x|^2  s.t.  x1 >= 1 (row 0),  x1 + x2 >= 3 (row 1). Both are violated at x = 0.
  // With both active: x = (1, 2) and x = u0 (1, 0) + u1 (1, 1) gives u1 = 2, u0 = -1 < 0, so
  // row 0 must go; on row 1 alone x = (1.5, 1.5) (objective 2.25), which keeps x1 >= 1.
  QpProblem p = make_problem(2, 2);
  add_row(p, 0, {-1.0, 0.0}, -1.0);
  add_row(p, 1, {-1.0, -1.0}, -3.0);
  QpSolver solver(QpSolverOptions{.cold_start_rows = 2});
  const QpSolution s = solver.solve(p);
  expect_solution(s, {1.5, 1.5}, 2.25);
  EXPECT_EQ(s.iterations, 0);  // the settled hint is already optimal: no dual step
  std::int16_t ids[kQpMaxVariables];
  ASSERT_EQ(solver.active_set(ids, kQpMaxVariables), 1);
  EXPECT_EQ(ids[0], 1);
  // The plain dual method reaches the same optimum by dual steps.
  const QpSolution plain = QpSolver().solve(p);
  expect_solution(plain, {1.5, 1.5}, 2.25);
  EXPECT_GT(plain.iterations, 0);
}

TEST(QpSolverColdStartRows, SatisfiedDependentAndMissingRowsAreSkipped) {
  // min 1/2 |x|^2 + x2  s.t.  x1 >= 1 (row 0, violated at the start),  2 x1 >= 2 (row 1, the
  // same constraint: dependent),  x2 <= 5 (row 2, satisfied).  Optimum (1, -1), objective 0.
  QpProblem p = make_problem(2, 3);
  p.linear_cost.head(2) << 0.0, 1.0;
  add_row(p, 0, {-1.0, 0.0}, -1.0);
  add_row(p, 1, {-2.0, 0.0}, -2.0);
  add_row(p, 2, {0.0, 1.0}, 5.0);
  for (int rows : {-1, 0, 1, 2, 3, kQpMaxRows}) {
    QpSolver solver(QpSolverOptions{.cold_start_rows = rows});
    const QpSolution s = solver.solve(p);
    expect_solution(s, {1.0, -1.0}, 0.0);
    std::int16_t ids[kQpMaxVariables];
    EXPECT_EQ(solver.active_set(ids, kQpMaxVariables), 1) << "cold_start_rows " << rows;
    EXPECT_EQ(s.iterations, rows >= 1 ? 0 : 1) << "cold_start_rows " << rows;
  }
}

/// Random strictly convex QPs, feasible by construction (b = A x0 + s with s >= 0 and x0 in
/// the box); half of them are warm-started from a perturbed neighbour.
TEST(QpSolverRandom, KktHoldsOnFeasibleProblems) {
  const unsigned seed = 20261214u;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  std::uniform_int_distribution<int> n_dist(1, kQpMaxVariables);
  std::uniform_int_distribution<int> m_dist(0, kQpMaxRows);
  QpSolver warm_solver;
  for (int trial = 0; trial < 3000; ++trial) {
    const int n = n_dist(rng);
    const int m = m_dist(rng);
    QpProblem p = make_problem(n, m);
    Eigen::VectorXd x0(n);
    for (int i = 0; i < n; ++i) {
      p.hessian_diagonal[i] = std::pow(10.0, 3.0 * uni(rng));
      p.linear_cost[i] = 10.0 * uni(rng);
      x0[i] = uni(rng);
      if (uni(rng) > -0.3) {
        p.lower_bound[i] = x0[i] - 0.5 * (1.0 + uni(rng));
        p.upper_bound[i] = x0[i] + 0.5 * (1.0 + uni(rng));
      }
    }
    for (int j = 0; j < m; ++j) {
      for (int i = 0; i < n; ++i) p.A(j, i) = uni(rng) > 0.2 ? uni(rng) : 0.0;
      p.b[j] = p.A.row(j).head(n).dot(x0.transpose()) + 0.2 * (1.0 + uni(rng));
    }
    QpSolver cold;
    const QpSolution s = cold.solve(p);
    ASSERT_EQ(s.status, QpStatus::Optimal) << "seed " << seed << " trial " << trial;
    ASSERT_LE(check_kkt(p, s.x, 1e-9).max(), 1e-9) << "seed " << seed << " trial " << trial;
    // Any count of rows made active first gives the same optimum.
    const int hinted = std::uniform_int_distribution<int>(0, m + 2)(rng);
    const QpSolution h = QpSolver(QpSolverOptions{.cold_start_rows = hinted}).solve(p);
    ASSERT_EQ(h.status, QpStatus::Optimal) << "seed " << seed << " trial " << trial;
    ASSERT_LE((h.x - s.x).cwiseAbs().maxCoeff(), 1e-9)
        << "seed " << seed << " trial " << trial << " cold_start_rows " << hinted;
    const QpSolution w = warm_solver.solve(p);
    ASSERT_EQ(w.status, QpStatus::Optimal) << "seed " << seed << " trial " << trial;
    ASSERT_LE((w.x - s.x).cwiseAbs().maxCoeff(), 1e-9) << "seed " << seed << " trial " << trial;
    // Perturb and re-solve warm: the neighbour's active set is a good but imperfect guess.
    for (int j = 0; j < m; ++j) p.b[j] += 0.05 * uni(rng) + 0.05;
    const QpSolution w2 = warm_solver.solve(p);
    const QpSolution c2 = QpSolver().solve(p);
    ASSERT_EQ(w2.status, c2.status) << "seed " << seed << " trial " << trial;
    if (c2.status == QpStatus::Optimal) {
      ASSERT_LE((w2.x - c2.x).cwiseAbs().maxCoeff(), 1e-9) << "seed " << seed << " trial " << trial;
    }
  }
}

}  // namespace
}  // namespace safenav::controller
