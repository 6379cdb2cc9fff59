#include "maps/start_escape.hpp"

#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <queue>
#include <utility>

namespace safenav::maps {
namespace {

double dist(Point2 a, Point2 b) { return std::hypot(b.x - a.x, b.y - a.y); }

/// True if the straight step a-b keeps clearance >= floor, sampled every quarter cell (the
/// field is constant per cell, so this sees every cell the step crosses but corner grazes).
bool keeps_floor(const ClearanceMap& field, Point2 a, Point2 b, double floor) {
  const double h = field.frame().resolution;
  const int samples = 1 + static_cast<int>(std::ceil(dist(a, b) / (0.25 * h)));
  for (int k = 0; k <= samples; ++k) {
    const double f = static_cast<double>(k) / samples;
    if (field.clearance(a.x + f * (b.x - a.x), a.y + f * (b.y - a.y)) < floor) return false;
  }
  return true;
}

}  // namespace

std::vector<Point2> escape_path(const FreeSpace& space, Point2 start, int component,
                                double max_distance) {
  const ClearanceMap& field = space.clearance();
  const GridFrame& frame = space.frame();
  int col0 = 0, row0 = 0;
  if (!frame.world_to_cell(start.x, start.y, &col0, &row0)) return {};
  if (field.state_at(col0, row0) != CellState::Free) return {};
  const double h = frame.resolution;
  const double floor = field.clearance_at(col0, row0) - 0.5 * h;
  // Dijkstra over a square window around the start (8-connected, step lengths 1 and sqrt 2).
  const int n = static_cast<int>(std::ceil(max_distance / h));
  const int side = 2 * n + 1;
  const auto local = [&](int c, int r) {
    return static_cast<std::size_t>(r - row0 + n) * static_cast<std::size_t>(side) +
           static_cast<std::size_t>(c - col0 + n);
  };
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<double> cost(static_cast<std::size_t>(side) * static_cast<std::size_t>(side), kInf);
  std::vector<std::int32_t> parent(cost.size(), -1);
  using Entry = std::pair<double, std::int32_t>;  // (cost [cells], local index)
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
  cost[local(col0, row0)] = 0.0;
  open.push({0.0, static_cast<std::int32_t>(local(col0, row0))});
  std::int32_t found = -1;
  while (!open.empty()) {
    const auto [c_here, i] = open.top();
    open.pop();
    if (c_here > cost[static_cast<std::size_t>(i)]) continue;
    const int col = col0 - n + i % side, row = row0 - n + i / side;
    if (space.valid_cell(col, row)) {
      const Point2 p = frame.grid_to_world(col + 0.5, row + 0.5);
      if (component < 0 || space.component(p.x, p.y) == component) {
        found = i;
        break;
      }
    }
    for (int dr = -1; dr <= 1; ++dr) {
      for (int dc = -1; dc <= 1; ++dc) {
        if (dr == 0 && dc == 0) continue;
        const int c = col + dc, r = row + dr;
        if (std::abs(c - col0) > n || std::abs(r - row0) > n || !frame.contains(c, r)) continue;
        if (field.state_at(c, r) != CellState::Free || field.clearance_at(c, r) < floor) continue;
        const double next = c_here + ((dr != 0 && dc != 0) ? M_SQRT2 : 1.0);
        if (next * h > max_distance) continue;
        const std::size_t j = local(c, r);
        if (next < cost[j]) {
          cost[j] = next;
          parent[j] = i;
          open.push({next, static_cast<std::int32_t>(j)});
        }
      }
    }
  }
  if (found < 0) return {};
  std::vector<Point2> cells;
  for (std::int32_t i = found; i >= 0; i = parent[static_cast<std::size_t>(i)]) {
    cells.push_back(frame.grid_to_world(col0 - n + i % side + 0.5, row0 - n + i / side + 0.5));
  }
  cells.back() = start;  // the start cell's centre: the robot's own position instead
  std::vector<Point2> path(cells.rbegin(), cells.rend());
  // Line-of-sight shortening under the same floor (the start's clearance is its own floor).
  std::vector<Point2> out{path.front()};
  std::size_t i = 0;
  while (i + 1 < path.size()) {
    std::size_t j = path.size() - 1;
    while (j > i + 1 && !keeps_floor(field, path[i], path[j], floor)) --j;
    out.push_back(path[j]);
    i = j;
  }
  return out;
}

}  // namespace safenav::maps
