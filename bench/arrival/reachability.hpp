#pragma once
// The arrival benchmark's ground truth, independent of the roadmap: which cells a disc of a
// given clearance can reach (4-connected components of the clearance field at map resolution,
// a flood fill of our own), random start/goal pairs it says are reachable, and the shortest
// clearance-keeping path length between them (grid A* + line-of-sight shortening).

#include <cstdint>
#include <memory>
#include <vector>

#include "controller/pose.hpp"
#include "maps/clearance_map.hpp"

namespace safenav::maps {
class FreeSpace;
}

namespace safenav::arrival {

using maps::Point2;

class ReachOracle {
 public:
  /// Components of the cells whose clearance is >= `corridor` [m].
  ReachOracle(std::shared_ptr<const maps::ClearanceMap> clearance, double corridor);
  ~ReachOracle();
  ReachOracle(const ReachOracle&) = delete;
  ReachOracle& operator=(const ReachOracle&) = delete;
  /// Component of the cell of (x, y), -1 if the cell is not in the corridor set.
  int label(double x, double y) const;
  bool connected(Point2 a, Point2 b) const {
    const int la = label(a.x, a.y);
    return la >= 0 && la == label(b.x, b.y);
  }
  double corridor() const { return corridor_; }
  const maps::ClearanceMap& clearance() const { return *clearance_; }
  std::size_t cells() const { return cells_.size(); }
  /// Cell centres [m] of the corridor set.
  Point2 cell(std::size_t k) const;
  /// The planner's cell model at the corridor clearance (for the reference path length only).
  const maps::FreeSpace& space() const { return *space_; }

 private:
  std::shared_ptr<const maps::ClearanceMap> clearance_;
  double corridor_;
  std::vector<std::int32_t> labels_;  ///< per map cell, -1 outside the corridor set
  std::vector<std::uint32_t> cells_;  ///< indices of corridor cells (for sampling)
  std::unique_ptr<maps::FreeSpace> space_;
};

struct PosePair {
  Pose2 start;
  Pose2 goal;
  double shortest{0.0};  ///< [m] shortest path keeping the oracle's corridor clearance
};

/// `count` pairs: both ends at cells with clearance >= end_clearance, in one component of the
/// oracle, at least `min_distance` apart (straight line), random headings; deterministic in
/// `seed`. Fewer if the map holds fewer such pairs (after a bounded number of draws).
std::vector<PosePair> draw_pairs(const ReachOracle& oracle, int count, double end_clearance,
                                 double min_distance, std::uint64_t seed);

/// Shortest path length [m] between two corridor points keeping the oracle's clearance:
/// 8-connected grid A*, then shortened along lines of sight (an any-angle path within a few
/// per cent of the true shortest). Negative if none (cannot happen for connected points).
double shortest_path_length(const ReachOracle& oracle, Point2 a, Point2 b);

}  // namespace safenav::arrival
