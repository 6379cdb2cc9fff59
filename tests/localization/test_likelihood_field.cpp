// The likelihood field against a brute-force oracle: for every cell, the distance from its
// centre to the nearest obstacle-surface cell's centre (a blocking cell with a free
// 4-neighbour), minus half a cell, capped and quantised; and the spawn cells.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "localization/likelihood_field.hpp"
#include "maps/laser_random.hpp"

namespace safenav::localization {
namespace {

using maps::CellState;

/// A random map: blobs of occupied and unknown cells on free ground.
maps::OccupancyMap random_map(int w, int h, std::uint64_t seed, double res = 0.05,
                              Pose2 origin = {}) {
  maps::Xoshiro256pp rng(seed);
  std::vector<CellState> cells(static_cast<std::size_t>(w * h), CellState::Free);
  for (int blob = 0; blob < 25; ++blob) {
    const int cx = static_cast<int>(rng.uniform() * w);
    const int cy = static_cast<int>(rng.uniform() * h);
    const int rx = 1 + static_cast<int>(rng.uniform() * 6);
    const int ry = 1 + static_cast<int>(rng.uniform() * 6);
    const CellState s = rng.uniform() < 0.7 ? CellState::Occupied : CellState::Unknown;
    for (int y = std::max(0, cy - ry); y < std::min(h, cy + ry); ++y)
      for (int x = std::max(0, cx - rx); x < std::min(w, cx + rx); ++x)
        cells[static_cast<std::size_t>(y * w + x)] = s;
  }
  return maps::OccupancyMap::from_cells(std::move(cells), w, h, res, origin);
}

/// Oracle distance [m] of cell (c, r) to the nearest surface, capped at `cap`.
double oracle_distance(const maps::OccupancyMap& m, int c, int r, bool unknown_blocks, double cap) {
  auto blocking = [&](int x, int y) {
    const CellState s = m.at(x, y);
    return s == CellState::Occupied || (unknown_blocks && s == CellState::Unknown);
  };
  double best = std::numeric_limits<double>::infinity();
  for (int y = 0; y < m.height(); ++y)
    for (int x = 0; x < m.width(); ++x) {
      if (!blocking(x, y)) continue;
      bool surface = false;
      const int nx[4] = {x - 1, x + 1, x, x};
      const int ny[4] = {y, y, y - 1, y + 1};
      for (int k = 0; k < 4; ++k)
        surface = surface || (m.contains(nx[k], ny[k]) && !blocking(nx[k], ny[k]));
      if (surface) best = std::min(best, std::hypot(double(x - c), double(y - r)));
    }
  if (!std::isfinite(best)) return cap;
  return std::min(cap, std::max(0.0, best - 0.5) * m.resolution());
}

TEST(LikelihoodField, EveryCellMatchesABruteForceSurfaceDistance) {
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    for (bool unknown_blocks : {true, false}) {
      const maps::OccupancyMap m = random_map(47 + int(seed), 33, seed, 0.05, {-1.0, 2.0, 0.3});
      const double cap = 0.3;  // small, so that the cap is reached on these maps
      const LikelihoodField f(
          m, cap, unknown_blocks ? maps::UnknownPolicy::Blocking : maps::UnknownPolicy::Free, 0.2);
      int at_cap = 0;
      for (int r = 0; r < m.height(); ++r)
        for (int c = 0; c < m.width(); ++c) {
          const double want = oracle_distance(m, c, r, unknown_blocks, cap);
          const double got = f.level_at(c, r) * f.level_step();
          ASSERT_NEAR(got, want, 0.5 * f.level_step() + 1e-9)
              << "cell " << c << "," << r << " seed " << seed;
          at_cap += f.level_at(c, r) == 255 ? 1 : 0;
          // distance() finds the same cell from the cell's centre.
          const maps::Point2 p = m.cell_center(c, r);
          ASSERT_EQ(f.distance(p.x, p.y), got);
          // Spawn cells: not blocking and at least the clearance from every surface.
          const bool blocks = m.at(c, r) == CellState::Occupied ||
                              (unknown_blocks && m.at(c, r) == CellState::Unknown);
          const double d = oracle_distance(m, c, r, unknown_blocks, 1e9);
          ASSERT_EQ(f.is_spawn_point(p.x, p.y), !blocks && d >= 0.2 - 1e-9) << c << "," << r;
        }
      EXPECT_GT(at_cap, 0);
    }
  }
}

TEST(LikelihoodField, WallInteriorsAndUnknownMarginsAreFarFromASurface) {
  // A 3 m deep unknown margin around a 2 m x 2 m free room: a beam cannot end 1 m into it.
  const int w = 160, h = 160;  // 8 m at 5 cm
  std::vector<CellState> cells(static_cast<std::size_t>(w * h), CellState::Unknown);
  for (int y = 60; y < 100; ++y)
    for (int x = 60; x < 100; ++x) cells[static_cast<std::size_t>(y * w + x)] = CellState::Free;
  const maps::OccupancyMap m = maps::OccupancyMap::from_cells(cells, w, h, 0.05);
  const LikelihoodField f(m);
  EXPECT_EQ(f.level_at(59, 80), 0);                                // the wall's face cell
  EXPECT_NEAR(f.level_at(60, 80) * f.level_step(), 0.025, 0.005);  // half a cell off it
  EXPECT_NEAR(f.level_at(40, 80) * f.level_step(), 0.925, 0.005);  // 19 cells from the face cell
  EXPECT_EQ(f.level_at(-1, 80), 255);                              // off the map: the cap
  EXPECT_EQ(f.distance(std::nan(""), 1.0), f.max_distance());
  EXPECT_EQ(f.distance(-100.0, 1.0), f.max_distance());
}

TEST(LikelihoodField, SpawnCellsEnumerateTheRuns) {
  const maps::OccupancyMap m = random_map(60, 40, 9);
  const LikelihoodField f(m, 2.0, maps::UnknownPolicy::Blocking, 0.1);
  std::uint64_t brute = 0;
  for (int r = 0; r < m.height(); ++r)
    for (int c = 0; c < m.width(); ++c) {
      const maps::Point2 p = m.cell_center(c, r);
      brute += f.is_spawn_point(p.x, p.y) ? 1 : 0;
    }
  ASSERT_EQ(f.spawn_cells(), brute);
  ASSERT_GT(brute, 100u);
  std::uint64_t seen = 0;
  int prev_c = -1, prev_r = -1;
  for (std::uint64_t k = 0; k < f.spawn_cells(); ++k) {
    int c = 0, r = 0;
    f.spawn_cell(k, &c, &r);
    const maps::Point2 p = m.cell_center(c, r);
    ASSERT_TRUE(f.is_spawn_point(p.x, p.y)) << k;
    ASSERT_TRUE(r > prev_r || (r == prev_r && c > prev_c)) << "in order, each once";
    prev_c = c;
    prev_r = r;
    ++seen;
  }
  EXPECT_EQ(seen, brute);
}

TEST(LikelihoodField, RejectsBadArguments) {
  const maps::OccupancyMap m = random_map(20, 20, 1);
  EXPECT_THROW(LikelihoodField(m, 0.0), std::invalid_argument);
  EXPECT_THROW(LikelihoodField(m, 2.0, maps::UnknownPolicy::Blocking, -0.1), std::invalid_argument);
}

}  // namespace
}  // namespace safenav::localization
