#pragma once
// The planner's collision model (internal to safenav_maps): a cell is valid if its clearance is at
// least the required clearance; a point is valid if its cell is; a segment is valid if every cell
// it passes through is. Connected components of the valid cells prove unreachability.
//
// Nothing per cell is stored: validity is read from the shared clearance field, and the valid
// cells are kept as horizontal runs (a 4000 x 4000 building has ~10^5 of them) labelled with their
// 4-connected region by a union-find over overlapping runs of neighbouring rows. Building this is
// one pass over the field, no 16 M-cell mask or label image (see docs/maps.md "Planner").

#include <cstdint>
#include <memory>
#include <vector>

#include "maps/clearance_map.hpp"

namespace safenav::maps {

class FreeSpace {
 public:
  /// `required_clearance` [m] = robot_radius + z_safe + margin.
  FreeSpace(std::shared_ptr<const ClearanceMap> clearance, double required_clearance);

  bool valid_cell(int col, int row) const {
    return frame_.contains(col, row) && cells_[frame_.index(col, row)] >= threshold_;
  }
  bool valid_point(double x, double y) const {
    int col = 0, row = 0;
    return frame_.world_to_cell(x, y, &col, &row) && cells_[frame_.index(col, row)] >= threshold_;
  }
  /// True if every cell the straight segment a-b [m] touches is valid. Sphere tracing: steps as
  /// far as the clearance field proves every touched cell valid, and walks the grid cell by cell
  /// (exact traversal, both neighbours where it passes exactly through a corner) near the limit.
  bool valid_segment(Point2 a, Point2 b) const;
  /// Length fraction of a-b [0, 1] that is valid before the first invalid cell.
  double valid_fraction(Point2 a, Point2 b) const;

  /// 4-connected region of the valid cell containing (x, y), numbered 0, 1, ... in row-major
  /// order of the regions' first cells; -1 if the point is not valid.
  int component(double x, double y) const;
  /// Number of 4-connected regions of valid cells.
  int component_count() const { return component_count_; }
  /// Number of valid cells.
  std::size_t valid_cells() const { return valid_count_; }
  /// The k-th valid cell in row-major order, k < valid_cells() (uniform sampling without
  /// rejection: pick k uniformly).
  void nth_valid_cell(std::uint64_t k, int* col, int* row) const;
  /// Smallest cell box [col0, col1) x [row0, row1) holding every valid cell.
  int col0() const { return col0_; }
  int col1() const { return col1_; }
  int row0() const { return row0_; }
  int row1() const { return row1_; }

  const GridFrame& frame() const { return frame_; }
  const ClearanceMap& clearance() const { return *clearance_; }
  double required_clearance() const { return required_; }

 private:
  /// Valid cells [col0, col1) of one row, and their region.
  struct Run {
    std::int32_t col0, col1, row, component;
  };
  /// Index of the run of row `row` holding `col`, or -1.
  std::int64_t run_at(int col, int row) const;
  bool trace(Point2 ga, Point2 gb) const;

  std::shared_ptr<const ClearanceMap> clearance_;
  GridFrame frame_;
  double required_{0.0};
  const float* cells_{nullptr};  ///< the clearance field [m], row-major
  /// Smallest float f with double(f) >= required_: `cell >= threshold_` is exactly the
  /// double-precision rule `clearance >= required`.
  float threshold_{0.0f};
  std::vector<Run> runs_;                    ///< row-major
  std::vector<std::uint32_t> row_begin_;     ///< runs of row r: runs_[row_begin_[r] .. [r + 1])
  std::vector<std::uint64_t> cells_before_;  ///< valid cells in runs_[0 .. i)
  int component_count_{0};
  std::size_t valid_count_{0};
  int col0_{0}, col1_{0}, row0_{0}, row1_{0};
};

}  // namespace safenav::maps
