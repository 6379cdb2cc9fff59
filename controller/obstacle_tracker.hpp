#pragma once
// Moving-obstacle tracker: gives the barrier rows of people (and other small moving things)
// their velocity, so that the QP's obstacle-velocity term (cbf.hpp, closing_speed) acts on the
// live system and not only in simulation (docs/controller.md §3.2).
//
// Per scan: segment the ranges into clusters (Euclidean gap between consecutive returns), keep
// the small ones (person-sized; walls and long segments stay static), estimate each one's
// centre in the odom frame from the robot pose at the scan (so ego-motion is not mistaken for
// obstacle motion), associate clusters with tracks (gated global nearest neighbour), filter
// each track with a constant-velocity Kalman filter, confirm after M hits in N scans, delete
// after K consecutive misses. annotate() then writes the confirmed tracks' velocities, rotated
// into base_link and reduced by the safety policy, into the obstacle rows that lie on them.
//
// Pure computation: fixed capacity, no heap allocation, no I/O; not thread safe.

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "controller/controller_params.hpp"
#include "controller/obstacles.hpp"
#include "controller/pose.hpp"

namespace safenav::controller {

inline constexpr int kMaxTracks = 32;    ///< tracks kept at once (births beyond are dropped)
inline constexpr int kMaxClusters = 64;  ///< small clusters used per scan (the nearest kept)

/// What the rows receive from a track (docs/controller.md §3.2 explains the choice).
enum class VelocityPolicy : int {
  Full = 0,          ///< the estimated velocity as it is
  ApproachOnly = 1,  ///< only its component toward the robot; "moving away" is reported as 0
};

/// Tracker settings (from ControllerParams: tracker_settings()). SI units.
struct TrackerSettings {
  double cluster_gap{0.20};         ///< [m] consecutive returns farther apart start a new cluster
  double max_cluster_width{0.80};   ///< [m] wider clusters are static structure (walls)
  int min_cluster_points{3};        ///< [-] fewer returns: noise, not tracked
  double max_range{8.0};            ///< [m] clusters farther than this are not tracked
  double gate{0.50};                ///< [m] association gate around a track's prediction
  double acceleration_noise{2.0};   ///< [m/s^2] std of the white acceleration (process noise)
  double measurement_noise{0.05};   ///< [m] std of a cluster centre estimate
  double initial_speed_sigma{1.5};  ///< [m/s] velocity std of a new track (unknown velocity)
  int confirm_hits{3};              ///< [-] M: hits needed ...
  int confirm_window{5};            ///< [-] N: ... within the last N scans to confirm
  int max_misses{4};                ///< [-] consecutive scans without a match before deletion
  double min_speed{0.15};           ///< [m/s] noise floor: slower tracks report velocity 0
  double max_scan_gap{0.5};         ///< [s] a longer gap between scans restarts the tracker
  int velocity_policy{static_cast<int>(VelocityPolicy::ApproachOnly)};

  bool operator==(const TrackerSettings&) const = default;
};

/// The tracker's settings implied by the controller parameters (track_* fields).
TrackerSettings tracker_settings(const ControllerParams& p);

/// Every violated invariant of `s`, one message each, e.g. "confirm_hits = 6 is invalid: must
/// be <= confirm_window = 5". Empty means valid.
std::vector<std::string> validation_errors(const TrackerSettings& s);

/// One track, in the odom frame.
struct Track {
  std::uint32_t id{0};      ///< unique while the tracker lives (never 0)
  double x{0.0};            ///< [m] centre, odom
  double y{0.0};            ///< [m]
  double vx{0.0};           ///< [m/s] filtered velocity, odom (not floored)
  double vy{0.0};           ///< [m/s]
  double speed_sigma{0.0};  ///< [m/s] std of each velocity component (filter covariance)
  double width{0.0};        ///< [m] width of the last matched cluster
  bool confirmed{false};
  int misses{0};  ///< consecutive scans without a match
  int age{0};     ///< scans since birth
};

/// A small cluster of the last scan, in beam order.
struct Cluster {
  int first_beam{0};  ///< index range of the returns in the scan (inclusive)
  int last_beam{0};
  double x{0.0};  ///< [m] estimated centre, odom
  double y{0.0};
  double width{0.0};     ///< [m] bounding-box diagonal of the returns
  bool occluded{false};  ///< an end touches a nearer return or the scan edge: centre biased
  int track{-1};         ///< index into tracks() it was matched to, or -1
};

/// A row's velocity [m/s] in base_link axes.
struct RowVelocity {
  double vx{0.0};
  double vy{0.0};
};

enum class TrackerStatus : std::uint8_t {
  Updated,       ///< a new scan was processed
  Repeated,      ///< same stamp as the last scan: nothing changed
  Restarted,     ///< time went backwards or jumped by more than max_scan_gap: tracks cleared,
                 ///< this scan starts new ones
  InvalidInput,  ///< non-finite pose/stamp or malformed scan: every track cleared
};
const char* to_string(TrackerStatus status);

/// Counters of the last update (telemetry, tests).
struct TrackerStats {
  int clusters{0};          ///< clusters found in the scan (all widths)
  int small_clusters{0};    ///< kept as candidates (<= kMaxClusters)
  int dropped_clusters{0};  ///< small clusters beyond kMaxClusters (the farthest)
  int dropped_births{0};    ///< new tracks refused because kMaxTracks were in use
  int confirmed{0};         ///< confirmed tracks after the update
};

class ObstacleTracker {
 public:
  /// Throws std::invalid_argument listing validation_errors(settings) if any.
  explicit ObstacleTracker(const TrackerSettings& settings);

  /// Processes one scan taken at `stamp` [s] with the robot's base_link at `odom_pose` (odom).
  /// The pose must be the one at the scan time (extrapolate_pose() if odometry is newer).
  TrackerStatus update(const ScanView& scan, const Pose2& odom_pose, double stamp);

  /// Writes the velocity of confirmed tracks into the rows lying on their clusters, in
  /// base_link axes and reduced by the policy; every other row gets velocity 0. `row_beams[i]`
  /// is the beam index of rows.items[i] in the last scan (extract_obstacles' output).
  void annotate(ObstacleSet& rows, std::span<const int> row_beams) const;

  /// The velocity [m/s, base_link axes] a row at (x, y) [m, base_link] lying on `track`
  /// receives: 0 below the noise floor, else rotated by the scan's yaw and reduced by the policy.
  RowVelocity row_velocity(double x, double y, const Track& track) const;

  /// Forgets every track (new mission, localisation jump).
  void reset();

  std::span<const Track> tracks() const {
    return {tracks_.data(), static_cast<std::size_t>(num_tracks_)};
  }
  std::span<const Cluster> clusters() const {
    return {clusters_.data(), static_cast<std::size_t>(num_clusters_)};
  }
  const TrackerStats& stats() const { return stats_; }
  const TrackerSettings& settings() const { return settings_; }

 private:
  struct Filter {  // per-axis covariance, identical for x and y (isotropic noise, same history)
    double pxx{0.0}, pxv{0.0}, pvv{0.0};
    std::uint32_t hits{0};  // bit k set: matched (unoccluded) k scans ago
  };
  int segment(const ScanView& scan, const Pose2& odom_pose);
  void predict(double dt);
  void associate();
  void correct_and_manage();

  TrackerSettings settings_;
  std::array<Track, kMaxTracks> tracks_{};
  std::array<Filter, kMaxTracks> filters_{};
  int num_tracks_{0};
  std::array<Cluster, kMaxClusters> clusters_{};
  int num_clusters_{0};
  TrackerStats stats_{};
  std::uint32_t next_id_{1};
  bool have_stamp_{false};
  double last_stamp_{0.0};
  double scan_yaw_{0.0};  ///< [rad] base_link yaw in odom at the last scan
};

/// The pose a unicycle at `pose` with body velocity `velocity` had (dt < 0) or will have
/// (dt > 0) dt seconds away: used to bring odometry to the scan's time.
Pose2 extrapolate_pose(const Pose2& pose, const Twist2& velocity, double dt);

}  // namespace safenav::controller
