#include "localization/likelihood_field.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "localization/surface_distance.hpp"

namespace safenav::localization {

LikelihoodField::LikelihoodField(const maps::OccupancyMap& map, double max_distance,
                                 maps::UnknownPolicy unknown, double spawn_clearance)
    : frame_(map.frame()), max_distance_(max_distance), step_(max_distance / 255.0) {
  if (!(std::isfinite(max_distance) && max_distance > 0.0))
    throw std::invalid_argument("LikelihoodField: max_distance must be > 0 m");
  if (!(std::isfinite(spawn_clearance) && spawn_clearance >= 0.0))
    throw std::invalid_argument("LikelihoodField: spawn_clearance must be >= 0 m");
  const int w = frame_.width;
  const int h = frame_.height;
  const auto cells = map.cells();
  const bool unknown_blocks = unknown == maps::UnknownPolicy::Blocking;
  auto blocking = [&](int c, int r) {
    const maps::CellState s = cells[frame_.index(c, r)];
    return s == maps::CellState::Occupied || (unknown_blocks && s == maps::CellState::Unknown);
  };
  // Surfaces: blocking cells with a free 4-neighbour inside the map.
  std::vector<std::uint8_t> surface(cells.size(), 0);
  for (int r = 0; r < h; ++r) {
    for (int c = 0; c < w; ++c) {
      if (!blocking(c, r)) continue;
      const bool open = (c > 0 && !blocking(c - 1, r)) || (c + 1 < w && !blocking(c + 1, r)) ||
                        (r > 0 && !blocking(c, r - 1)) || (r + 1 < h && !blocking(c, r + 1));
      surface[frame_.index(c, r)] = open ? 1 : 0;
    }
  }
  const std::vector<float> d2 = squared_distance_to_seeds(surface, w, h);
  surface.clear();
  surface.shrink_to_fit();

  levels_.resize(cells.size());
  spawn_.assign(cells.size(), 0);
  const double res = frame_.resolution;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    // Centre-to-centre distance minus half a cell: the distance to the surface cell's near
    // face for axis-aligned neighbours (the clearance contract of docs/maps.md), 0 on a surface.
    const double d =
        d2[i] >= kNoSeed ? max_distance : std::max(0.0, (std::sqrt(double(d2[i])) - 0.5) * res);
    levels_[i] = static_cast<std::uint8_t>(std::min(255.0, std::round(d / step_)));
  }
  for (int r = 0; r < h; ++r) {
    int c = 0;
    while (c < w) {
      auto ok = [&](int cc) {
        const std::size_t i = frame_.index(cc, r);
        const double d = d2[i] >= kNoSeed ? 1e300 : (std::sqrt(double(d2[i])) - 0.5) * res;
        return !blocking(cc, r) && d >= spawn_clearance;
      };
      if (!ok(c)) {
        ++c;
        continue;
      }
      const int start = c;
      while (c < w && ok(c)) spawn_[frame_.index(c++, r)] = 1;
      runs_.push_back({r, start, c - start, spawn_cells_});
      spawn_cells_ += static_cast<std::uint64_t>(c - start);
    }
  }
}

double LikelihoodField::distance(double x, double y) const {
  int c = 0;
  int r = 0;
  if (!frame_.world_to_cell(x, y, &c, &r)) return max_distance_;
  return levels_[frame_.index(c, r)] * step_;
}

void LikelihoodField::spawn_cell(std::uint64_t k, int* col, int* row) const {
  // The last run whose running count is <= k holds it.
  const auto it =
      std::upper_bound(runs_.begin(), runs_.end(), k,
                       [](std::uint64_t v, const SpawnRun& run) { return v < run.before; });
  const SpawnRun& run = *(it - 1);
  *col = run.col + static_cast<int>(k - run.before);
  *row = run.row;
}

bool LikelihoodField::is_spawn_point(double x, double y) const {
  int c = 0;
  int r = 0;
  return frame_.world_to_cell(x, y, &c, &r) && spawn_[frame_.index(c, r)] != 0;
}

}  // namespace safenav::localization
