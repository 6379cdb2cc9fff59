#pragma once
// Obstacles as the controller sees them: a bounded set of discs in base_link, reduced from a
// laser scan (one barrier row each, controller-notes.md §6 "Many obstacles").

#include <array>
#include <cstddef>
#include <span>

#include "controller/pose.hpp"

namespace safenav::controller {

inline constexpr int kMaxObstacles = 32;

/// A disc obstacle in base_link.
struct Obstacle {
  double x{0.0};       ///< [m] centre, base_link
  double y{0.0};       ///< [m]
  double radius{0.0};  ///< [m]
  double vx{0.0};      ///< [m/s] velocity in base_link axes (0 for laser points)
  double vy{0.0};      ///< [m/s]
  bool person{false};  ///< on a confirmed track of the tracker: kept at z_safe_person
};

/// Fixed-capacity obstacle list (no heap allocation).
struct ObstacleSet {
  std::array<Obstacle, kMaxObstacles> items{};
  int size{0};

  /// Appends if there is room; returns false when full.
  bool push(const Obstacle& o) {
    if (size >= kMaxObstacles) return false;
    items[static_cast<std::size_t>(size++)] = o;
    return true;
  }
  std::span<const Obstacle> view() const {
    return {items.data(), static_cast<std::size_t>(size < 0 ? 0 : size)};
  }
};

/// A laser scan, viewed (not copied): ranges[i] is at angle angle_min + i * angle_increment in
/// the sensor frame; the sensor sits at `sensor_pose` in base_link. Non-finite ranges and ranges
/// outside [range_min, range_max] are no return.
struct ScanView {
  std::span<const float> ranges;
  double angle_min{0.0};        ///< [rad]
  double angle_increment{0.0};  ///< [rad], may be negative
  double range_min{0.0};        ///< [m]
  double range_max{0.0};        ///< [m]
  Pose2 sensor_pose{};          ///< sensor frame in base_link
};

/// Settings of the reduction (taken from ControllerParams).
struct ExtractionSettings {
  int sectors{32};              ///< equal angular sectors over the scan's field of view
  double influence_range{4.0};  ///< [m] returns beyond this are ignored
  double point_radius{0.02};    ///< [m] radius given to each kept point
};

/// Beam index (into ScanView::ranges) of each row, in the rows' order: lets the tracker give
/// the rows lying on a tracked cluster its velocity.
using RowBeams = std::array<int, kMaxObstacles>;

/// Keeps the nearest return of each angular sector (at most min(sectors, kMaxObstacles)
/// obstacles, velocity zero). Sectors without a return produce nothing. A malformed view
/// (non-finite angles, zero increment) yields an empty set. If `beams` is given, (*beams)[i]
/// is the beam of row i (entries past the set's size are -1).
ObstacleSet extract_obstacles(const ScanView& scan, const ExtractionSettings& settings,
                              RowBeams* beams = nullptr);

}  // namespace safenav::controller
