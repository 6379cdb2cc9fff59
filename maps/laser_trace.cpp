// The scalar ray tracing kernel (the rule is in laser_trace.hpp) and the field it reads.
//
// Why a sphere step cannot skip a blocking cell: the step distance d of the ray's cell c is at
// most c's cell distance, the distance from c's centre to the nearest blocking cell's centre,
// rounded down. The ray's point p lies within sqrt(2)/2 of c's centre and every point of a
// blocking cell within sqrt(2)/2 of that cell's centre, so no blocking point is nearer to p than
// d - sqrt(2). From d = 3 on that is a step of at least 1.59 cells, longer than a grid walk's
// step on average; below, the ray walks the grid.

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <utility>

#include "maps/laser_trace.hpp"

namespace safenav::maps::detail {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Ray {
  double ux, uy, inv_ux, inv_uy;
  double t;   ///< current distance along the ray [cells]
  double t1;  ///< end of the ray [cells]
  int col, row;
  bool active;
};

/// Cell index along one axis of the point o + t u, clamped to [0, max]: rays start on the
/// field's edge up to rounding, where truncation is floor. Clamped before the conversion, which
/// is undefined for values out of int's range.
int cell_of(double o, double t, double u, int max) {
  return static_cast<int>(std::clamp(o + t * u, 0.0, static_cast<double>(max)));
}

Ray start(const FieldLayout& layout, double ox, double oy, double ux, double uy, double inv_ux,
          double inv_uy, double t0, double t1) {
  return Ray{ux,
             uy,
             inv_ux,
             inv_uy,
             t0,
             t1,
             cell_of(ox, t0, ux, layout.width - 1),
             cell_of(oy, t0, uy, layout.height - 1),
             true};
}

/// One step of the rule; returns the result when the ray ends (clears ray.active).
double step(const TraceField& f, double ox, double oy, Ray& ray) {
  const int d = step_distance(f.words[f.layout.word(ray.col, ray.row)], ray.col, ray.row);
  if (d == 0) {
    ray.active = false;
    return ray.t;
  }
  if (d >= kSphereFrom) {
    ray.t = ray.t + (static_cast<double>(d) - std::numbers::sqrt2);
    ray.col = cell_of(ox, ray.t, ray.ux, f.layout.width - 1);
    ray.row = cell_of(oy, ray.t, ray.uy, f.layout.height - 1);
  } else {
    // The edges ahead, from the origin (not accumulated), so each is exact to rounding.
    const double nx =
        ray.ux == 0.0 ? kInf : ((ray.ux > 0.0 ? ray.col + 1 : ray.col) - ox) * ray.inv_ux;
    const double ny =
        ray.uy == 0.0 ? kInf : ((ray.uy > 0.0 ? ray.row + 1 : ray.row) - oy) * ray.inv_uy;
    if (nx < ny) {
      ray.col += ray.ux > 0.0 ? 1 : -1;
      ray.t = nx;
    } else {
      ray.row += ray.uy > 0.0 ? 1 : -1;
      ray.t = ny;
    }
    if (ray.col < 0 || ray.row < 0 || ray.col >= f.layout.width || ray.row >= f.layout.height) {
      ray.active = false;
      return kInf;
    }
  }
  if (ray.t > ray.t1) ray.active = false;
  return kInf;
}

}  // namespace

std::vector<std::uint32_t> make_field(const FieldLayout& layout,
                                      const std::vector<float>& distance) {
  std::vector<std::uint32_t> words(layout.words(), kOpenBlock);
  for (int row = 0; row < layout.height; ++row) {
    for (int col = 0; col < layout.width; ++col) {
      const float exact =
          distance[static_cast<std::size_t>(row) * static_cast<std::size_t>(layout.width) +
                   static_cast<std::size_t>(col)];
      const auto d = static_cast<std::uint32_t>(std::min(255.0f, std::floor(exact)));
      std::uint32_t& w = words[layout.word(col, row)];
      if (d == 0) w |= 1u << (4 * (row & 3) + (col & 3));
      std::uint32_t cls = 3;
      while (cls > 0 && d < static_cast<std::uint32_t>(kClassFloor[cls])) --cls;
      const int shift = 16 + 2 * (2 * ((row >> 1) & 1) + ((col >> 1) & 1));
      if (cls < ((w >> shift) & 3u)) w = (w & ~(3u << shift)) | (cls << shift);
      if (d < (w >> 24)) w = (w & 0x00ffffffu) | (d << 24);
    }
  }
  return words;
}

RayQueue::RayQueue(int capacity) {
  const auto n = static_cast<std::size_t>(capacity);
  for (auto* v : {&t0, &t1, &ux, &uy, &inv_ux, &inv_uy}) v->resize(n);
  out.resize(n);
}

bool clip_ray(const FieldLayout& layout, double ox, double oy, double ux, double uy, double t_max,
              double* t0, double* t1, double* inv_ux, double* inv_uy) {
  // One division per axis, reused by every grid walk of the ray.
  *inv_ux = ux != 0.0 ? 1.0 / ux : 0.0;
  *inv_uy = uy != 0.0 ? 1.0 / uy : 0.0;
  *t0 = 0.0;
  *t1 = t_max;
  auto clip = [&](double o, double u, double inv, double hi) {
    if (u == 0.0) return o >= 0.0 && o < hi;
    const double a = (0.0 - o) * inv;
    const double b = (hi - o) * inv;
    *t0 = std::max(*t0, std::min(a, b));
    *t1 = std::min(*t1, std::max(a, b));
    return true;
  };
  const bool x = clip(ox, ux, *inv_ux, layout.width);
  const bool y = clip(oy, uy, *inv_uy, layout.height);
  return x && y && *t0 <= *t1;
}

void queue_rays(const FieldLayout& layout, const BeamFan& fan, double* cos_a, double* sin_a,
                double* hit, RayQueue& queue) {
  queue.ox = fan.ox;
  queue.oy = fan.oy;
  const bool in_reach = field_in_reach(layout, fan.ox, fan.oy, fan.t_max);
  int queued = 0;
  for (int i = 0; i < fan.count; ++i) {
    cos_a[i] = fan.cos_yaw * fan.beam_cos[i] - fan.sin_yaw * fan.beam_sin[i];
    sin_a[i] = fan.sin_yaw * fan.beam_cos[i] + fan.cos_yaw * fan.beam_sin[i];
    hit[i] = kInf;
    if (!in_reach) continue;
    // The same direction in the grid frame (rotated by -origin.yaw).
    const double ux = fan.grid_cos * cos_a[i] + fan.grid_sin * sin_a[i];
    const double uy = fan.grid_cos * sin_a[i] - fan.grid_sin * cos_a[i];
    const auto q = static_cast<std::size_t>(queued);
    if (!clip_ray(layout, fan.ox, fan.oy, ux, uy, fan.t_max, &queue.t0[q], &queue.t1[q],
                  &queue.inv_ux[q], &queue.inv_uy[q])) {
      continue;
    }
    queue.ux[q] = ux;
    queue.uy[q] = uy;
    queue.out[q] = i;
    ++queued;
  }
  queue.count = queued;
}

void trace(const TraceField& field, const RayQueue& q, double* hit) {
  // Rays are traced in batches, interleaved step by step: one ray's steps form a chain of
  // dependent memory loads, and interleaving lets the CPU overlap several chains.
  constexpr int kBatch = 16;
  Ray rays[kBatch];
  for (int first = 0; first < q.count; first += kBatch) {
    const int n = std::min(kBatch, q.count - first);
    for (int k = 0; k < n; ++k) {
      const auto r = static_cast<std::size_t>(first + k);
      rays[k] = start(field.layout, q.ox, q.oy, q.ux[r], q.uy[r], q.inv_ux[r], q.inv_uy[r], q.t0[r],
                      q.t1[r]);
    }
    for (bool any = true; any;) {
      any = false;
      for (int k = 0; k < n; ++k) {
        if (!rays[k].active) continue;
        const double result = step(field, q.ox, q.oy, rays[k]);
        if (!rays[k].active) {
          hit[q.out[static_cast<std::size_t>(first + k)]] = result;
        } else {
          any = true;
        }
      }
    }
  }
}

double trace_one(const TraceField& field, double ox, double oy, double ux, double uy,
                 double t_max) {
  double t0, t1, inv_ux, inv_uy;
  if (!field_in_reach(field.layout, ox, oy, t_max)) return kInf;
  if (!clip_ray(field.layout, ox, oy, ux, uy, t_max, &t0, &t1, &inv_ux, &inv_uy)) return kInf;
  Ray ray = start(field.layout, ox, oy, ux, uy, inv_ux, inv_uy, t0, t1);
  double result = kInf;
  while (ray.active) result = step(field, ox, oy, ray);
  return result;
}

}  // namespace safenav::maps::detail
