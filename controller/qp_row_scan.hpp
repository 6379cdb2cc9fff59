#pragma once
// The QP solver's violation scan over its general rows (internal to controller/qp_solver).
//
// Each dual iteration evaluates every inactive row at the current point and picks the most
// violated one; at 66 rows that scan is most of an iteration's cost, so it is written as one
// fused, vectorised pass (residual, score and arg-max together) and built twice: for the
// baseline x86-64 instruction set and for AVX2 + FMA, chosen once at run time by what the CPU
// supports. Both builds compute the same scores up to the rounding that FMA changes (one ulp of
// a residual), and both break ties toward the lowest row index.

namespace safenav::controller::detail {

/// Rows prepared by the solver: row j's residual is sum_i columns[i * stride + j] * x[i] +
/// neg_b[j] (= a_j' x - b_j); its score is residual * inv_row_norm[j] - row_gate[j]. Every
/// array is valid up to `padded_rows` (a multiple of kRowScanPadding), with padding rows that
/// have zero columns, zero neg_b and an infinite gate.
struct RowScanInput {
  const double* columns{nullptr};
  int stride{0};
  const double* neg_b{nullptr};
  const double* inv_row_norm{nullptr};
  const double* row_gate{nullptr};
  const double* x{nullptr};
  int num_variables{0};
  int padded_rows{0};
};

struct RowScanResult {
  int row{-1};        ///< row with the largest positive score, lowest index on ties; -1 if none
  double score{0.0};  ///< its score (0 if none)
  bool finite{true};  ///< false if some residual was not finite (bad data or overflow)
};

inline constexpr int kRowScanPadding = 4;

/// The scan, on the best instruction set this CPU offers.
RowScanResult scan_rows(const RowScanInput& input);

/// The baseline build, and whether the AVX2 + FMA build exists and this CPU runs it (for tests
/// that compare the two).
RowScanResult scan_rows_baseline(const RowScanInput& input);
bool row_scan_avx2_available();
RowScanResult scan_rows_avx2(const RowScanInput& input);

}  // namespace safenav::controller::detail
