#pragma once
// Ray tracing kernels of the simulated laser (internal to safenav_maps). Every kernel returns, for
// each ray, the exact distance at which it enters its first blocking cell of the distance field
// (sphere tracing while far from obstacles, a cell-by-cell walk near them), so all kernels agree
// with each other and with a plain grid walk to rounding.

#include <cstddef>
#include <cstdint>

namespace safenav::maps::detail {

/// Where each cell's byte lives in the laser's distance field. The field is tiled, not row-major:
/// 64 x 64-cell pages (4 KiB, row-major over the map) of 8 x 8 lines of 8 x 8 cells (64 bytes,
/// one cache line). A ray, and the fan of neighbouring beams around it, then touches the same
/// lines and pages whichever way it points; row-major, a ray along +x met a new page every row.
struct FieldLayout {
  int width{0};          ///< [cells]
  int height{0};         ///< [cells]
  int pages_per_row{0};  ///< ceil(width / 64)

  static FieldLayout of(int width, int height) { return {width, height, (width + 63) / 64}; }
  /// Bytes of the field (whole pages), plus 3: the vector kernel loads 4 bytes per cell.
  std::size_t bytes() const {
    return static_cast<std::size_t>(pages_per_row) * static_cast<std::size_t>((height + 63) / 64) *
               4096u +
           3u;
  }
  /// Offset of cell (col, row), 0 <= col < width, 0 <= row < height.
  std::size_t offset(int col, int row) const {
    const auto c = static_cast<std::size_t>(col), r = static_cast<std::size_t>(row);
    const std::size_t page = (r >> 6) * static_cast<std::size_t>(pages_per_row) + (c >> 6);
    return (page << 12) | (((r >> 3) & 7u) << 9) | (((c >> 3) & 7u) << 6) | ((r & 7u) << 3) |
           (c & 7u);
  }
};

/// The laser's distance field: per cell, the distance [cells] from its centre to the nearest
/// blocking cell's centre rounded down and capped at 255; 0 = blocking. Laid out by `layout`.
struct TraceField {
  const std::uint8_t* distance{nullptr};
  FieldLayout layout;
};

/// Rays sharing one origin, already clipped to the map: ray k starts at t0[k] <= t1[k] [cells]
/// along the unit direction (ux[k], uy[k]) from (ox, oy) [cells] and its result goes to
/// hit[out[k]]. inv_ux = 1 / ux, or 0 where ux = 0 (likewise inv_uy).
struct RayBatch {
  double ox{0.0}, oy{0.0};
  const double* t0{nullptr};
  const double* t1{nullptr};
  const double* ux{nullptr};
  const double* uy{nullptr};
  const double* inv_ux{nullptr};
  const double* inv_uy{nullptr};
  const std::int32_t* out{nullptr};
  int count{0};
};

/// True if this CPU (and OS) runs the AVX-512 kernel.
bool avx512_tracer_available();

/// Traces every ray of `batch` 16 at a time in AVX-512 lanes, a finished lane taking the next
/// ray; writes hit[out[k]] [cells], +infinity for no blocking cell up to t1. Precondition:
/// avx512_tracer_available() and layout.bytes() < 2^31.
void trace_avx512(const TraceField& field, const RayBatch& batch, double* hit);

}  // namespace safenav::maps::detail
