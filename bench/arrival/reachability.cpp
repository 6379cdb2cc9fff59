#include "bench/arrival/reachability.hpp"

#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>

#include "maps/free_space.hpp"
#include "maps/grid_route.hpp"

namespace safenav::arrival {

ReachOracle::ReachOracle(std::shared_ptr<const maps::ClearanceMap> clearance, double corridor)
    : clearance_(std::move(clearance)), corridor_(corridor) {
  const maps::GridFrame& f = clearance_->frame();
  const auto cells = clearance_->cells();
  labels_.assign(cells.size(), -1);
  std::vector<std::uint32_t> queue;
  std::int32_t next = 0;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    if (labels_[i] >= 0 || static_cast<double>(cells[i]) < corridor_) continue;
    // Flood fill of one component, 4-neighbours.
    queue.assign(1, static_cast<std::uint32_t>(i));
    labels_[i] = next;
    for (std::size_t head = 0; head < queue.size(); ++head) {
      const std::uint32_t v = queue[head];
      cells_.push_back(v);
      const int c = static_cast<int>(v % static_cast<std::uint32_t>(f.width));
      const int r = static_cast<int>(v / static_cast<std::uint32_t>(f.width));
      const int nc[4] = {c + 1, c - 1, c, c};
      const int nr[4] = {r, r, r + 1, r - 1};
      for (int k = 0; k < 4; ++k) {
        if (nc[k] < 0 || nr[k] < 0 || nc[k] >= f.width || nr[k] >= f.height) continue;
        const std::size_t n = f.index(nc[k], nr[k]);
        if (labels_[n] >= 0 || static_cast<double>(cells[n]) < corridor_) continue;
        labels_[n] = next;
        queue.push_back(static_cast<std::uint32_t>(n));
      }
    }
    ++next;
  }
  space_ = std::make_unique<maps::FreeSpace>(clearance_, corridor_);
}

ReachOracle::~ReachOracle() = default;

int ReachOracle::label(double x, double y) const {
  int c = 0, r = 0;
  if (!clearance_->frame().world_to_cell(x, y, &c, &r)) return -1;
  return labels_[clearance_->frame().index(c, r)];
}

Point2 ReachOracle::cell(std::size_t k) const {
  const maps::GridFrame& f = clearance_->frame();
  const std::uint32_t v = cells_[k];
  return f.grid_to_world(static_cast<double>(v % static_cast<std::uint32_t>(f.width)) + 0.5,
                         static_cast<double>(v / static_cast<std::uint32_t>(f.width)) + 0.5);
}

namespace {
std::uint64_t mix(std::uint64_t* s) {
  std::uint64_t z = (*s += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}
double unit(std::uint64_t* s) { return static_cast<double>(mix(s) >> 11) * 0x1.0p-53; }
}  // namespace

std::vector<PosePair> draw_pairs(const ReachOracle& oracle, int count, double end_clearance,
                                 double min_distance, std::uint64_t seed) {
  std::vector<PosePair> pairs;
  if (oracle.cells() == 0) return pairs;
  std::uint64_t s = seed * 0xd1b54a32d192ed03ULL + 1;
  const auto pick = [&]() -> std::optional<Point2> {
    for (int tries = 0; tries < 1000; ++tries) {
      const Point2 p = oracle.cell(static_cast<std::size_t>(unit(&s) * oracle.cells()));
      if (oracle.clearance().clearance(p.x, p.y) >= end_clearance) return p;
    }
    return std::nullopt;
  };
  for (int draws = 0; static_cast<int>(pairs.size()) < count && draws < 200 * count; ++draws) {
    const auto a = pick(), b = pick();
    if (!a || !b || !oracle.connected(*a, *b)) continue;
    if (std::hypot(b->x - a->x, b->y - a->y) < min_distance) continue;
    const double length = shortest_path_length(oracle, *a, *b);
    if (!(length > 0.0)) continue;
    PosePair pair;
    pair.start = {a->x, a->y, (2.0 * unit(&s) - 1.0) * std::numbers::pi};
    pair.goal = {b->x, b->y, (2.0 * unit(&s) - 1.0) * std::numbers::pi};
    pair.shortest = length;
    pairs.push_back(pair);
  }
  return pairs;
}

double shortest_path_length(const ReachOracle& oracle, Point2 a, Point2 b) {
  // The planner's grid search and shortcut, on the oracle's corridor clearance: the reference
  // length only (reachability itself is the flood fill above).
  const maps::FreeSpace& space = oracle.space();
  std::vector<Point2> route;
  const auto status = maps::grid_route(space, a, b, std::numeric_limits<std::size_t>::max(),
                                       std::chrono::steady_clock::time_point::max(), {}, &route);
  if (status != maps::GridRouteStatus::Found) return -1.0;
  route = maps::shortcut_greedy(space, route);
  double length = 0.0;
  for (std::size_t i = 1; i < route.size(); ++i) {
    length += std::hypot(route[i].x - route[i - 1].x, route[i].y - route[i - 1].y);
  }
  return length;
}

}  // namespace safenav::arrival
