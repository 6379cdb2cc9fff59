#include "maps/route_smoothing.hpp"

#include <algorithm>
#include <cmath>

namespace safenav::maps {
namespace {

constexpr double kSpacing = 0.25;        // [m] band point spacing
constexpr int kIterations = 60;          // band relaxation sweeps
constexpr double kMaxPush = 0.05;        // [m] largest move away from walls per sweep
constexpr double kSmoothGain = 0.3;      // share of the way to the neighbours' midpoint per sweep
constexpr double kThinTolerance = 0.04;  // [m] a dropped point lies this close to its chord

double dist(Point2 a, Point2 b) { return std::hypot(b.x - a.x, b.y - a.y); }

/// Distance of p from the segment a-b [m].
double off_chord(Point2 p, Point2 a, Point2 b) {
  const double dx = b.x - a.x, dy = b.y - a.y, l2 = dx * dx + dy * dy;
  const double u = l2 > 0 ? std::clamp(((p.x - a.x) * dx + (p.y - a.y) * dy) / l2, 0.0, 1.0) : 0.0;
  return dist(p, {a.x + u * dx, a.y + u * dy});
}

std::vector<Point2> resample(const std::vector<Point2>& route) {
  std::vector<Point2> out{route.front()};
  for (std::size_t i = 1; i < route.size(); ++i) {
    const Point2 a = route[i - 1], b = route[i];
    const int n = std::max(1, static_cast<int>(std::ceil(dist(a, b) / kSpacing)));
    for (int k = 1; k <= n; ++k) {
      const double u = static_cast<double>(k) / n;
      out.push_back({a.x + u * (b.x - a.x), a.y + u * (b.y - a.y)});
    }
  }
  return out;
}

/// Greedy thinning: from each kept point, the farthest later point such that the chord is valid
/// and every point skipped lies within `tolerance` of it.
std::vector<Point2> thin(const FreeSpace& space, const std::vector<Point2>& band,
                         double tolerance) {
  std::vector<Point2> out{band.front()};
  std::size_t i = 0;
  while (i + 1 < band.size()) {
    std::size_t j = i + 1;
    while (j + 1 < band.size()) {
      const std::size_t k = j + 1;
      bool ok = true;
      for (std::size_t m = i + 1; ok && m < k; ++m)
        ok = off_chord(band[m], band[i], band[k]) <= tolerance;
      if (!ok || !space.valid_segment(band[i], band[k])) break;
      j = k;
    }
    out.push_back(band[j]);
    i = j;
  }
  return out;
}

}  // namespace

std::vector<Point2> smooth_route(const FreeSpace& space, const std::vector<Point2>& route,
                                 double preferred, std::size_t max_points) {
  if (route.size() < 2) return route;
  const ClearanceMap& field = space.clearance();
  const double h = field.frame().resolution;
  std::vector<Point2> band = resample(route);
  const auto clearance = [&](Point2 p) { return field.clearance_bilinear(p.x, p.y); };
  for (int sweep = 0; sweep < kIterations; ++sweep) {
    bool moved = false;
    for (std::size_t i = 1; i + 1 < band.size(); ++i) {
      const Point2 p = band[i];
      const double c = clearance(p);
      Point2 step{kSmoothGain * (0.5 * (band[i - 1].x + band[i + 1].x) - p.x),
                  kSmoothGain * (0.5 * (band[i - 1].y + band[i + 1].y) - p.y)};
      if (c < preferred) {
        // Away from the nearest wall: the clearance field's gradient (central differences).
        const double gx = clearance({p.x + h, p.y}) - clearance({p.x - h, p.y});
        const double gy = clearance({p.x, p.y + h}) - clearance({p.x, p.y - h});
        const double g = std::hypot(gx, gy);
        if (g > 1e-9) {
          const double push = std::min(kMaxPush, 0.5 * (preferred - c));
          step.x += push * gx / g;
          step.y += push * gy / g;
        }
      }
      if (std::hypot(step.x, step.y) < 1e-4) continue;
      const Point2 q{p.x + step.x, p.y + step.y};
      const double cq = clearance(q);
      // Never nearer a wall than the preferred clearance allows (smoothing alone may not pull a
      // corner into the wall), and every segment stays valid.
      if (cq < preferred && cq < c - 1e-3) continue;
      if (!space.valid_point(q.x, q.y) || !space.valid_segment(band[i - 1], q) ||
          !space.valid_segment(q, band[i + 1])) {
        continue;
      }
      band[i] = q;
      moved = true;
    }
    if (!moved) break;
  }
  std::vector<Point2> out;
  for (double tol = kThinTolerance;; tol *= 2.0) {
    out = thin(space, band, tol);
    if (out.size() <= max_points) return out;
    if (tol > 10.0) break;
  }
  return route;  // cannot happen for routes the planner makes; the unsmoothed one is valid
}

}  // namespace safenav::maps
