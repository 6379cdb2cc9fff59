#pragma once
// A picture of one offline run for diagnosis: the map, every route the planner returned (blue,
// the last one darker), the driven trajectory (green; red where a recovery ran, orange where
// the controller was in its avoidance mode z2), start and goal.

#include <filesystem>

#include "maps/occupancy_map.hpp"
#include "server/mission/mission.hpp"

namespace safenav::arrival {

void draw_run(const maps::OccupancyMap& map, const server::OfflineTrace& trace, Pose2 start,
              Pose2 goal, const std::filesystem::path& png);

}  // namespace safenav::arrival
