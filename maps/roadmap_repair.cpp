// Roadmap repair after the OMPL build: k-nearest PRM leaves pieces of one free region unconnected
// (a hall whose milestones' k nearest neighbours all lie on its own side of a door), and every
// query between such pieces would fall back to the slow grid search. Straight edges from the
// milestones of the smaller pieces to nearby milestones of other pieces of the same region, found
// with the same exact segment check, join most of them at build time. LazyPRM's unchecked roadmap
// first learns its valid pieces with as few checks as possible (check_roadmap_pieces), then gets
// the same repair.

#include <algorithm>
#include <cmath>
#include <numeric>

#include "maps/grid_route.hpp"  // shortcut_greedy
#include "maps/roadmap_impl.hpp"

namespace safenav::maps {
namespace {

/// Milestones tried around each milestone of a minor piece.
constexpr std::size_t kRepairNeighbours = 32;
/// Pieces still apart after the straight edges get a breadth-first search over the cells of their
/// milestones' bounding box grown by kBridgeMargin [m] (4x and 16x if that box holds no other
/// piece), largest pieces first, for at most
/// kBridgePieces pieces whose boxes hold kBridgeCells cells together (1 byte each, a few ns per
/// cell searched).
constexpr double kBridgeMargin = 10.0;
constexpr std::size_t kBridgeCells = 8'000'000;
constexpr int kBridgePieces = 64;

class DisjointSets {
 public:
  explicit DisjointSets(std::size_t n) : parent_(n), size_(n, 1) {
    std::iota(parent_.begin(), parent_.end(), 0u);
  }
  std::uint32_t find(std::uint32_t i) {
    while (parent_[i] != i) {
      parent_[i] = parent_[parent_[i]];
      i = parent_[i];
    }
    return i;
  }
  /// Joins the sets of a and b; returns the new root.
  std::uint32_t unite(std::uint32_t a, std::uint32_t b) {
    a = find(a);
    b = find(b);
    if (a == b) return a;
    if (size_[a] < size_[b] || (size_[a] == size_[b] && b < a)) std::swap(a, b);
    parent_[b] = a;
    size_[a] += size_[b];
    return a;
  }
  std::uint32_t size(std::uint32_t i) { return size_[find(i)]; }
  std::uint32_t add() {
    parent_.push_back(static_cast<std::uint32_t>(parent_.size()));
    size_.push_back(1);
    return parent_.back();
  }

 private:
  std::vector<std::uint32_t> parent_;
  std::vector<std::uint32_t> size_;
};

/// BFS from every milestone of `piece` to the nearest cell holding a milestone of another piece
/// of the same region, inside the piece's bounding box grown by `margin` [m] (its cells are
/// taken from `budget`; false if the budget cannot cover them). On success `route` runs from
/// milestone `from` (in the piece) over cell centres (4-neighbours: every step is a valid
/// segment) to milestone `to`.
bool bridge_piece(const FreeSpace& space, const std::vector<Point2>& vertices,
                  const std::vector<int>& region, DisjointSets& sets, std::uint32_t piece,
                  double margin, std::size_t* budget, std::vector<Point2>* route,
                  std::uint32_t* from, std::uint32_t* to) {
  const GridFrame& f = space.frame();
  const auto n = static_cast<std::uint32_t>(vertices.size());
  int c0 = f.width, c1 = -1, r0 = f.height, r1 = -1, reg = -1;
  auto cell_of = [&](std::uint32_t v, int* c, int* r) {
    return f.world_to_cell(vertices[v].x, vertices[v].y, c, r);
  };
  for (std::uint32_t v = 0; v < n; ++v) {
    int c = 0, r = 0;
    if (sets.find(v) != piece || !cell_of(v, &c, &r)) continue;
    reg = region[v];
    c0 = std::min(c0, c);
    c1 = std::max(c1, c);
    r0 = std::min(r0, r);
    r1 = std::max(r1, r);
  }
  if (reg < 0) return false;
  const int grow = static_cast<int>(std::ceil(margin / f.resolution));
  c0 = std::max(0, c0 - grow);
  r0 = std::max(0, r0 - grow);
  c1 = std::min(f.width - 1, c1 + grow);
  r1 = std::min(f.height - 1, r1 + grow);
  const auto bw = static_cast<std::size_t>(c1 - c0 + 1), bh = static_cast<std::size_t>(r1 - r0 + 1);
  if (bw * bh > *budget) return false;
  *budget -= bw * bh;
  const auto local = [&](int c, int r) {
    return static_cast<std::size_t>(r - r0) * bw + static_cast<std::size_t>(c - c0);
  };
  // 0 = unseen, 1..4 = reached from the left/right/below/above neighbour, 5 = source.
  std::vector<std::uint8_t> came(bw * bh, 0);
  std::vector<std::pair<std::uint32_t, std::uint32_t>> owners;  // (cell, milestone), sorted
  std::vector<std::uint32_t> queue;
  for (std::uint32_t v = 0; v < n; ++v) {
    int c = 0, r = 0;
    if (region[v] != reg || !cell_of(v, &c, &r) || c < c0 || c > c1 || r < r0 || r > r1) continue;
    const auto i = static_cast<std::uint32_t>(local(c, r));
    owners.emplace_back(i, v);
    if (sets.find(v) == piece && came[i] == 0) {
      came[i] = 5;
      queue.push_back(i);
    }
  }
  std::sort(owners.begin(), owners.end());
  auto owner_at = [&](std::uint32_t i, bool in_piece) -> std::uint32_t {
    for (auto it = std::lower_bound(owners.begin(), owners.end(), std::pair{i, 0u});
         it != owners.end() && it->first == i; ++it) {
      if ((sets.find(it->second) == piece) == in_piece) return it->second;
    }
    return n;
  };
  constexpr int kDc[4] = {1, -1, 0, 0}, kDr[4] = {0, 0, 1, -1};
  for (std::size_t head = 0; head < queue.size(); ++head) {
    const std::uint32_t i = queue[head];
    const int c = c0 + static_cast<int>(i % bw), r = r0 + static_cast<int>(i / bw);
    const std::uint32_t target = came[i] == 5 ? n : owner_at(i, false);
    if (target != n) {
      std::vector<Point2> cells;
      int cc = c, rr = r;
      for (std::uint8_t d = came[i]; d != 5; d = came[local(cc, rr)]) {
        cells.push_back(f.grid_to_world(cc + 0.5, rr + 0.5));
        cc -= kDc[d - 1];
        rr -= kDr[d - 1];
      }
      cells.push_back(f.grid_to_world(cc + 0.5, rr + 0.5));
      *from = owner_at(static_cast<std::uint32_t>(local(cc, rr)), true);
      *to = target;
      route->assign({vertices[*from]});
      route->insert(route->end(), cells.rbegin(), cells.rend());
      route->push_back(vertices[*to]);
      return *from != n;
    }
    for (int k = 0; k < 4; ++k) {
      const int nc = c + kDc[k], nr = r + kDr[k];
      if (nc < c0 || nc > c1 || nr < r0 || nr > r1 || !space.valid_cell(nc, nr)) continue;
      const std::size_t j = local(nc, nr);
      if (came[j] != 0) continue;
      came[j] = static_cast<std::uint8_t>(k + 1);
      queue.push_back(static_cast<std::uint32_t>(j));
    }
  }
  return false;
}

}  // namespace

PieceCheck check_roadmap_pieces(const FreeSpace& space, const std::vector<Point2>& vertices,
                                const std::vector<std::pair<std::uint32_t, std::uint32_t>>& edges) {
  const auto n = static_cast<std::uint32_t>(vertices.size());
  std::vector<int> region(n);
  for (std::uint32_t v = 0; v < n; ++v) region[v] = space.component(vertices[v].x, vertices[v].y);
  // Shortest first: short edges are the likeliest valid, so pieces grow early and most longer
  // edges (those that cross a wall between two rooms already joined through the door) are
  // never checked. (squared length [m^2], edge), sorted: ties go to the lower edge index.
  std::vector<std::pair<double, std::uint32_t>> order(edges.size());
  for (std::uint32_t e = 0; e < edges.size(); ++e) {
    const double dx = vertices[edges[e].first].x - vertices[edges[e].second].x;
    const double dy = vertices[edges[e].first].y - vertices[edges[e].second].y;
    order[e] = {dx * dx + dy * dy, e};
  }
  std::sort(order.begin(), order.end());
  PieceCheck out;
  out.state.assign(edges.size(), kEdgeUnchecked);
  DisjointSets sets(n);
  for (const auto& [unused_length, e] : order) {
    const auto [a, b] = edges[e];
    if (sets.find(a) == sets.find(b)) continue;
    if (region[a] != region[b]) {
      out.state[e] = kEdgeInvalid;
      ++out.cross_region;
      continue;
    }
    ++out.checked;
    if (space.valid_segment(vertices[a], vertices[b])) {
      out.state[e] = kEdgeValid;
      out.forest.push_back(edges[e]);
      sets.unite(a, b);
    } else {
      out.state[e] = kEdgeInvalid;
    }
  }
  return out;
}

RepairResult connect_roadmap_pieces(const FreeSpace& space, std::vector<Point2>* vertices_io,
                                    const MilestoneIndex& index, bool add_edges,
                                    std::vector<std::pair<std::uint32_t, std::uint32_t>>* edges) {
  std::vector<Point2>& vertices = *vertices_io;
  const auto n = static_cast<std::uint32_t>(vertices.size());
  DisjointSets sets(n);
  for (const auto& [a, b] : *edges) sets.unite(a, b);
  std::vector<int> region(n);
  int regions = 0;
  for (std::uint32_t v = 0; v < n; ++v) {
    region[v] = space.component(vertices[v].x, vertices[v].y);
    regions = std::max(regions, region[v] + 1);
  }
  // The largest piece of each region is its main piece; the others are linked to any piece.
  std::vector<std::uint32_t> main_root(static_cast<std::size_t>(regions), n);
  auto refresh_main = [&](std::uint32_t v) {
    const auto r = static_cast<std::size_t>(region[v]);
    const std::uint32_t root = sets.find(v);
    if (main_root[r] == n || sets.size(root) > sets.size(main_root[r]) ||
        (sets.size(root) == sets.size(main_root[r]) && root < sets.find(main_root[r]))) {
      main_root[r] = root;
    }
  };
  for (std::uint32_t v = 0; v < n; ++v) {
    if (region[v] >= 0) refresh_main(v);
  }
  RepairResult result;
  std::vector<std::pair<double, std::uint32_t>> near;
  for (std::uint32_t v = 0; add_edges && v < n; ++v) {
    if (region[v] < 0) continue;
    const auto r = static_cast<std::size_t>(region[v]);
    if (sets.find(v) == sets.find(main_root[r])) continue;
    index.nearest(vertices[v], kRepairNeighbours, &near);
    for (const auto& [d, u] : near) {
      if (u == v || region[u] != region[v] || sets.find(u) == sets.find(v)) continue;
      if (!space.valid_segment(vertices[v], vertices[u])) continue;
      edges->emplace_back(std::min(u, v), std::max(u, v));
      ++result.edges_added;
      const std::uint32_t joined = sets.unite(u, v);
      main_root[r] = sets.find(main_root[r]);
      refresh_main(joined);
      if (sets.find(v) == main_root[r]) break;
    }
  }
  // Still apart (a door the samples missed): a breadth-first search over the valid cells around
  // the piece, from all its milestones at once, to the first cell holding a milestone of
  // another piece of the region; the shortened cell route becomes new milestones and edges.
  // Largest pieces first: they carry the most queries. A piece may join another minor piece
  // that then outgrows the region's main piece, so rounds repeat until nothing joins.
  std::size_t budget = kBridgeCells;
  int tries = 0;
  for (bool joined = add_edges; joined && tries < kBridgePieces;) {
    joined = false;
    std::vector<std::pair<std::uint32_t, std::uint32_t>> pieces;  // (size, root)
    for (std::uint32_t v = 0; v < n; ++v) {
      if (region[v] >= 0 && sets.find(v) == v &&
          v != sets.find(main_root[static_cast<std::size_t>(region[v])])) {
        pieces.emplace_back(sets.size(v), v);
      }
    }
    std::sort(pieces.begin(), pieces.end(), [](const auto& a, const auto& b) {
      return a.first != b.first ? a.first > b.first : a.second < b.second;
    });
    for (const auto& [size, root] : pieces) {
      if (++tries > kBridgePieces) break;
      const std::uint32_t piece = sets.find(root);
      const auto r = static_cast<std::size_t>(region[root]);
      if (piece == sets.find(main_root[r])) continue;  // joined meanwhile
      std::vector<Point2> route;
      std::uint32_t from = n, to = n;
      // A wider box only if the narrow one holds no other piece (a long empty corridor).
      bool found = false;
      for (const double margin : {kBridgeMargin, 4.0 * kBridgeMargin, 16.0 * kBridgeMargin}) {
        found =
            bridge_piece(space, vertices, region, sets, piece, margin, &budget, &route, &from, &to);
        if (found) break;
      }
      if (!found) continue;
      route = shortcut_greedy(space, route);
      std::uint32_t prev = from;
      for (std::size_t i = 1; i + 1 < route.size(); ++i) {
        const auto id = static_cast<std::uint32_t>(vertices.size());
        vertices.push_back(route[i]);
        region.push_back(region[from]);
        sets.add();
        edges->emplace_back(prev, id);
        sets.unite(prev, id);
        prev = id;
      }
      edges->emplace_back(std::min(prev, to), std::max(prev, to));
      sets.unite(prev, to);
      result.edges_added += route.size() - 1;
      result.grid_links += 1;
      joined = true;
      main_root[r] = sets.find(main_root[r]);
      refresh_main(to);
    }
  }
  // Pieces left: regions whose milestones still form more than one piece.
  std::vector<std::uint32_t> seen_root(static_cast<std::size_t>(regions), n);
  std::vector<std::uint8_t> split(static_cast<std::size_t>(regions), 0);
  for (std::uint32_t v = 0; v < vertices.size(); ++v) {
    if (region[v] < 0) continue;
    const auto r = static_cast<std::size_t>(region[v]);
    const std::uint32_t root = sets.find(v);
    if (seen_root[r] == n) {
      seen_root[r] = root;
    } else if (seen_root[r] != root) {
      split[r] = 1;
    }
  }
  result.split_regions = static_cast<std::size_t>(std::count(split.begin(), split.end(), 1));
  return result;
}

}  // namespace safenav::maps
