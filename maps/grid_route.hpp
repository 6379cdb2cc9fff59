#pragma once
// Fallback route search on the grid itself (internal): A* over valid cells, 8-connected without
// cutting corners. Used when the roadmap misses a narrow passage, so that a route is found
// whenever one exists at the map's resolution (within the query's time limit).

#include <chrono>
#include <cstdint>
#include <stop_token>
#include <utility>
#include <vector>

#include "maps/free_space.hpp"

namespace safenav::maps {

enum class GridRouteStatus { Found, NoRoute, OutOfBudget, Timeout, Cancelled };

/// Cell-centre route from the cell of `start` to the cell of `goal`, both valid points, with
/// `start` and `goal` as first and last points. Every segment is valid in `space`. Gives up with
/// OutOfBudget after expanding `max_cells` cells (a work bound: the outcome does not depend on
/// the machine's load); `deadline` is only a safety net for a starved machine.
GridRouteStatus grid_route(const FreeSpace& space, Point2 start, Point2 goal, std::size_t max_cells,
                           std::chrono::steady_clock::time_point deadline,
                           const std::stop_token& stop, std::vector<Point2>* route,
                           std::size_t* expanded = nullptr);

/// Breadth-first search over valid cells (4-neighbours) from the cell of the valid point `p` to
/// the nearest cell holding a milestone; `milestone_cells` is sorted (cell index, milestone id).
/// On Found, `route` runs from p over cell centres to that milestone's position `milestones[id]`
/// and `*id` is set. Every segment is valid. Bounded like grid_route().
GridRouteStatus grid_link(
    const FreeSpace& space, Point2 p, const std::vector<Point2>& milestones,
    const std::vector<std::pair<std::uint64_t, std::uint32_t>>& milestone_cells,
    std::size_t max_cells, std::chrono::steady_clock::time_point deadline,
    const std::stop_token& stop, std::vector<Point2>* route, std::uint32_t* id,
    std::size_t* expanded = nullptr);

/// Greedy shortcut: from each kept point, jump to the farthest later point still visible.
std::vector<Point2> shortcut_greedy(const FreeSpace& space, const std::vector<Point2>& route);

}  // namespace safenav::maps
