// AVX2 + FMA build of the violation scan (this file alone is compiled with -mavx2 -mfma; it is
// only called after qp_row_scan.cpp has checked that the CPU supports both).

#include "controller/qp_row_scan_kernel.hpp"

namespace safenav::controller::detail {

RowScanResult scan_rows_avx2(const RowScanInput& input) { return scan_rows_any(input); }

}  // namespace safenav::controller::detail
