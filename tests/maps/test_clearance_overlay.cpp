// The clearance overlay's classes against a brute-force oracle (nearest blocking cell centre
// minus half a cell, the ClearanceMap contract, computed here), against the planner's own
// validity checker (FreeSpace: a goal can be placed exactly on Free cells), and its PNG decoded
// with OpenCV (top row first, grey = class x 85).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <vector>

#include "maps/clearance_map.hpp"
#include "maps/clearance_overlay.hpp"
#include "maps/free_space.hpp"
#include "maps/occupancy_map.hpp"

namespace safenav::maps {
namespace {

OccupancyMap random_room(std::uint64_t seed, int w, int h) {
  std::mt19937_64 rng(seed);
  std::vector<CellState> cells(static_cast<std::size_t>(w * h), CellState::Free);
  auto at = [&](int c, int r) -> CellState& { return cells[static_cast<std::size_t>(r * w + c)]; };
  for (int c = 0; c < w; ++c) at(c, 0) = at(c, h - 1) = CellState::Occupied;
  for (int r = 0; r < h; ++r) at(0, r) = at(w - 1, r) = CellState::Occupied;
  std::uniform_int_distribution<int> col(1, w - 2), row(1, h - 2);
  for (int i = 0; i < 6; ++i) at(col(rng), row(rng)) = CellState::Occupied;
  return OccupancyMap::from_cells(std::move(cells), w, h, 0.05, {-1.0, 2.0, 0.0});
}

TEST(ClearanceOverlay, ClassesMatchBruteForceDistancesAndThePlannersValidity) {
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    const OccupancyMap map = random_room(seed, 70, 50);
    auto field = std::make_shared<const ClearanceMap>(map);
    const ClearanceBands bands{0.15, 0.1 + 0.02 * static_cast<double>(seed), 0.05};
    const auto classes = classify_clearance(*field, bands);
    const FreeSpace space(field, bands.required());
    const int w = map.width(), h = map.height();
    const double res = map.resolution();
    int counts[4] = {};
    for (int r = 0; r < h; ++r) {
      for (int c = 0; c < w; ++c) {
        double nearest = std::numeric_limits<double>::infinity();
        bool blocked = false;
        for (int rr = 0; rr < h; ++rr) {
          for (int cc = 0; cc < w; ++cc) {
            if (map.at(cc, rr) != CellState::Occupied) continue;
            if (cc == c && rr == r) blocked = true;
            nearest = std::min(nearest, res * std::hypot(cc - c, rr - r));
          }
        }
        const double clearance = blocked ? 0.0 : nearest - 0.5 * res;
        const ClearanceClass expected =
            blocked                               ? ClearanceClass::Blocked
            : clearance < bands.keep_out() - 1e-6 ? ClearanceClass::TooClose
            : clearance < bands.required() - 1e-6 ? ClearanceClass::Margin
                                                  : ClearanceClass::Free;
        const ClearanceClass got = classes[field->frame().index(c, r)];
        // (cells within a micrometre of a band edge may fall either way in float)
        const bool on_edge = std::abs(clearance - bands.keep_out()) < 1e-5 ||
                             std::abs(clearance - bands.required()) < 1e-5;
        if (!on_edge) {
          EXPECT_EQ(got, expected) << "seed " << seed << " cell " << c << "," << r;
        }
        EXPECT_EQ(got == ClearanceClass::Free, space.valid_cell(c, r))
            << "a goal is valid exactly on Free cells (seed " << seed << ")";
        ++counts[static_cast<int>(got)];
      }
    }
    for (int k = 0; k < 4; ++k) EXPECT_GT(counts[k], 0) << "class " << k << " seed " << seed;
  }
}

TEST(ClearanceOverlay, PngHasTheTopRowFirstAndGreyIsClassTimes85) {
  const OccupancyMap map = random_room(7, 40, 30);
  const ClearanceMap field(map);
  const ClearanceBands bands{0.3, 0.2, 0.1};
  const auto classes = classify_clearance(field, bands);
  const auto png = encode_clearance_png(field, bands);
  const cv::Mat img = cv::imdecode(png, cv::IMREAD_UNCHANGED);
  ASSERT_EQ(img.type(), CV_8UC1);
  ASSERT_EQ(img.cols, map.width());
  ASSERT_EQ(img.rows, map.height());
  for (int r = 0; r < map.height(); ++r) {
    for (int c = 0; c < map.width(); ++c) {
      const int grey = img.at<std::uint8_t>(map.height() - 1 - r, c);
      EXPECT_EQ(grey, 85 * static_cast<int>(classes[field.frame().index(c, r)]));
    }
  }
}

}  // namespace
}  // namespace safenav::maps
