// RoadmapPlanner queries: connect start and goal to the built roadmap, A* over it (checking lazy
// edges on first use), shorten with OMPL's PathSimplifier, add headings.

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <string>

#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/PathSimplifier.h>

#include "maps/grid_route.hpp"
#include "maps/roadmap_impl.hpp"
#include "maps/route_smoothing.hpp"
#include "maps/start_escape.hpp"

namespace safenav::maps {
namespace {

namespace ob = ompl::base;
namespace og = ompl::geometric;

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
/// Milestones tried when linking the start or the goal into the roadmap, and links kept.
constexpr std::size_t kLinkCandidates = 24;
constexpr std::size_t kLinksKept = 6;
/// A* heuristic weight: > 1 makes the search greedier (far fewer vertices popped on a 200 m
/// map), at the price of a roadmap path up to this factor longer than the shortest one before
/// the simplifier shortens it.
constexpr double kHeuristicWeight = 1.5;
/// [m] Farthest a start off the route cells is led to reach them (maps/start_escape.hpp): more
/// than the route clearance, so any start in free space beside a passage wide enough finds it.
constexpr double kMaxEscape = 3.0;

std::string format(const char* fmt, auto... args) {
  char buf[256];
  std::snprintf(buf, sizeof buf, fmt, args...);
  return buf;
}

std::string where(const char* name, double x, double y) {
  return format("%s (%.2f, %.2f)", name, x, y);
}

// sqrt, not std::hypot: this runs for every A* push, and hypot's overflow care costs 3-4x here
// (map coordinates are far from overflowing).
double distance(Point2 a, Point2 b) {
  const double dx = a.x - b.x, dy = a.y - b.y;
  return std::sqrt(dx * dx + dy * dy);
}

/// Distance [m] from p to the segment a-b.
double distance_to_segment(Point2 p, Point2 a, Point2 b) {
  const double dx = b.x - a.x, dy = b.y - a.y, l2 = dx * dx + dy * dy;
  const double u = l2 > 0 ? std::clamp(((p.x - a.x) * dx + (p.y - a.y) * dy) / l2, 0.0, 1.0) : 0.0;
  return distance(p, {a.x + u * dx, a.y + u * dy});
}

/// Smallest distance [m] from p to the polyline.
double distance_to_route(Point2 p, const std::vector<Point2>& route) {
  double d = route.empty() ? INFINITY : distance(p, route.front());
  for (std::size_t i = 1; i < route.size(); ++i)
    d = std::min(d, distance_to_segment(p, route[i - 1], route[i]));
  return d;
}

/// OMPL's PathSimplifier draws its shortcuts from an RNG seeded by a process-wide generator (a
/// different route every run). Seeding it per query, from the planner's seed and the query
/// itself, makes every route repeatable whatever the order or the thread of the queries.
class SeededSimplifier final : public og::PathSimplifier {
 public:
  SeededSimplifier(const ob::SpaceInformationPtr& si, std::uint_fast32_t seed)
      : og::PathSimplifier(si) {
    rng_.setLocalSeed(seed);
  }
};

std::uint64_t mix(std::uint64_t h, std::uint64_t v) {  // splitmix64 finaliser over h ^ v
  std::uint64_t z = h ^ (v + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2));
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/// Simplifier seed of one query: the planner's seed and the exact start and goal coordinates.
std::uint_fast32_t query_seed(unsigned seed, Point2 s, Point2 g) {
  std::uint64_t h = seed;
  for (const double v : {s.x, s.y, g.x, g.y}) h = mix(h, std::bit_cast<std::uint64_t>(v));
  return static_cast<std::uint_fast32_t>(h & 0xffffffffu);
}

/// Min-heap with four children per node: the same pop order as std::priority_queue for a total
/// order (routes unchanged), with half the depth, so fewer cache lines touched per pop (A* pops
/// thousands of entries per query on a 200 m map).
template <class T>
class QuaternaryHeap {
 public:
  explicit QuaternaryHeap(std::size_t capacity) { a_.reserve(capacity); }
  bool empty() const { return a_.empty(); }
  const T& top() const { return a_.front(); }
  void push(const T& x) {
    std::size_t i = a_.size();
    a_.push_back(x);
    while (i > 0) {
      const std::size_t parent = (i - 1) / 4;
      if (!(a_[parent] > x)) break;
      a_[i] = a_[parent];
      i = parent;
    }
    a_[i] = x;
  }
  void pop() {
    const T x = a_.back();
    a_.pop_back();
    const std::size_t n = a_.size();
    if (n == 0) return;
    std::size_t i = 0;
    for (;;) {
      const std::size_t first = 4 * i + 1;
      if (first >= n) break;
      std::size_t best = first;
      const std::size_t end = std::min(first + 4, n);
      for (std::size_t c = first + 1; c < end; ++c) {
        if (a_[best] > a_[c]) best = c;
      }
      if (!(x > a_[best])) break;
      a_[i] = a_[best];
      i = best;
    }
    a_[i] = x;
  }

 private:
  std::vector<T> a_;
};

}  // namespace

// A* over the roadmap from the virtual start node S to the virtual goal node G. Edges whose
// validity is not known yet (LazyPRM) are checked when the search first pops the vertex they
// lead to, so one pass suffices and only edges the search actually uses are checked.
RoadmapPlanner::Impl::SearchStatus RoadmapPlanner::Impl::search_roadmap(
    Point2 s, Point2 g, const Links& start_links, const Links& goal_links, const AvoidZone& avoid,
    clock::time_point deadline, const std::stop_token& stop, std::vector<Point2>* route) const {
  const auto n = static_cast<std::uint32_t>(vertices.size());
  const std::uint32_t S = n, G = n + 1;
  std::vector<double> cost(n + 2, std::numeric_limits<double>::infinity());
  std::vector<std::uint32_t> parent(n + 2, kNone);
  std::vector<std::uint8_t> closed(n + 2, 0);
  std::vector<double> to_goal(n, -1.0);  // link length milestone -> goal, -1 if none
  for (const auto& [m, d] : goal_links) to_goal[m] = d;
  auto point_of = [&](std::uint32_t v) { return v == S ? s : v == G ? g : vertices[v]; };

  // Repeatable whatever the edge cache holds (LazyPRM: it fills as queries run, from any thread):
  // entries are totally ordered, so the order in which the valid ones pop depends only on which
  // edges are valid, not on which are known to be. An unchecked edge pushes an entry that a
  // known-valid one would have pruned only if a cheaper valid entry for its vertex pops first,
  // and a known-invalid edge's entry would only have been popped and dropped.
  struct Entry {
    double f;     // cost so far + heuristic [m]
    double cost;  // [m]
    std::uint32_t v, from, edge;
    bool operator>(const Entry& o) const {
      if (f != o.f) return f > o.f;
      if (v != o.v) return v > o.v;
      if (from != o.from) return from > o.from;
      return edge > o.edge;
    }
  };
  QuaternaryHeap<Entry> open(4 * std::size_t{n} + 64);
  const bool zone = avoid.active();
  auto push = [&](std::uint32_t from, std::uint32_t to, double len, std::uint32_t edge) {
    if (zone && distance_to_segment(avoid.centre, point_of(from), point_of(to)) < avoid.radius) {
      // The start's own links are only cost-raised: a start at the zone's edge must leave it.
      if (std::isinf(avoid.penalty) && from != S) return;
      len *= std::isinf(avoid.penalty) ? 1e3 : avoid.penalty;
    }
    const double c = cost[from] + len;
    // Strictly cheaper only: an equal-cost entry must stay to compete in the total order.
    if (closed[to] || c > cost[to]) return;
    // Only a checked edge may lower the best cost: an unchecked one could still prove invalid.
    if (edge == kNone || edge_state[edge].load(std::memory_order_relaxed) == kEdgeValid) {
      cost[to] = c;
    }
    open.push({c + kHeuristicWeight * distance(point_of(to), g), c, to, from, edge});
  };
  cost[S] = 0.0;
  open.push({distance(s, g), 0.0, S, kNone, kNone});
  std::size_t pops = 0;
  while (!open.empty()) {
    const Entry e = open.top();
    open.pop();
    if (closed[e.v]) continue;
    if (++pops % 512 == 0) {
      if (stop.stop_requested()) return SearchStatus::Cancelled;
      if (clock::now() > deadline) return SearchStatus::Timeout;
    }
    if (e.edge != kNone) {
      std::uint8_t state = edge_state[e.edge].load(std::memory_order_relaxed);
      if (state == kEdgeUnchecked) {
        state = space->valid_segment(point_of(e.from), point_of(e.v)) ? kEdgeValid : kEdgeInvalid;
        edge_state[e.edge].store(state, std::memory_order_relaxed);
      }
      if (state == kEdgeInvalid) continue;
    }
    closed[e.v] = 1;
    cost[e.v] = e.cost;
    parent[e.v] = e.from;
    if (e.v == G) break;
    if (e.v == S) {
      for (const auto& [m, d] : start_links) push(S, m, d, kNone);
      continue;
    }
    for (std::uint32_t j = offsets[e.v]; j < offsets[e.v + 1]; ++j) {
      if (edge_state[edge_ids[j]].load(std::memory_order_relaxed) == kEdgeInvalid) continue;
      push(e.v, targets[j], lengths[j], edge_ids[j]);
    }
    if (to_goal[e.v] >= 0.0) push(e.v, G, to_goal[e.v], kNone);
  }
  if (!closed[G]) return SearchStatus::NoPath;
  route->clear();
  for (std::uint32_t v = G; v != kNone; v = parent[v]) route->push_back(point_of(v));
  std::reverse(route->begin(), route->end());
  return SearchStatus::Found;
}

PlanResult RoadmapPlanner::Impl::plan(Pose2 start, Pose2 goal, const AvoidZone& avoid,
                                      std::stop_token stop) const {
  const auto t0 = clock::now();
  const auto deadline = t0 + std::chrono::duration_cast<clock::duration>(
                                 std::chrono::duration<double>(config.query_time_limit));
  PlanResult result;
  result.milestones = vertices.size();
  result.edges = edge_count;
  auto finish = [&](PlanStatus status, std::string message) {
    result.status = status;
    result.message = std::move(message);
    result.plan_time_s = std::chrono::duration<double>(clock::now() - t0).count();
    if (status != PlanStatus::Exact) result.waypoints.clear();
    return result;
  };

  if (report.status == PlanStatus::Cancelled) {
    return finish(PlanStatus::Cancelled,
                  "the roadmap build was cancelled: build the planner again");
  }
  const double need = config.required_clearance();
  auto invalid_reason = [&](Pose2 p, const char* name) -> std::optional<std::string> {
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) {
      return std::string(name) + " position is not a finite number";
    }
    int col = 0, row = 0;
    if (!space->frame().world_to_cell(p.x, p.y, &col, &row)) {
      return where(name, p.x, p.y) + " is outside the map";
    }
    if (space->valid_cell(col, row)) return std::nullopt;
    const CellState s = clearance->state_at(col, row);
    if (s == CellState::Occupied) return where(name, p.x, p.y) + " is inside an obstacle";
    if (s == CellState::Unknown && clearance->unknown_policy() == UnknownPolicy::Blocking) {
      return where(name, p.x, p.y) + " is in an unknown (unmapped) part of the map";
    }
    return where(name, p.x, p.y) +
           format(
               " is %.2f m from the nearest obstacle or unknown cell; the route needs %.2f m "
               "(robot_radius %.2f + z_safe %.2f + margin %.2f)",
               clearance->clearance_at(col, row), need, config.robot_radius, config.z_safe,
               config.margin);
  };
  // A start off the route-valid cells (the controller keeps only robot_radius + z_safe, and on
  // the real base the pose estimate drifts from the true pose) is planned from, not refused:
  // the route begins with an escape that never gets nearer an obstacle than the start is
  // (maps/start_escape.hpp). Only a start outside the map or in a blocking cell is refused.
  const auto start_why = invalid_reason(start, "start");
  int start_col = 0, start_row = 0;
  const bool start_free = std::isfinite(start.x) && std::isfinite(start.y) &&
                          space->frame().world_to_cell(start.x, start.y, &start_col, &start_row) &&
                          clearance->state_at(start_col, start_row) == CellState::Free;
  if (start_why && !start_free) return finish(PlanStatus::InvalidStart, *start_why);
  const auto goal_why = invalid_reason(goal, "goal");
  std::vector<Point2> escape;  // start .. first route-valid point, when the start is not one
  if (start_why) {
    // Toward the goal's region first; else any region, so that a start beside another region
    // is told "not connected" rather than "bad start".
    if (!goal_why) {
      escape =
          escape_path(*space, {start.x, start.y}, space->component(goal.x, goal.y), kMaxEscape);
    }
    if (escape.empty()) escape = escape_path(*space, {start.x, start.y}, -1, kMaxEscape);
    if (escape.empty()) {
      return finish(PlanStatus::InvalidStart,
                    *start_why + format(", and no way to the route clearance within %.1f m "
                                        "keeps at least that far from obstacles",
                                        kMaxEscape));
    }
  }
  if (goal_why) return finish(PlanStatus::InvalidGoal, *goal_why);
  if (!std::isfinite(goal.yaw))
    return finish(PlanStatus::InvalidGoal, "goal heading is not finite");
  if (stop.stop_requested()) return finish(PlanStatus::Cancelled, "route request cancelled");

  const Point2 s = escape.empty() ? Point2{start.x, start.y} : escape.back();
  const Point2 g{goal.x, goal.y};
  if (space->component(s.x, s.y) != space->component(g.x, g.y)) {
    return finish(PlanStatus::Unreachable,
                  "no route: " + where("goal", g.x, g.y) + " is not connected to " +
                      where("start", s.x, s.y) +
                      format(" by any corridor %.2f m wide (robot_radius + z_safe + margin each "
                             "side)",
                             2.0 * need));
  }

  std::vector<Point2> route;
  const bool zone = avoid.active() && std::isfinite(avoid.centre.x) &&
                    std::isfinite(avoid.centre.y) && std::isfinite(avoid.radius);
  if (space->valid_segment(s, g) &&
      (!zone || distance_to_segment(avoid.centre, s, g) >= avoid.radius)) {
    route = {s, g};
  } else {
    // Link start and goal to nearby milestones they can see.
    auto links_of = [&](Point2 p) {
      std::vector<std::pair<double, std::uint32_t>> near;
      index.nearest(p, kLinkCandidates, &near);
      Links links;
      for (const auto& [d, v] : near) {
        if (links.size() >= kLinksKept) break;
        if (space->valid_segment(p, vertices[v])) links.emplace_back(v, d);
      }
      return links;
    };
    auto start_links = links_of(s);
    auto goal_links = start_links.empty() ? start_links : links_of(g);
    // A start or goal that sees none of its nearest milestones (a pocket behind shelves) is
    // linked by a short grid search to the nearest milestone instead.
    std::vector<Point2> head, tail;
    // 0 = unbounded: a search of one free region always ends (at the goal, which lies in it).
    const std::size_t grid_cells = config.grid_search_cells > 0
                                       ? static_cast<std::size_t>(config.grid_search_cells)
                                       : std::numeric_limits<std::size_t>::max();
    std::size_t grid_budget = grid_cells;
    auto grid_link_of = [&](Point2 p, std::vector<Point2>* path, Links* links) {
      std::uint32_t m = 0;
      std::size_t used = 0;
      const auto status = grid_link(*space, p, vertices, milestone_cells, grid_budget, deadline,
                                    stop, path, &m, &used);
      grid_budget -= std::min(grid_budget, used);
      if (status == GridRouteStatus::Found) *links = {{m, 0.0}};
      return status;
    };
    Point2 s_link = s, g_link = g;
    if (start_links.empty() && grid_link_of(s, &head, &start_links) == GridRouteStatus::Found) {
      s_link = head.back();
      result.used_grid_fallback = true;
    }
    if (!start_links.empty() && goal_links.empty()) goal_links = links_of(g);
    if (goal_links.empty() && grid_link_of(g, &tail, &goal_links) == GridRouteStatus::Found) {
      std::reverse(tail.begin(), tail.end());
      g_link = tail.front();
      result.used_grid_fallback = true;
    }
    if (stop.stop_requested()) return finish(PlanStatus::Cancelled, "route request cancelled");

    bool roadmap_missed = start_links.empty() || goal_links.empty();
    if (!roadmap_missed) {
      auto status = search_roadmap(s_link, g_link, start_links, goal_links,
                                   zone ? avoid : AvoidZone{}, deadline, stop, &route);
      if (status == SearchStatus::NoPath && zone && std::isinf(avoid.penalty)) {
        // Nothing on the roadmap avoids the zone: the way through it is better than none.
        status = search_roadmap(s_link, g_link, start_links, goal_links, AvoidZone{}, deadline,
                                stop, &route);
      }
      switch (status) {
        case SearchStatus::Found:
          route.insert(route.begin(), head.begin(), head.end());
          route.insert(route.end(), tail.begin(), tail.end());
          break;
        case SearchStatus::NoPath:
          roadmap_missed = true;
          break;
        case SearchStatus::Cancelled:
          return finish(PlanStatus::Cancelled, "route request cancelled");
        case SearchStatus::Timeout:
          return finish(PlanStatus::Timeout, format("no route within query_time_limit = %.3f s",
                                                    config.query_time_limit));
      }
    }

    if (roadmap_missed) {
      // The same free region holds both, so a passage exists that the roadmap does not cover
      // (typically a door barely wider than the robot): search the grid instead.
      switch (grid_route(*space, s, g, grid_cells, deadline, stop, &route)) {
        case GridRouteStatus::Found:
          route = shortcut_greedy(*space, route);
          break;
        case GridRouteStatus::Cancelled:
          return finish(PlanStatus::Cancelled, "route request cancelled");
        case GridRouteStatus::OutOfBudget:
          return finish(PlanStatus::Timeout,
                        format("no route within grid_search_cells = %d: the roadmap misses this "
                               "passage and the grid search gave up (build a denser roadmap)",
                               config.grid_search_cells));
        case GridRouteStatus::Timeout:
          return finish(PlanStatus::Timeout,
                        format("no route within query_time_limit = %.3f s (the roadmap misses "
                               "this passage and the grid search did not finish)",
                               config.query_time_limit));
        case GridRouteStatus::NoRoute:
          return finish(PlanStatus::NotFound,
                        "start and goal are in the same free region but no route was found");
      }
      result.used_grid_fallback = true;
    }

    // Shorten with OMPL; keep the A* route if the result were ever not valid.
    og::PathGeometric path(query_si);
    ob::State* work = query_si->allocState();
    for (const Point2& p : route) {
      auto* v = work->as<ob::RealVectorStateSpace::StateType>();
      v->values[0] = p.x;
      v->values[1] = p.y;
      path.append(work);
    }
    query_si->freeState(work);
    SeededSimplifier simplifier(query_si, query_seed(config.seed, s, g));
    simplifier.reduceVertices(path);
    simplifier.shortcutPath(path);
    simplifier.reduceVertices(path);
    std::vector<Point2> shorter;
    for (std::size_t i = 0; i < path.getStateCount(); ++i) {
      const auto* v = path.getState(i)->as<ob::RealVectorStateSpace::StateType>();
      shorter.push_back({v->values[0], v->values[1]});
    }
    bool shorter_ok = shorter.size() >= 2 && distance(shorter.front(), s) < 1e-9 &&
                      distance(shorter.back(), g) < 1e-9;
    for (std::size_t i = 1; shorter_ok && i < shorter.size(); ++i) {
      shorter_ok = space->valid_segment(shorter[i - 1], shorter[i]);
    }
    // Shortcuts must not cut back through the zone the search went round.
    if (shorter_ok && zone && distance_to_route(avoid.centre, shorter) < avoid.radius &&
        distance_to_route(avoid.centre, route) >= avoid.radius) {
      shorter_ok = false;
    }
    if (shorter_ok) route = std::move(shorter);
  }
  if (config.preferred_clearance > need) {
    const std::size_t room =
        static_cast<std::size_t>(config.max_waypoints) - (escape.empty() ? 0 : escape.size() - 1);
    route = smooth_route(*space, route, config.preferred_clearance, room);
  }

  if (!escape.empty()) route.insert(route.begin(), escape.begin(), escape.end() - 1);

  // Headings: each waypoint faces the next one; the last is the goal pose itself.
  std::vector<Point2> pts;
  for (const Point2& p : route) {
    if (pts.empty() || distance(pts.back(), p) > 1e-9) pts.push_back(p);
  }
  if (pts.empty()) pts.push_back(g);
  pts.back() = g;
  result.waypoints.clear();
  result.length = 0.0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    double yaw = goal.yaw;
    if (i + 1 < pts.size()) {
      yaw = std::atan2(pts[i + 1].y - pts[i].y, pts[i + 1].x - pts[i].x);
      result.length += distance(pts[i], pts[i + 1]);
    }
    result.waypoints.push_back({pts[i].x, pts[i].y, yaw});
  }
  return finish(PlanStatus::Exact, format("route of %.2f m with %zu waypoints", result.length,
                                          result.waypoints.size()));
}

}  // namespace safenav::maps
