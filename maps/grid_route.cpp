#include "maps/grid_route.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <queue>

namespace safenav::maps {
namespace {

/// Writes the expansion count to *out (if given) on every way out of a search.
struct CountOnExit {
  std::size_t* out;
  const std::size_t& count;
  ~CountOnExit() {
    if (out) *out = count;
  }
};

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

struct Node {
  float cost{std::numeric_limits<float>::infinity()};
  std::uint32_t parent{kNone};
};

/// Cell index -> Node, open addressing with linear probing (several times faster than
/// std::unordered_map here: one flat array, no allocation per node). Grows at 50 % load.
class FlatCellMap {
 public:
  FlatCellMap() { slots_.resize(std::size_t{1} << bits_); }
  Node& at(std::uint32_t key) {
    std::size_t i = hash(key);
    for (;; i = (i + 1) & (slots_.size() - 1)) {
      Slot& s = slots_[i];
      if (s.key == key) return s.node;
      if (s.key == kNone) {
        if (2 * (used_ + 1) > slots_.size()) {
          grow();
          return at(key);
        }
        ++used_;
        s.key = key;
        return s.node;
      }
    }
  }

 private:
  struct Slot {
    std::uint32_t key{kNone};
    Node node;
  };
  std::size_t hash(std::uint32_t key) const {
    return static_cast<std::size_t>((std::uint64_t{key} * 0x9e3779b97f4a7c15ULL) >> (64 - bits_));
  }
  void grow() {
    std::vector<Slot> old(slots_.size() * 2);
    old.swap(slots_);
    ++bits_;
    used_ = 0;
    for (const Slot& s : old) {
      if (s.key != kNone) at(s.key) = s.node;
    }
  }
  int bits_{14};
  std::vector<Slot> slots_;
  std::size_t used_{0};
};

}  // namespace

GridRouteStatus grid_route(const FreeSpace& space, Point2 start, Point2 goal, std::size_t max_cells,
                           std::chrono::steady_clock::time_point deadline,
                           const std::stop_token& stop, std::vector<Point2>* route,
                           std::size_t* expanded) {
  const GridFrame& f = space.frame();
  int sc = 0, sr = 0, gc = 0, gr = 0;
  if (!f.world_to_cell(start.x, start.y, &sc, &sr) || !f.world_to_cell(goal.x, goal.y, &gc, &gr)) {
    return GridRouteStatus::NoRoute;
  }
  // Search only the valid cells' bounding box (small on mostly-unknown maps).
  const int c0 = space.col0(), r0 = space.row0();
  const int w = space.col1() - c0, h = space.row1() - r0;
  if (w <= 0 || h <= 0) return GridRouteStatus::NoRoute;
  const auto idx = [&](int c, int r) {
    return static_cast<std::size_t>(r - r0) * static_cast<std::size_t>(w) +
           static_cast<std::size_t>(c - c0);
  };
  // Sparse bookkeeping: a search usually touches a small part of a big map, and allocating and
  // clearing per-cell arrays of a 4000 x 4000 map would alone cost tens of milliseconds.
  FlatCellMap nodes;
  const auto heuristic = [&](int c, int r) {  // octile distance [cells]
    const int dx = std::abs(c - gc), dy = std::abs(r - gr);
    return static_cast<float>(std::max(dx, dy) + (std::numbers::sqrt2 - 1.0) * std::min(dx, dy));
  };
  using Entry = std::pair<float, std::uint32_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
  const auto s = static_cast<std::uint32_t>(idx(sc, sr));
  const auto g = static_cast<std::uint32_t>(idx(gc, gr));
  nodes.at(s).cost = 0.0f;
  open.emplace(heuristic(sc, sr), s);
  std::size_t pops = 0;
  bool reached = false;
  const CountOnExit report{expanded, pops};
  while (!open.empty()) {
    const auto [f_value, v] = open.top();
    open.pop();
    const int c = c0 + static_cast<int>(v % static_cast<std::uint32_t>(w));
    const int r = r0 + static_cast<int>(v / static_cast<std::uint32_t>(w));
    const float cost_v = nodes.at(v).cost;
    if (f_value > cost_v + heuristic(c, r) + 1e-3f) continue;  // stale entry
    if (v == g) {
      reached = true;
      break;
    }
    if (++pops > max_cells) return GridRouteStatus::OutOfBudget;
    if (pops % 4096 == 0) {
      if (stop.stop_requested()) return GridRouteStatus::Cancelled;
      if (std::chrono::steady_clock::now() > deadline) return GridRouteStatus::Timeout;
    }
    for (int dr = -1; dr <= 1; ++dr) {
      for (int dc = -1; dc <= 1; ++dc) {
        if (dc == 0 && dr == 0) continue;
        const int nc = c + dc, nr = r + dr;
        if (!space.valid_cell(nc, nr)) continue;
        // No corner cutting: a diagonal step needs both side cells valid.
        if (dc != 0 && dr != 0 && (!space.valid_cell(c + dc, r) || !space.valid_cell(c, r + dr))) {
          continue;
        }
        const auto n = static_cast<std::uint32_t>(idx(nc, nr));
        const float step = (dc != 0 && dr != 0) ? std::numbers::sqrt2_v<float> : 1.0f;
        Node& next = nodes.at(n);
        if (cost_v + step < next.cost) {
          next.cost = cost_v + step;
          next.parent = v;
          open.emplace(next.cost + heuristic(nc, nr), n);
        }
      }
    }
  }
  if (!reached) return GridRouteStatus::NoRoute;
  std::vector<Point2> cells;
  for (std::uint32_t v = g; v != kNone; v = nodes.at(v).parent) {
    const int c = c0 + static_cast<int>(v % static_cast<std::uint32_t>(w));
    const int r = r0 + static_cast<int>(v / static_cast<std::uint32_t>(w));
    cells.push_back(f.grid_to_world(c + 0.5, r + 0.5));
  }
  std::reverse(cells.begin(), cells.end());
  route->clear();
  route->push_back(start);
  route->insert(route->end(), cells.begin(), cells.end());
  route->push_back(goal);
  return GridRouteStatus::Found;
}

GridRouteStatus grid_link(
    const FreeSpace& space, Point2 p, const std::vector<Point2>& milestones,
    const std::vector<std::pair<std::uint64_t, std::uint32_t>>& milestone_cells,
    std::size_t max_cells, std::chrono::steady_clock::time_point deadline,
    const std::stop_token& stop, std::vector<Point2>* route, std::uint32_t* id,
    std::size_t* expanded) {
  const GridFrame& f = space.frame();
  int pc = 0, pr = 0;
  if (!f.world_to_cell(p.x, p.y, &pc, &pr) || !space.valid_cell(pc, pr)) {
    return GridRouteStatus::NoRoute;
  }
  const auto w = static_cast<std::uint32_t>(f.width);
  FlatCellMap seen;  // parent cell of each reached cell
  std::vector<std::uint32_t> queue{static_cast<std::uint32_t>(f.index(pc, pr))};
  seen.at(queue[0]).parent = queue[0];
  std::size_t head = 0;
  const CountOnExit report{expanded, head};
  for (; head < queue.size(); ++head) {
    if (head >= max_cells) return GridRouteStatus::OutOfBudget;
    if (head % 4096 == 4095) {
      if (stop.stop_requested()) return GridRouteStatus::Cancelled;
      if (std::chrono::steady_clock::now() > deadline) return GridRouteStatus::Timeout;
    }
    const std::uint32_t v = queue[head];
    const auto it = std::lower_bound(milestone_cells.begin(), milestone_cells.end(),
                                     std::pair<std::uint64_t, std::uint32_t>{v, 0});
    if (it != milestone_cells.end() && it->first == v) {
      *id = it->second;
      std::vector<Point2> cells;
      for (std::uint32_t c = v;; c = seen.at(c).parent) {
        cells.push_back(f.grid_to_world((c % w) + 0.5, (c / w) + 0.5));
        if (seen.at(c).parent == c) break;
      }
      route->assign({p});
      route->insert(route->end(), cells.rbegin(), cells.rend());
      route->push_back(milestones[it->second]);
      return GridRouteStatus::Found;
    }
    const int c = static_cast<int>(v % w), r = static_cast<int>(v / w);
    for (const auto& [dc, dr] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
      if (!space.valid_cell(c + dc, r + dr)) continue;
      const auto n = static_cast<std::uint32_t>(f.index(c + dc, r + dr));
      Node& node = seen.at(n);
      if (node.parent != kNone) continue;
      node.parent = v;
      queue.push_back(n);
    }
  }
  return GridRouteStatus::NoRoute;
}

std::vector<Point2> shortcut_greedy(const FreeSpace& space, const std::vector<Point2>& route) {
  if (route.size() <= 2) return route;
  std::vector<Point2> out{route.front()};
  std::size_t i = 0;
  while (i + 1 < route.size()) {
    std::size_t j = i + 1;
    while (j + 1 < route.size() && space.valid_segment(route[i], route[j + 1])) ++j;
    out.push_back(route[j]);
    i = j;
  }
  return out;
}

}  // namespace safenav::maps
