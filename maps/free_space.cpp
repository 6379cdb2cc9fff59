#include "maps/free_space.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <opencv2/imgproc.hpp>

namespace safenav::maps {

namespace {

/// Smallest float f with double(f) >= v (v >= 0).
float float_at_least(double v) {
  float f = static_cast<float>(v);
  if (static_cast<double>(f) < v) f = std::nextafter(f, std::numeric_limits<float>::infinity());
  return f;
}

std::uint32_t find_root(std::vector<std::uint32_t>& parent, std::uint32_t i) {
  while (parent[i] != i) {
    parent[i] = parent[parent[i]];  // path halving
    i = parent[i];
  }
  return i;
}

}  // namespace

FreeSpace::FreeSpace(std::shared_ptr<const ClearanceMap> clearance, double required_clearance)
    : clearance_(std::move(clearance)),
      frame_(clearance_->frame()),
      required_(required_clearance),
      cells_(clearance_->cells().data()),
      threshold_(float_at_least(required_clearance)) {
  const int w = frame_.width;
  const int h = frame_.height;
  // Runs of valid cells, row by row: the only pass over the 16 M cells of a big map.
  row_begin_.resize(static_cast<std::size_t>(h) + 1);
  for (int r = 0; r < h; ++r) {
    row_begin_[static_cast<std::size_t>(r)] = static_cast<std::uint32_t>(runs_.size());
    const float* row = cells_ + frame_.index(0, r);
    int c = 0;
    while (c < w) {
      while (c < w && !(row[c] >= threshold_)) ++c;
      if (c == w) break;
      const int begin = c;
      while (c < w && row[c] >= threshold_) ++c;
      runs_.push_back({begin, c, r, 0});
    }
  }
  row_begin_[static_cast<std::size_t>(h)] = static_cast<std::uint32_t>(runs_.size());

  // 4-connected regions: runs of neighbouring rows that share a column are connected.
  std::vector<std::uint32_t> parent(runs_.size());
  for (std::uint32_t i = 0; i < parent.size(); ++i) parent[i] = i;
  for (int r = 1; r < h; ++r) {
    std::uint32_t i = row_begin_[static_cast<std::size_t>(r) - 1];
    std::uint32_t j = row_begin_[static_cast<std::size_t>(r)];
    const std::uint32_t i_end = j, j_end = row_begin_[static_cast<std::size_t>(r) + 1];
    while (i < i_end && j < j_end) {
      if (runs_[i].col0 < runs_[j].col1 && runs_[j].col0 < runs_[i].col1) {
        const std::uint32_t a = find_root(parent, i), b = find_root(parent, j);
        if (a != b) parent[std::max(a, b)] = std::min(a, b);  // root = the region's first run
      }
      if (runs_[i].col1 < runs_[j].col1) {
        ++i;
      } else {
        ++j;
      }
    }
  }
  cells_before_.resize(runs_.size() + 1);
  std::vector<std::int32_t> label(runs_.size(), -1);
  col0_ = w;
  row0_ = h;
  for (std::uint32_t i = 0; i < runs_.size(); ++i) {
    Run& run = runs_[i];
    const std::uint32_t root = find_root(parent, i);
    if (label[root] < 0) label[root] = component_count_++;
    run.component = label[root];
    cells_before_[i] = valid_count_;
    valid_count_ += static_cast<std::size_t>(run.col1 - run.col0);
    col0_ = std::min(col0_, run.col0);
    col1_ = std::max(col1_, run.col1);
    row0_ = std::min(row0_, run.row);
    row1_ = std::max(row1_, run.row + 1);
  }
  cells_before_[runs_.size()] = valid_count_;
  if (valid_count_ == 0) col0_ = row0_ = 0;
}

std::int64_t FreeSpace::run_at(int col, int row) const {
  if (!frame_.contains(col, row)) return -1;
  const auto first = runs_.begin() + row_begin_[static_cast<std::size_t>(row)];
  const auto last = runs_.begin() + row_begin_[static_cast<std::size_t>(row) + 1];
  // First run starting after col; the one before it is the only candidate.
  auto it = std::upper_bound(first, last, col, [](int c, const Run& r) { return c < r.col0; });
  if (it == first) return -1;
  --it;
  return col < it->col1 ? it - runs_.begin() : -1;
}

int FreeSpace::component(double x, double y) const {
  int col = 0, row = 0;
  if (!frame_.world_to_cell(x, y, &col, &row)) return -1;
  const std::int64_t i = run_at(col, row);
  return i < 0 ? -1 : runs_[static_cast<std::size_t>(i)].component;
}

void FreeSpace::nth_valid_cell(std::uint64_t k, int* col, int* row) const {
  // Last run whose first cell is at or before k.
  const auto it = std::upper_bound(cells_before_.begin(), cells_before_.end() - 1, k) - 1;
  const Run& run = runs_[static_cast<std::size_t>(it - cells_before_.begin())];
  *col = run.col0 + static_cast<int>(k - *it);
  *row = run.row;
}

namespace {

/// Walks the cells of segment a-b in grid coordinates, calling visit(col, row, t) with t in
/// [0, 1] the segment parameter where the cell is entered; stops early when visit returns false.
/// At an exact corner crossing both side cells are visited too (supercover).
template <typename Visit>
bool walk_cells(Point2 a, Point2 b, Visit visit) {
  int col = static_cast<int>(std::floor(a.x));
  int row = static_cast<int>(std::floor(a.y));
  const int end_col = static_cast<int>(std::floor(b.x));
  const int end_row = static_cast<int>(std::floor(b.y));
  if (!visit(col, row, 0.0)) return false;
  const double dx = b.x - a.x;
  const double dy = b.y - a.y;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const int step_x = dx > 0 ? 1 : -1;
  const int step_y = dy > 0 ? 1 : -1;
  const double delta_x = dx != 0 ? std::abs(1.0 / dx) : kInf;
  const double delta_y = dy != 0 ? std::abs(1.0 / dy) : kInf;
  double next_x = dx != 0 ? ((dx > 0 ? col + 1 : col) - a.x) / dx : kInf;
  double next_y = dy != 0 ? ((dy > 0 ? row + 1 : row) - a.y) / dy : kInf;
  // The number of crossings in x and in y is known from the end cells; counting them keeps the
  // walk on track when rounding makes next_x / next_y disagree with the end cell.
  int left_x = std::abs(end_col - col);
  int left_y = std::abs(end_row - row);
  while (left_x > 0 || left_y > 0) {
    const bool go_x = left_x > 0 && (left_y == 0 || next_x < next_y);
    const bool go_y = left_y > 0 && (left_x == 0 || next_y < next_x);
    if (go_x) {
      col += step_x;
      --left_x;
      if (!visit(col, row, next_x)) return false;
      next_x += delta_x;
    } else if (go_y) {
      row += step_y;
      --left_y;
      if (!visit(col, row, next_y)) return false;
      next_y += delta_y;
    } else {  // exactly through a corner: touch both neighbours, then the diagonal cell
      if (!visit(col + step_x, row, next_x) || !visit(col, row + step_y, next_y)) return false;
      col += step_x;
      row += step_y;
      --left_x;
      --left_y;
      if (!visit(col, row, next_x)) return false;
      next_x += delta_x;
      next_y += delta_y;
    }
  }
  return true;
}

}  // namespace

bool FreeSpace::valid_segment(Point2 a, Point2 b) const {
  if (!std::isfinite(a.x) || !std::isfinite(a.y) || !std::isfinite(b.x) || !std::isfinite(b.y)) {
    return false;
  }
  if (!valid_point(a.x, a.y) || !valid_point(b.x, b.y)) return false;
  // The midpoint's cell is one the segment touches, so this changes no answer; most invalid
  // roadmap edges cross a wall or shelf whose blocked band covers their middle, so it often
  // answers far sooner than the trace from a.
  if (!valid_point(0.5 * (a.x + b.x), 0.5 * (a.y + b.y))) return false;
  return trace(frame_.world_to_grid(a.x, a.y), frame_.world_to_grid(b.x, b.y));
}

// Why a step is safe: the Euclidean distance transform is 1-Lipschitz between cell centres, so
// every cell whose centre lies within s cells of the centre of a cell c with clearance
// required + s * resolution is valid. A cell the segment touches within t of the current point p
// holds a segment point q with |q - p| <= t, its centre is within sqrt(2)/2 of q and p within
// sqrt(2)/2 of c's centre: so it is valid if t <= s - sqrt(2). Where that is under a cell, a few
// cells are walked exactly (the same traversal as a pure grid walk), then tracing resumes.
bool FreeSpace::trace(Point2 ga, Point2 gb) const {
  constexpr int kWalkCells = 8;
  const double dx = gb.x - ga.x, dy = gb.y - ga.y;
  const double length = std::sqrt(dx * dx + dy * dy);  // [cells]
  if (length == 0.0) return true;                      // one point, its cell checked by the caller
  const double ux = dx / length, uy = dy / length;
  const double inv_res = 1.0 / frame_.resolution;
  double t = 0.0;  // [cells] along the segment
  for (;;) {
    const Point2 p{ga.x + t * ux, ga.y + t * uy};
    const int col = static_cast<int>(std::floor(p.x)), row = static_cast<int>(std::floor(p.y));
    if (frame_.contains(col, row)) {
      const double c = cells_[frame_.index(col, row)];
      // Slack [cells], shaved by more than the float rounding of the field (~1e-7 relative).
      const double step = (c - required_) * inv_res * (1.0 - 1e-5) - 1e-3 - std::numbers::sqrt2;
      if (step >= 1.0) {
        t += step;
        if (t >= length) return true;
        continue;
      }
    }
    int visited = 0;
    double resume = 0.0;  // fraction of p..gb where the walk stopped for the cell limit
    bool limited = false;
    const bool ok = walk_cells(p, gb, [&](int cc, int rr, double f) {
      if (!valid_cell(cc, rr)) return false;
      if (++visited > kWalkCells) {
        limited = true;
        resume = f;
        return false;
      }
      return true;
    });
    if (ok) return true;
    if (!limited) return false;
    const double next = t + resume * (length - t);
    if (!(next > t))
      return walk_cells(p, gb, [this](int cc, int rr, double) { return valid_cell(cc, rr); });
    t = next;
  }
}

double FreeSpace::valid_fraction(Point2 a, Point2 b) const {
  if (!valid_point(a.x, a.y)) return 0.0;
  const Point2 ga = frame_.world_to_grid(a.x, a.y);
  const Point2 gb = frame_.world_to_grid(b.x, b.y);
  double last = 1.0;
  walk_cells(ga, gb, [&](int c, int r, double t) {
    if (valid_cell(c, r)) return true;
    last = t;
    return false;
  });
  return std::clamp(last, 0.0, 1.0);
}

}  // namespace safenav::maps
