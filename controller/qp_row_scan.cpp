// Baseline build of the violation scan and the run-time choice between the builds.

#include "controller/qp_row_scan.hpp"

#include "controller/qp_row_scan_kernel.hpp"

namespace safenav::controller::detail {

RowScanResult scan_rows_baseline(const RowScanInput& input) { return scan_rows_any(input); }

#if SAFENAV_QP_ROW_SCAN_AVX2
bool row_scan_avx2_available() {
  // Decided once: the answer cannot change while the process runs.
  static const bool available = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return available;
}
#else
bool row_scan_avx2_available() { return false; }
RowScanResult scan_rows_avx2(const RowScanInput& input) { return scan_rows_any(input); }
#endif

RowScanResult scan_rows(const RowScanInput& input) {
  return row_scan_avx2_available() ? scan_rows_avx2(input) : scan_rows_baseline(input);
}

}  // namespace safenav::controller::detail
