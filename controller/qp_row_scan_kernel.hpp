#pragma once
// The violation-scan kernel, compiled once per instruction set (qp_row_scan.cpp and
// qp_row_scan_avx2.cpp include it with different target flags). Everything here has internal
// linkage and uses only GCC/Clang vector extensions and builtins: an inline function with
// external linkage (Eigen's, the standard library's) compiled with AVX2 in one file could be
// picked by the linker for callers in a baseline file, and fault on a CPU without AVX2.

#include "controller/qp_row_scan.hpp"

namespace safenav::controller::detail {
namespace {

// The kernel lives in registers and never crosses a call boundary, so the ABI note that GCC
// gives for vector arguments wider than the baseline's registers does not apply.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"

// One native vector register: GCC lowers wider generic vectors through memory.
#if defined(__AVX__)
constexpr int kLanes = 4;
#else
constexpr int kLanes = 2;
#endif
static_assert(kRowScanPadding % kLanes == 0);
typedef double Lanes __attribute__((vector_size(kLanes * sizeof(double))));
typedef long long LaneMask __attribute__((vector_size(kLanes * sizeof(double))));

/// mask ? a : b lane by lane, as bit operations (GCC scalarises the vector ?: on doubles).
inline Lanes select(LaneMask mask, Lanes a, Lanes b) {
  return reinterpret_cast<Lanes>((reinterpret_cast<LaneMask>(a) & mask) |
                                 (reinterpret_cast<LaneMask>(b) & ~mask));
}

inline Lanes load_lanes(const double* p) {
  Lanes v;
  __builtin_memcpy(&v, p, sizeof v);
  return v;
}

inline Lanes broadcast(double value) {
  Lanes v;
  for (int l = 0; l < kLanes; ++l) v[l] = value;
  return v;
}

template <int N>
RowScanResult scan_rows_fixed(const RowScanInput& in) {
  Lanes x[N];
  for (int i = 0; i < N; ++i) x[i] = broadcast(in.x[i]);
  Lanes best = broadcast(0.0);  // only positive scores count as violations
  Lanes best_row = broadcast(-1.0);
  Lanes row = {};
  for (int l = 0; l < kLanes; ++l) row[l] = l;
  const Lanes step = broadcast(kLanes);
  // inf - inf and NaN - NaN are NaN, finite - finite is 0: one probe catches bad data.
  Lanes probe = {};
  for (int j = 0; j < in.padded_rows; j += kLanes) {
    Lanes residual = load_lanes(in.neg_b + j);
    for (int i = 0; i < N; ++i) residual += load_lanes(in.columns + i * in.stride + j) * x[i];
    probe += residual - residual;
    const Lanes score = residual * load_lanes(in.inv_row_norm + j) - load_lanes(in.row_gate + j);
    // Strictly greater: each lane keeps its lowest row among equal scores.
    const LaneMask better = score > best;
    best = select(better, score, best);
    best_row = select(better, row, best_row);
    row += step;
  }
  RowScanResult result;
  for (int l = 0; l < kLanes; ++l) {
    if (probe[l] != 0.0) {
      result.finite = false;
      return result;
    }
  }
  for (int l = 0; l < kLanes; ++l) {
    const int r = static_cast<int>(best_row[l]);
    if (r < 0) continue;
    if (best[l] > result.score || (best[l] == result.score && r < result.row)) {
      result.score = best[l];
      result.row = r;
    }
  }
  return result;
}

inline RowScanResult scan_rows_any(const RowScanInput& in) {
  switch (in.num_variables) {
    case 1:
      return scan_rows_fixed<1>(in);
    case 2:
      return scan_rows_fixed<2>(in);
    case 3:
      return scan_rows_fixed<3>(in);
    case 4:
      return scan_rows_fixed<4>(in);
    case 5:
      return scan_rows_fixed<5>(in);
    case 6:
      return scan_rows_fixed<6>(in);
    case 7:
      return scan_rows_fixed<7>(in);
    case 8:
      return scan_rows_fixed<8>(in);
    default:
      return RowScanResult{-1, 0.0, false};
  }
}

#pragma GCC diagnostic pop

}  // namespace
}  // namespace safenav::controller::detail
