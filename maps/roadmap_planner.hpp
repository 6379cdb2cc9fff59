#pragma once
// Multi-query PRM routes on a static map: the roadmap is built once per (map, required clearance)
// with OMPL, then every query connects start and goal to it, runs A* and shortens the path with
// OMPL's PathSimplifier. See docs/maps.md "Planner".

#include <cstddef>
#include <cstdint>
#include <memory>
#include <stop_token>
#include <string>
#include <vector>

#include "controller/pose.hpp"
#include "maps/clearance_map.hpp"
#include "maps/occupancy_map.hpp"

namespace safenav::maps {

/// How the roadmap is built.
enum class PlannerAlgorithm : std::uint8_t {
  PRM,      ///< k-nearest PRM (k = 10), edges collision-checked while building
  PRMstar,  ///< PRM* (k grows as e(1 + 1/d) log n): denser, shorter routes, slower build
  /// Edges checked only where needed: at build, those that decide which pieces the repair must
  /// join; the rest when a query first uses them (faster build, slower first queries)
  LazyPRM,
};

/// Planner parameters. The route keeps robot_radius + z_safe + margin from every blocking cell.
struct PlannerConfig {
  /// PRM* by default: with 5000 milestones it connects a 200 m building and answers queries
  /// fastest (docs/maps.md "Which algorithm").
  PlannerAlgorithm algorithm{PlannerAlgorithm::PRMstar};
  double robot_radius{0.35};  ///< [m] disc enclosing the robot (Segway RMP 200 ~0.35)
  double z_safe{0.15};        ///< [m] the controller's CBF safety distance (paper's z_safe)
  double margin{0.05};        ///< [m] extra slack so routes do not graze the CBF boundary
  int milestones{5000};       ///< roadmap size to build
  /// [s] safety net only: the build stops early (status Timeout) after this. The roadmap is
  /// otherwise determined by `milestones` and `seed`, never by the clock.
  double build_time_limit{10.0};
  /// [s] safety net only, for a starved machine: a query gives up (status Timeout) after this.
  /// Queries are bounded by work (`grid_search_cells`), so outcomes do not depend on load.
  double query_time_limit{0.5};
  /// Cells the grid fallback search may expand in one query before it gives up (status
  /// Timeout), ~0.1-0.3 us per cell. 0 (the default) = no bound: the fallback is then complete,
  /// i.e. a route is found whenever start and goal lie in one free region (a search over that
  /// region ends at the goal), so "no route" means no corridor of the clearance exists.
  int grid_search_cells{0};
  /// [m] Routes are moved away from walls up to this clearance where there is room, and their
  /// corners rounded (an elastic band that never leaves the valid cells; docs/maps.md "Route
  /// smoothing"). 0 (or anything <= required_clearance()) keeps the shortest route.
  double preferred_clearance{0.0};
  /// Most waypoints a route may have (the smoothed route is thinned to fit).
  int max_waypoints{200};
  unsigned seed{1};  ///< roadmap sampling and route shortening seed (same seed, same routes)

  /// robot_radius + z_safe + margin [m].
  double required_clearance() const { return robot_radius + z_safe + margin; }
  /// Throws std::invalid_argument naming the field, value, unit and rule.
  void validate() const;
};

/// Outcome of building the roadmap or of one query.
enum class PlanStatus : std::uint8_t {
  Exact,         ///< route from start to goal (for a build: all milestones built)
  Timeout,       ///< time or work limit reached (build: fewer milestones; query: no route yet)
  InvalidStart,  ///< start outside the map, in an obstacle/unknown cell, or too close to one
  InvalidGoal,   ///< same for the goal
  Unreachable,   ///< no collision-free route exists: start and goal are in separate free regions
  Cancelled,     ///< the stop token was triggered (build or query)
  NotFound,      ///< same free region, yet no route found (should not happen: see docs)
};

/// Short name of a status, e.g. "InvalidStart".
const char* to_string(PlanStatus status);

/// A route and how it was found.
struct PlanResult {
  PlanStatus status{PlanStatus::NotFound};
  /// Map-frame route: first = start position, each waypoint heading along the segment that
  /// leaves it, last = the goal pose exactly. Empty unless status == Exact.
  std::vector<Pose2> waypoints;
  std::string message;        ///< for the operator, e.g. "goal (3.20, 1.10) is inside an obstacle"
  double plan_time_s{0.0};    ///< [s] spent in this call
  std::size_t milestones{0};  ///< roadmap vertices
  std::size_t edges{0};       ///< roadmap edges
  double length{0.0};         ///< [m] route length
  bool used_grid_fallback{false};  ///< the roadmap missed a passage; the grid search found it
};

/// How the roadmap build went.
struct BuildReport {
  PlanStatus status{PlanStatus::Exact};  ///< Exact, Timeout or Cancelled
  std::string message;
  double build_time_s{0.0};  ///< [s] including the free-space analysis
  std::size_t milestones{0};
  std::size_t edges{0};
  std::size_t repair_edges{0};   ///< edges added to join roadmap pieces of one free region
  std::size_t grid_links{0};     ///< pieces joined along a grid route (its points are milestones)
  std::size_t split_regions{0};  ///< free regions whose milestones are still in several pieces
  /// LazyPRM: edges segment-checked while building (to find the valid pieces the repair joins).
  std::size_t build_checked_edges{0};
  /// LazyPRM: unchecked edges found invalid at build by a look at 7 cells along them (dropped
  /// from the search, like the invalid ones among build_checked_edges).
  std::size_t build_sampled_invalid{0};
  /// LazyPRM: edges left for queries to check on first use (0 for PRM and PRM*).
  std::size_t unchecked_edges{0};
};

/// What is known about one roadmap edge (LazyPRM learns it as queries use the edge).
enum class EdgeValidity : std::uint8_t { Unchecked, Valid, Invalid };

/// One undirected roadmap edge [m].
struct RoadmapEdge {
  Point2 a;
  Point2 b;
  EdgeValidity validity{EdgeValidity::Unchecked};
};

/// A place one query's route should keep away from: where the robot stalled (issue #15's
/// recovery escalation re-plans with it). Roadmap edges passing within `radius` [m] of
/// `centre` cost `penalty` (>= 1) times their length; an infinite penalty leaves them out, and
/// if no roadmap route then remains, the query answers as if there were no zone (the same
/// route as before is better than none). radius <= 0: no zone.
struct AvoidZone {
  Point2 centre;
  double radius{0.0};   ///< [m]
  double penalty{1.0};  ///< [-] length factor of edges through the zone
  bool active() const { return radius > 0.0 && penalty > 1.0; }
};

/// A PRM roadmap over one map and one required clearance. Construction builds the roadmap (can
/// take a second on big maps: run it on a worker thread; it touches no shared state and stops
/// promptly when `stop` is triggered). plan() is const and thread safe: several threads may query
/// one planner concurrently. A new map or a new z_safe needs a new planner.
class RoadmapPlanner {
 public:
  RoadmapPlanner(const OccupancyMap& map, PlannerConfig config, std::stop_token stop = {});
  /// Reuses a clearance field (it depends only on the map and the unknown policy, not on z_safe).
  RoadmapPlanner(std::shared_ptr<const ClearanceMap> clearance, PlannerConfig config,
                 std::stop_token stop = {});
  ~RoadmapPlanner();
  RoadmapPlanner(RoadmapPlanner&&) noexcept;
  RoadmapPlanner& operator=(RoadmapPlanner&&) noexcept;
  RoadmapPlanner(const RoadmapPlanner&) = delete;
  RoadmapPlanner& operator=(const RoadmapPlanner&) = delete;

  /// A route from start to goal; the start's heading is not constrained (the controller turns).
  PlanResult plan(Pose2 start, Pose2 goal, std::stop_token stop = {}) const;
  /// The same with the roadmap edges through `avoid` cost-raised or left out (see AvoidZone).
  PlanResult plan(Pose2 start, Pose2 goal, const AvoidZone& avoid, std::stop_token stop = {}) const;

  const BuildReport& build_report() const;
  const PlannerConfig& config() const;
  /// True if (x, y) [m] keeps the required clearance (the planner's validity checker).
  bool is_valid(double x, double y) const;
  /// True if the whole straight segment keeps the required clearance.
  bool is_valid_segment(Point2 a, Point2 b) const;
  /// Roadmap vertices [m] (e.g. for drawing it).
  std::vector<Point2> milestones() const;
  /// Roadmap edges and what is known about them at this moment (e.g. for drawing the roadmap;
  /// safe to call while other threads query).
  std::vector<RoadmapEdge> edges() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace safenav::maps
