#pragma once
// What keepout zones mean for routes: the planner routes on the map with every lethal keepout
// cell made an obstacle (so routes also keep the required clearance from a keepout zone, as
// Nav2's inflation layer does after its KeepoutFilter), and a robot that finds itself inside
// such a zone leaves it by the shortest way first (docs/maps.md "Zones").

#include <vector>

#include "maps/clearance_map.hpp"
#include "maps/occupancy_map.hpp"
#include "maps/zone_mask.hpp"

namespace safenav::maps {

/// `map` with every cell whose centre lies in a lethal keepout cell (ZoneSet::is_keepout) made
/// occupied. Same size, resolution and origin.
OccupancyMap with_keepout(const OccupancyMap& map, const ZoneSet& zones);

/// The shortest way (8-connected over cell centres, then shortened along straight segments) from
/// `start` out of the cells that keep `required` [m] only in `world` (the real map) but not in
/// `planning` (the map with keepout): first point = start, last = the centre of the nearest cell
/// that is valid for planning; every cell passed keeps `required` from the real obstacles.
/// Empty if start is valid for planning already, not valid in `world`, or no way out exists.
std::vector<Point2> keepout_exit(const ClearanceMap& world, const ClearanceMap& planning,
                                 double required, Point2 start);

}  // namespace safenav::maps
