#pragma once
// What the planner sees, as an image for the operator (issue 19 item 3): each cell of the
// clearance field classed against the robot's disc, z_safe and the route margin, so the UI can
// shade where a goal can be placed and where routes fit. Computed off the control thread (the
// planner thread, once per roadmap), from the same field and the same threshold rule as the
// planner's validity checker (FreeSpace).

#include <cstdint>
#include <vector>

#include "maps/clearance_map.hpp"

namespace safenav::maps {

/// One cell's class; the PNG stores class × 85 as its grey value (0, 85, 170, 255).
enum class ClearanceClass : std::uint8_t {
  Blocked = 0,   ///< an obstacle or blocking unknown cell itself (clearance 0)
  TooClose = 1,  ///< clearance < robot_radius + z_safe: the barriers keep the robot out
  Margin = 2,    ///< < robot_radius + z_safe + margin: the robot may stand here, but no goal
                 ///< can be placed and no route passes
  Free = 3,      ///< >= robot_radius + z_safe + margin: goals and routes fit
};

/// The thresholds of the classes [m].
struct ClearanceBands {
  double robot_radius{0.0};
  double z_safe{0.0};
  double margin{0.0};
  double keep_out() const { return robot_radius + z_safe; }
  double required() const { return robot_radius + z_safe + margin; }
};

/// Classes of every cell, row-major with row 0 = bottom (as ClearanceMap::cells()).
std::vector<ClearanceClass> classify_clearance(const ClearanceMap& field, const ClearanceBands& b);

/// The classes as an 8-bit grey PNG, top row first like the map's own image (grey = class × 85).
std::vector<std::uint8_t> encode_clearance_png(const ClearanceMap& field, const ClearanceBands& b);

}  // namespace safenav::maps
