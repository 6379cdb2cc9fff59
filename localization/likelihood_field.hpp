#pragma once
// The likelihood field of a map (Thrun et al., Probabilistic Robotics §6.4): for every cell,
// the distance from its centre to the nearest obstacle surface, which the sensor model turns
// into the likelihood of a laser endpoint there. Built once per map; immutable; const methods
// are thread safe, so one field can serve several localizers.

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "maps/clearance_map.hpp"
#include "maps/occupancy_map.hpp"

namespace safenav::localization {

/// One horizontal run of cells in which the robot may stand (global localization spreads its
/// particles uniformly over them).
struct SpawnRun {
  int row{0};
  int col{0};               ///< first cell
  int length{0};            ///< [cells]
  std::uint64_t before{0};  ///< spawn cells in all earlier runs
};

class LikelihoodField {
 public:
  /// `unknown` decides whether unknown cells are obstacles (the default, as for the planner and
  /// the simulated laser: docs/maps.md). A *surface* cell is a blocking cell with a free
  /// 4-neighbour: a laser can only end on one, so an endpoint deep inside a wall or an unknown
  /// margin is as unlikely as one in open space. Distances are capped at `max_distance` [m]
  /// and stored in 255 levels of max_distance / 255. Cells at least `spawn_clearance` [m] from
  /// every surface and not blocking are where global localization may put the robot.
  /// Throws std::invalid_argument for a non-positive max_distance or negative spawn_clearance.
  explicit LikelihoodField(const maps::OccupancyMap& map, double max_distance = 2.0,
                           maps::UnknownPolicy unknown = maps::UnknownPolicy::Blocking,
                           double spawn_clearance = 0.3);

  const maps::GridFrame& frame() const { return frame_; }
  double max_distance() const { return max_distance_; }  ///< [m], the cap
  double level_step() const { return step_; }            ///< [m] per level
  static constexpr int kLevels = 256;                    ///< levels 0..255; 255 = the cap

  /// Level of a cell: round(distance / level_step()), at most 255 (also outside the map).
  std::uint8_t level_at(int col, int row) const {
    return frame_.contains(col, row) ? levels_[frame_.index(col, row)] : 255;
  }
  /// Distance [m] to the nearest surface of the cell containing (x, y), quantised; the cap
  /// outside the map or for non-finite input.
  double distance(double x, double y) const;
  /// All levels, row-major, row 0 = bottom (the localizer reads them directly).
  std::span<const std::uint8_t> levels() const { return levels_; }

  /// Cells where the robot may stand, as runs with their running counts.
  std::span<const SpawnRun> spawn_runs() const { return runs_; }
  std::uint64_t spawn_cells() const { return spawn_cells_; }
  /// The k-th spawn cell (k < spawn_cells()), in run order.
  void spawn_cell(std::uint64_t k, int* col, int* row) const;
  /// True if the cell containing (x, y) is a spawn cell.
  bool is_spawn_point(double x, double y) const;

 private:
  maps::GridFrame frame_;
  double max_distance_{2.0};
  double step_{2.0 / 255.0};
  std::vector<std::uint8_t> levels_;
  std::vector<std::uint8_t> spawn_;  ///< per cell: 1 if the robot may stand there
  std::vector<SpawnRun> runs_;
  std::uint64_t spawn_cells_{0};
};

}  // namespace safenav::localization
