#pragma once
// Route smoothing with clearance (internal to safenav_maps): the shortest route grazes every
// corner at exactly the required clearance, where the controller's barriers are nearly active
// and its avoidance mode (z2) takes over. An elastic band moves the route's points away from
// walls up to a preferred clearance where there is room, and rounds corners, never letting a
// segment leave the valid cells; then collinear points are dropped again. See docs/maps.md
// "Route smoothing".

#include <vector>

#include "maps/free_space.hpp"

namespace safenav::maps {

/// The smoothed route from route.front() to route.back() (both kept exactly). Every segment of
/// the result is valid in `space` (checked exactly, as the planner's). `preferred` [m] >= the
/// space's required clearance; `max_points` bounds the result's size (the tolerance of the
/// final thinning grows until it fits).
std::vector<Point2> smooth_route(const FreeSpace& space, const std::vector<Point2>& route,
                                 double preferred, std::size_t max_points);

}  // namespace safenav::maps
