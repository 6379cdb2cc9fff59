#pragma once
// Ray tracing kernels of the simulated laser (internal to safenav_maps).
//
// A ray enters its first blocking cell at an exact distance; both kernels find it by the same
// rule, step for step. Each step reads the step distance d [cells] of the ray's cell
// (step_distance() below):
//   d = 0        the ray entered a blocking cell: the result is the current distance t;
//   d >= 3       sphere step: t += d - sqrt(2) (no blocking cell is nearer, see laser_trace.cpp);
//   d = 1 or 2   grid walk: into the neighbour whose shared edge the ray crosses first
//                (Amanatides & Woo), t = the exact distance of that edge.
// The scalar kernel runs rays one step at a time, 16 interleaved; the AVX-512 kernel runs 32 in
// vector lanes. They perform the same floating-point operations in the same order (both files
// are compiled without FMA contraction), so they return bit-identical results.

#include <cstddef>
#include <cstdint>
#include <vector>

namespace safenav::maps::detail {

/// Smallest step distance [cells] that sphere-steps (d - sqrt(2) >= 1.59 cells; below, a grid
/// walk advances about as far per step).
inline constexpr int kSphereFrom = 3;

/// The laser's field holds one 32-bit word per 4 x 4-cell block. "Cell distance" below is the
/// distance [cells] from a cell's centre to the nearest blocking cell's centre, rounded down and
/// capped at 255 (0 = blocking).
///   bits  0-15  the block's blocking cells: bit 4 (row & 3) + (col & 3);
///   bits 16-23  per 2 x 2 sub-block s = 2 ((row >> 1) & 1) + ((col >> 1) & 1), at bit 16 + 2 s:
///               the class of its smallest cell distance m (0: m < 3, 1: m < 4, 2: m < 6,
///               3: m >= 6), whose floor kClassFloor[class] <= m;
///   bits 24-31  the block's smallest cell distance.
/// Two bits per cell, so a 4000 x 4000 map's field is 4 MB: a scan is bound by the latency of its
/// reads near walls, where every beam ends, and a byte per cell (16 MB) did not stay in cache.
inline constexpr int kClassFloor[4] = {1, kSphereFrom, 4, 6};

/// Word of a block with no blocking cell and every distance at the cap.
inline constexpr std::uint32_t kOpenBlock = 0xffff0000u;

/// The step distance of cell (col, row) in its block's word: 0 if blocking, else the larger of
/// the block's smallest distance and the floor of the cell's sub-block class, both lower bounds
/// of the cell's own distance (>= 1 for any cell that does not block). In a class-0 sub-block
/// it is 1 or 2: the ray walks.
inline int step_distance(std::uint32_t word, int col, int row) {
  if ((word >> (4 * (row & 3) + (col & 3))) & 1u) return 0;
  const auto cls = (word >> (16 + 2 * (2 * ((row >> 1) & 1) + ((col >> 1) & 1)))) & 3u;
  const int block_min = static_cast<int>(word >> 24);
  return block_min > kClassFloor[cls] ? block_min : kClassFloor[cls];
}

/// Where each block's word lives. The field is tiled, not row-major: 128 x 128-cell pages (4 KiB,
/// row-major over the map) of 8 x 8 lines of 4 x 4 blocks (64 bytes, one cache line: 16 x 16
/// cells). A ray, and the fan of neighbouring beams around it, then touches the same lines and
/// pages whichever way it points.
struct FieldLayout {
  int width{0};          ///< [cells]
  int height{0};         ///< [cells]
  int pages_per_row{0};  ///< ceil(width / 128)

  static FieldLayout of(int width, int height) { return {width, height, (width + 127) / 128}; }
  /// Words of the field (whole pages).
  std::size_t words() const {
    return static_cast<std::size_t>(pages_per_row) *
           static_cast<std::size_t>((height + 127) / 128) * 1024u;
  }
  /// Index of the word of cell (col, row)'s block, 0 <= col < width, 0 <= row < height.
  std::size_t word(int col, int row) const {
    const auto c = static_cast<std::size_t>(col), r = static_cast<std::size_t>(row);
    const std::size_t page = (r >> 7) * static_cast<std::size_t>(pages_per_row) + (c >> 7);
    return (page << 10) | (((r >> 4) & 7u) << 7) | (((c >> 4) & 7u) << 4) | (((r >> 2) & 3u) << 2) |
           ((c >> 2) & 3u);
  }
};

/// The field of a map whose exact distances [cells] from each cell centre to the nearest blocking
/// cell centre are `distance` (row-major, width x height; 0 = blocking).
std::vector<std::uint32_t> make_field(const FieldLayout& layout,
                                      const std::vector<float>& distance);

/// The laser's field (see kClassFloor), laid out by `layout`.
struct TraceField {
  const std::uint32_t* words{nullptr};
  FieldLayout layout;
};

/// The beams of one scan: a fan of directions from one origin.
struct BeamFan {
  double ox{0.0}, oy{0.0};              ///< origin in grid coordinates [cells]
  double cos_yaw{1.0}, sin_yaw{0.0};    ///< the laser's heading in the map frame
  double grid_cos{1.0}, grid_sin{0.0};  ///< the map origin's yaw (map frame -> grid frame)
  double t_max{0.0};                    ///< range limit [cells]
  const double* beam_cos{nullptr};      ///< per beam, cos of its angle in the laser frame
  const double* beam_sin{nullptr};      ///< per beam, sin of its angle in the laser frame
  int count{0};                         ///< beams
};

/// Rays waiting to be traced, structure of arrays: ray k starts at t0[k] <= t1[k] [cells] along
/// the unit grid-frame direction (ux[k], uy[k]) from (ox, oy), and its result goes to
/// hit[out[k]]. inv_ux = 1 / ux, or 0 where ux = 0 (likewise inv_uy).
struct RayQueue {
  explicit RayQueue(int capacity);
  double ox{0.0}, oy{0.0};
  std::vector<double> t0, t1, ux, uy, inv_ux, inv_uy;
  std::vector<std::int32_t> out;
  int count{0};
};

/// False if a laser at (ox, oy) [cells] cannot see the field within t_max [cells], or the point
/// is not finite: the tracers are then not called (their arithmetic assumes finite points).
inline bool field_in_reach(const FieldLayout& layout, double ox, double oy, double t_max) {
  return ox > -t_max && ox < layout.width + t_max && oy > -t_max && oy < layout.height + t_max;
}

/// Clips a ray from (ox, oy) along (ux, uy) to the field and to [0, t_max]; false if nothing of
/// it is inside. Sets *t0, *t1, *inv_ux, *inv_uy as RayQueue stores them.
bool clip_ray(const FieldLayout& layout, double ox, double oy, double ux, double uy, double t_max,
              double* t0, double* t1, double* inv_ux, double* inv_uy);

/// Scalar kernels. queue_rays: each beam's map-frame direction into cos_a[i], sin_a[i], hit[i] =
/// +infinity, and the beams that meet the field into `queue` (none if !field_in_reach). trace:
/// hit[out[k]] [cells] for every queued ray (+infinity: nothing blocks it up to t1).
void queue_rays(const FieldLayout& layout, const BeamFan& fan, double* cos_a, double* sin_a,
                double* hit, RayQueue& queue);
void trace(const TraceField& field, const RayQueue& queue, double* hit);
/// One ray, for LaserSimulator::cast(): the distance [cells] to its first blocking cell.
double trace_one(const TraceField& field, double ox, double oy, double ux, double uy, double t_max);

/// True if this CPU (and OS) runs the AVX-512 kernels.
bool avx512_available();
/// The same as queue_rays / trace, in AVX-512 (same results, bit for bit). Preconditions:
/// avx512_available() and layout.words() < 2^31 (32-bit gather indices).
void queue_rays_avx512(const FieldLayout& layout, const BeamFan& fan, double* cos_a, double* sin_a,
                       double* hit, RayQueue& queue);
void trace_avx512(const TraceField& field, const RayQueue& queue, double* hit);

}  // namespace safenav::maps::detail
