#pragma once
// RoadmapPlanner internals shared by the build (roadmap_planner.cpp) and the query
// (roadmap_query.cpp). Not part of the public API.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <stop_token>
#include <utility>
#include <vector>

#include <ompl/base/SpaceInformation.h>

#include "maps/free_space.hpp"
#include "maps/roadmap_planner.hpp"

namespace safenav::maps {

/// Uniform bucket grid over the milestones for k-nearest queries (const, thread safe).
class MilestoneIndex {
 public:
  void build(const std::vector<Point2>& points, double bucket_size);
  /// Up to k nearest milestones as (distance [m], index), nearest first.
  void nearest(Point2 q, std::size_t k, std::vector<std::pair<double, std::uint32_t>>* out) const;

 private:
  const std::vector<Point2>* points_{nullptr};
  double x0_{0.0}, y0_{0.0}, size_{1.0};
  int nx_{0}, ny_{0};
  std::vector<std::uint32_t> start_;  ///< bucket b holds ids_[start_[b] .. start_[b+1])
  std::vector<std::uint32_t> ids_;
};

/// Edge validity for lazy checking, learnt once and shared by all queries (benign races: two
/// threads may check the same edge and store the same answer).
enum EdgeState : std::uint8_t { kEdgeUnchecked = 0, kEdgeValid = 1, kEdgeInvalid = 2 };

struct RoadmapPlanner::Impl {
  PlannerConfig config;
  BuildReport report;
  std::shared_ptr<const ClearanceMap> clearance;
  std::unique_ptr<FreeSpace> space;

  // The roadmap: edge e joins edge_ends[e] (a < b) and its validity is edge_state[e]. The search
  // reads it in compressed adjacency form: the neighbours of v are
  // targets[offsets[v] .. offsets[v+1]), with lengths [m] and undirected edge ids alongside. That
  // form leaves out the edges already known invalid when the build ends (LazyPRM: most of the
  // edges its build checked): the search would only skip them, one cache miss each.
  std::vector<Point2> vertices;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> edge_ends;
  std::vector<std::uint32_t> offsets;
  std::vector<std::uint32_t> targets;
  std::vector<float> lengths;
  std::vector<std::uint32_t> edge_ids;
  std::unique_ptr<std::atomic<std::uint8_t>[]> edge_state;
  std::size_t edge_count{0};  ///< edge_ends.size()
  MilestoneIndex index;
  /// (cell index, milestone) sorted: where a grid search from a start or goal that sees no
  /// milestone may stop.
  std::vector<std::pair<std::uint64_t, std::uint32_t>> milestone_cells;

  /// OMPL view of the free space with the exact motion check, for the PathSimplifier.
  ompl::base::SpaceInformationPtr query_si;

  void build(std::stop_token stop);
  PlanResult plan(Pose2 start, Pose2 goal, const AvoidZone& avoid, std::stop_token stop) const;

  using clock = std::chrono::steady_clock;
  /// (milestone, length [m]) links of the start or the goal into the roadmap.
  using Links = std::vector<std::pair<std::uint32_t, double>>;
  enum class SearchStatus { Found, NoPath, Timeout, Cancelled };
  SearchStatus search_roadmap(Point2 s, Point2 g, const Links& start_links, const Links& goal_links,
                              const AvoidZone& avoid, clock::time_point deadline,
                              const std::stop_token& stop, std::vector<Point2>* route) const;
};

/// False if the cell under one of the points at 1/8, 2/8 .. 7/8 of a..b (midpoint first) is not
/// valid: then neither is the segment (a necessary condition of valid_segment(), at most 7 cell
/// reads). On the 200 m building 3 points find 12.2 k of LazyPRM's invalid unchecked edges, 7
/// find 15.8 k, 15 find 16.6 k.
inline bool edge_samples_valid(const FreeSpace& space, Point2 a, Point2 b) {
  for (const double f : {0.5, 0.25, 0.75, 0.125, 0.375, 0.625, 0.875}) {
    if (!space.valid_point(a.x + f * (b.x - a.x), a.y + f * (b.y - a.y))) return false;
  }
  return true;
}

/// What check_roadmap_pieces() learnt about LazyPRM's unchecked edges.
struct PieceCheck {
  std::vector<std::uint8_t> state;  ///< EdgeState of each input edge
  /// A spanning forest of the valid subgraph: its pieces are the valid subgraph's pieces.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> forest;
  std::size_t checked{0};       ///< segment checks done
  std::size_t cross_region{0};  ///< edges found invalid without a check (ends in two regions)
};

/// The pieces of the valid subgraph of an unchecked roadmap with as few segment checks as
/// possible, so that connect_roadmap_pieces() can join them: edges shortest first over a
/// union-find; an edge whose ends are already in one piece stays unchecked (it cannot change
/// the pieces), one whose ends lie in different free regions is invalid without a check (a valid
/// segment's cells are 4-connected), the others are checked. Deterministic.
PieceCheck check_roadmap_pieces(const FreeSpace& space, const std::vector<Point2>& vertices,
                                const std::vector<std::pair<std::uint32_t, std::uint32_t>>& edges);

/// What connect_roadmap_pieces() did.
struct RepairResult {
  std::size_t edges_added{0};
  std::size_t grid_links{0};     ///< pieces joined by a grid route (its points become milestones)
  std::size_t split_regions{0};  ///< free regions whose milestones are still in several pieces
};

/// Joins pieces of the roadmap (`edges`, pairs a < b) that lie in one free region: straight
/// valid edges to nearby milestones, then bounded grid searches whose shortened routes are
/// appended to `vertices` (edges appended to `edges`, which must all be valid: for LazyPRM, the
/// forest of check_roadmap_pieces(); nothing if !add_edges). `index` covers the original
/// vertices. Deterministic.
RepairResult connect_roadmap_pieces(const FreeSpace& space, std::vector<Point2>* vertices,
                                    const MilestoneIndex& index, bool add_edges,
                                    std::vector<std::pair<std::uint32_t, std::uint32_t>>* edges);

/// OMPL SpaceInformation over (x, y) [m] for `space`; `lazy_edges` makes every motion valid
/// (LazyPRM builds its roadmap without edge checks).
ompl::base::SpaceInformationPtr make_space_information(const FreeSpace& space, bool lazy_edges,
                                                       unsigned seed);

}  // namespace safenav::maps
