// The QP's fused violation scan (controller/qp_row_scan) against a plain scalar re-evaluation of
// every row, for both of its builds (baseline and AVX2 + FMA, where the CPU runs it).

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "controller/qp_row_scan.hpp"
#include "test_seed.hpp"

namespace {

using safenav::controller::detail::kRowScanPadding;
using safenav::controller::detail::row_scan_avx2_available;
using safenav::controller::detail::RowScanInput;
using safenav::controller::detail::RowScanResult;
using safenav::controller::detail::scan_rows;
using safenav::controller::detail::scan_rows_avx2;
using safenav::controller::detail::scan_rows_baseline;

constexpr int kStride = 80;
constexpr double kInf = std::numeric_limits<double>::infinity();

/// Rows laid out as the solver lays them out, padded as the scan requires.
struct Rows {
  std::vector<double> columns = std::vector<double>(8 * kStride, 0.0);
  std::vector<double> neg_b = std::vector<double>(kStride, 0.0);
  std::vector<double> inv_norm = std::vector<double>(kStride, 0.0);
  std::vector<double> gate = std::vector<double>(kStride, kInf);
  std::array<double, 8> x{};
  int n{0};
  int m{0};

  RowScanInput input() const {
    const int padded = (m + kRowScanPadding - 1) / kRowScanPadding * kRowScanPadding;
    return {columns.data(), kStride, neg_b.data(), inv_norm.data(), gate.data(),
            x.data(),       n,       padded};
  }
  /// The score of row j, term by term in long double.
  long double score(int j) const {
    long double r = neg_b[static_cast<std::size_t>(j)];
    for (int i = 0; i < n; ++i) r += static_cast<long double>(columns[i * kStride + j]) * x[i];
    return r * inv_norm[static_cast<std::size_t>(j)] - gate[static_cast<std::size_t>(j)];
  }
};

Rows random_rows(std::mt19937& rng) {
  std::uniform_int_distribution<int> variables(1, 8), rows(0, 80), kind(0, 9);
  std::normal_distribution<double> normal;
  Rows r;
  r.n = variables(rng);
  r.m = rows(rng);
  for (int i = 0; i < r.n; ++i) r.x[static_cast<std::size_t>(i)] = normal(rng);
  for (int j = 0; j < r.m; ++j) {
    for (int i = 0; i < r.n; ++i)
      r.columns[static_cast<std::size_t>(i * kStride + j)] = normal(rng);
    r.neg_b[static_cast<std::size_t>(j)] = normal(rng);
    r.inv_norm[static_cast<std::size_t>(j)] = std::abs(normal(rng)) + 0.1;
    const int k = kind(rng);
    // Mostly small tolerances; some rows active (+inf gate) or vacuous (zero inverse norm).
    r.gate[static_cast<std::size_t>(j)] = k == 0 ? kInf : 1e-9;
    if (k == 1) r.inv_norm[static_cast<std::size_t>(j)] = 0.0;
  }
  return r;
}

void expect_agrees_with_reference(const Rows& rows, const RowScanResult& got, const char* build) {
  ASSERT_TRUE(got.finite) << build;
  long double best = 0.0L;
  int best_row = -1;
  for (int j = 0; j < rows.m; ++j) {
    const long double s = rows.score(j);
    if (s > best) {
      best = s;
      best_row = j;
    }
  }
  if (best_row < 0) {
    // Nothing is violated by more than rounding can decide.
    EXPECT_TRUE(got.row < 0 || rows.score(got.row) > -1e-12L) << build << " row " << got.row;
    return;
  }
  ASSERT_GE(got.row, 0) << build << ": missed row " << best_row << " (score "
                        << static_cast<double>(best) << ")";
  ASSERT_LT(got.row, rows.m) << build;
  // FMA and summation order move a score by rounding only: the pick is the maximum up to that.
  EXPECT_NEAR(static_cast<double>(rows.score(got.row)), static_cast<double>(best), 1e-12)
      << build << ": picked " << got.row << ", reference " << best_row;
  EXPECT_NEAR(got.score, static_cast<double>(rows.score(got.row)), 1e-12) << build;
}

TEST(QpRowScan, BothBuildsPickTheMostViolatedRowOfRandomRows) {
  std::mt19937 rng(test_seed());
  for (int trial = 0; trial < 20000; ++trial) {
    const Rows rows = random_rows(rng);
    expect_agrees_with_reference(rows, scan_rows_baseline(rows.input()), "baseline");
    expect_agrees_with_reference(rows, scan_rows(rows.input()), "dispatched");
    if (row_scan_avx2_available()) {
      expect_agrees_with_reference(rows, scan_rows_avx2(rows.input()), "avx2");
    }
    if (HasFailure()) FAIL() << "trial " << trial << " n " << rows.n << " m " << rows.m;
  }
}

TEST(QpRowScan, TiesGoToTheLowestRowInEveryLane) {
  Rows rows;
  rows.n = 1;
  rows.m = 11;
  rows.x[0] = 1.0;
  for (int j = 0; j < rows.m; ++j) {
    rows.columns[static_cast<std::size_t>(j)] = 2.0;
    rows.inv_norm[static_cast<std::size_t>(j)] = 1.0;
    rows.gate[static_cast<std::size_t>(j)] = 0.0;
  }
  rows.gate[0] = kInf;  // active: rows 1 .. 10 tie at score 2
  for (const RowScanResult r : {scan_rows_baseline(rows.input()), scan_rows(rows.input())}) {
    EXPECT_EQ(r.row, 1);
    EXPECT_EQ(r.score, 2.0);
  }
}

TEST(QpRowScan, NoRowsOrOnlySatisfiedRowsPickNothing) {
  Rows rows;
  rows.n = 2;
  EXPECT_EQ(scan_rows(rows.input()).row, -1);
  rows.m = 6;
  for (int j = 0; j < rows.m; ++j) {
    rows.neg_b[static_cast<std::size_t>(j)] = -1.0;  // a'x - b = -1 at x = 0: satisfied
    rows.inv_norm[static_cast<std::size_t>(j)] = 1.0;
    rows.gate[static_cast<std::size_t>(j)] = 1e-9;
  }
  const RowScanResult r = scan_rows(rows.input());
  EXPECT_TRUE(r.finite);
  EXPECT_EQ(r.row, -1);
  EXPECT_EQ(r.score, 0.0);
}

TEST(QpRowScan, NonFiniteDataIsReportedByEveryBuild) {
  for (const double bad : {std::nan(""), kInf, -kInf}) {
    for (int where = 0; where < 2; ++where) {
      Rows rows;
      rows.n = 3;
      rows.m = 7;
      for (int j = 0; j < rows.m; ++j) rows.inv_norm[static_cast<std::size_t>(j)] = 1.0;
      if (where == 0) {
        rows.columns[static_cast<std::size_t>(2 * kStride + 5)] = bad;
        rows.x[2] = 1.0;
      } else {
        rows.neg_b[6] = bad;
      }
      EXPECT_FALSE(scan_rows_baseline(rows.input()).finite) << bad << " at " << where;
      EXPECT_FALSE(scan_rows(rows.input()).finite) << bad << " at " << where;
    }
  }
}

}  // namespace
