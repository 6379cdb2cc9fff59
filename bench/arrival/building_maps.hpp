#pragma once
// Generated building maps for the arrival benchmark (unseen by the planner's and controller's
// tuning): offices (rooms off a corridor, 1.5-2 m doors, furniture), cluttered halls (pillars,
// boxes, some drawn unknown as SLAM maps do) and 200 m floors of rooms with an unknown band.
// Deterministic per (family, seed): a tiny xorshift generator, no std distributions (whose
// output differs between standard libraries).

#include <string>

#include "maps/occupancy_map.hpp"

namespace safenav::arrival {

enum class Family { Office, Hall, Floor };
const char* to_string(Family family);

/// A generated map and the name the benchmark prints, e.g. "office-s7".
struct BuildingMap {
  std::string name;
  Family family;
  maps::OccupancyMap map;
};

/// 48 m x 32 m at 0.05 m: a 2.4 m corridor, rooms on both sides (front and back room, each
/// with a door of 1.5-2.0 m), desks and cabinets.
BuildingMap office_map(unsigned seed);
/// 40 m x 30 m at 0.05 m: a pillar grid (6 m, jittered), 60 boxes, a quarter unknown.
BuildingMap hall_map(unsigned seed);
/// side_cells x side_cells at 0.05 m (4000: 200 m): 20 m rooms, a door of 1.5-2.0 m in every
/// wall, shelves, and an unknown band across 60 % of the floor.
BuildingMap floor_map(unsigned seed, int side_cells = 4000);

}  // namespace safenav::arrival
