#pragma once
// A way onto the route-valid cells for a start that is not on them (internal to safenav_maps).
// The controller keeps robot_radius + z_safe from what the laser sees, the route wants more,
// and on the real base the pose estimate drifts from the true pose: a re-plan after a stall may
// start anywhere in free space, closer to a mapped wall than the route allows. Refusing it
// would fail the goal exactly when a new route is needed. Like Nav2's planners, which accept a
// start in the inflation zone, the route then begins with a short escape that never gets
// nearer an obstacle than the start already is. See docs/maps.md "Starts off the route cells".

#include <vector>

#include "maps/free_space.hpp"

namespace safenav::maps {

/// The shortest 8-connected cell path from `start` to a route-valid cell of region
/// `component` (FreeSpace::component; -1 = any region), through free cells whose clearance is
/// at least the start cell's own (less half a cell, the field's discretisation), at most
/// `max_distance` [m] away; then shortened by straight steps that keep the same clearance
/// floor. First = `start` exactly, last = the centre of the valid cell reached. Empty if the
/// start is outside the map, not in a free cell, or no such path exists.
std::vector<Point2> escape_path(const FreeSpace& space, Point2 start, int component,
                                double max_distance);

}  // namespace safenav::maps
