#include "maps/zone_planning.hpp"

#include <cmath>
#include <limits>
#include <memory>
#include <queue>
#include <utility>

#include "maps/free_space.hpp"
#include "maps/grid_route.hpp"

namespace safenav::maps {

OccupancyMap with_keepout(const OccupancyMap& map, const ZoneSet& zones) {
  std::vector<CellState> cells(map.cells().begin(), map.cells().end());
  for (int row = 0; row < map.height(); ++row) {
    for (int col = 0; col < map.width(); ++col) {
      // KeepoutFilter looks the mask up at each costmap cell's centre.
      const Point2 c = map.cell_center(col, row);
      if (zones.is_keepout(c.x, c.y)) cells[map.frame().index(col, row)] = CellState::Occupied;
    }
  }
  return OccupancyMap::from_cells(std::move(cells), map.width(), map.height(), map.resolution(),
                                  map.origin());
}

std::vector<Point2> keepout_exit(const ClearanceMap& world, const ClearanceMap& planning,
                                 double required, Point2 start) {
  const GridFrame& frame = world.frame();
  int col = 0, row = 0;
  if (!frame.world_to_cell(start.x, start.y, &col, &row)) return {};
  if (planning.clearance_at(col, row) >= required) return {};
  if (world.clearance_at(col, row) < required) return {};

  // Dijkstra over cells that keep the clearance from the real map; the first cell settled that
  // also keeps it from the keepout zones is the nearest way out.
  const std::size_t n = static_cast<std::size_t>(frame.width) * frame.height;
  std::vector<float> dist(n, std::numeric_limits<float>::infinity());
  std::vector<std::int64_t> parent(n, -1);
  using Item = std::pair<float, std::int64_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
  const std::size_t s = frame.index(col, row);
  dist[s] = 0.0f;
  open.push({0.0f, static_cast<std::int64_t>(s)});
  std::int64_t found = -1;
  while (!open.empty()) {
    const auto [d, i] = open.top();
    open.pop();
    if (d > dist[static_cast<std::size_t>(i)]) continue;
    const int c = static_cast<int>(i % frame.width);
    const int r = static_cast<int>(i / frame.width);
    if (planning.clearance_at(c, r) >= required) {
      found = i;
      break;
    }
    for (int dr = -1; dr <= 1; ++dr) {
      for (int dc = -1; dc <= 1; ++dc) {
        if (dr == 0 && dc == 0) continue;
        const int nc = c + dc, nr = r + dr;
        if (world.clearance_at(nc, nr) < required) continue;  // also false outside the map
        // No corner cutting: a diagonal step needs both side cells.
        if (dr != 0 && dc != 0 &&
            (world.clearance_at(c + dc, r) < required || world.clearance_at(c, r + dr) < required))
          continue;
        const float step = (dr != 0 && dc != 0) ? static_cast<float>(M_SQRT2) : 1.0f;
        const std::size_t j = frame.index(nc, nr);
        if (d + step < dist[j]) {
          dist[j] = d + step;
          parent[j] = i;
          open.push({dist[j], static_cast<std::int64_t>(j)});
        }
      }
    }
  }
  if (found < 0) return {};
  std::vector<Point2> cells;
  for (std::int64_t i = found; i >= 0; i = parent[static_cast<std::size_t>(i)]) {
    const int c = static_cast<int>(i % frame.width);
    const int r = static_cast<int>(i / frame.width);
    cells.push_back(frame.grid_to_world(c + 0.5, r + 0.5));
  }
  cells.back() = start;  // the path starts at the robot, not at its cell's centre
  std::vector<Point2> path(cells.rbegin(), cells.rend());
  // Straight segments where the real map allows (sharing the clearance field, not copying it).
  const FreeSpace space(std::shared_ptr<const ClearanceMap>(&world, [](const ClearanceMap*) {}),
                        required);
  return shortcut_greedy(space, path);
}

}  // namespace safenav::maps
