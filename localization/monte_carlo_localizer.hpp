#pragma once
// Monte Carlo localization of a differential-drive base with a planar laser on an occupancy
// map (Augmented MCL with KLD-adaptive particle counts; docs/localization.md). Pure
// computation: no threads, no I/O; every buffer is sized at construction, so set_pose(),
// global_localization() and update() never allocate. Deterministic for a given seed and input.
// Not thread safe: one instance per localization thread.

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "controller/obstacles.hpp"
#include "controller/pose.hpp"
#include "localization/kld_bins.hpp"
#include "localization/likelihood_field.hpp"
#include "localization/localization_params.hpp"
#include "localization/motion_model.hpp"
#include "maps/laser_random.hpp"

namespace safenav::localization {

struct Particle {
  double x{0.0};    ///< [m] base_link in the map frame
  double y{0.0};    ///< [m]
  double yaw{0.0};  ///< [rad]
};

/// What the filter believes after its last update.
struct PoseEstimate {
  bool valid{false};  ///< false before the first set_pose() / global_localization()
  Pose2 pose;         ///< base_link in map at the odometry of the last update
  Pose2 map_to_odom;  ///< the odom frame in the map frame (REP-105 map -> odom)
  /// Row-major covariance of (x, y, yaw) over the estimate's mode [m^2, m rad, rad^2].
  std::array<double, 9> covariance{};
  /// [0, 1]: mode_weight x inlier_fraction. Near 1 when one tight hypothesis explains the scan.
  double confidence{0.0};
  double inlier_fraction{0.0};  ///< share of the used beams within inlier_distance at `pose`
  double mode_weight{0.0};      ///< share of the particles' weight in the estimate's mode
  double scan_fit{0.0};         ///< weighted geometric-mean beam likelihood of the last scan
  double fit_slow{0.0};         ///< its slow average (alpha_slow)
  double fit_fast{0.0};         ///< its fast average (alpha_fast)
  double recovery_share{0.0};   ///< share of random particles put in at the last resampling
  int particles{0};             ///< particles now
  int beams{0};                 ///< beams used by the last update
  std::uint64_t updates{0};     ///< filter updates since the last (re)initialisation
};

class MonteCarloLocalizer {
 public:
  /// Throws std::invalid_argument if the parameters are invalid (LocalizationParams::validate)
  /// or the field is null or has no spawn cell.
  MonteCarloLocalizer(std::shared_ptr<const LikelihoodField> field, LocalizationParams params = {},
                      std::uint64_t seed = 1);

  /// Initial pose ("2D pose estimate"): max_particles drawn around `map_pose` (base_link in
  /// map) with independent Gaussian errors (sigma_xy per axis [m], sigma_yaw [rad]), taken
  /// while odometry read `odom_pose`. The next scan is used whatever the motion.
  void set_pose(const Pose2& map_pose, const Pose2& odom_pose, double sigma_xy, double sigma_yaw);
  /// set_pose with the parameters' initial_sigma_xy / initial_sigma_yaw.
  void set_pose(const Pose2& map_pose, const Pose2& odom_pose);
  /// Global localization: global_particles spread uniformly over the spawn cells, headings
  /// uniform. The next scan is used whatever the motion.
  void global_localization(const Pose2& odom_pose);

  /// True if update() with this odometry would run the filter: initialised, and either the
  /// first scan since initialisation or moved update_min_d / turned update_min_a since the last
  /// update. Lets a caller skip preparing a scan that would not be used.
  bool wants_update(const Pose2& odom_pose) const;
  /// Uses the next scan whatever the motion (nav2's request_nomotion_update): lets a robot held
  /// still while its pose is not trusted keep weighing its particles (and drawing recovery
  /// particles) until it re-converges. No effect before the first set_pose / global spread.
  void request_update() { force_update_ = estimate_.valid; }
  /// Motion update from the odometry of the previous update to `odom_pose`, then the sensor
  /// update with `scan` (taken at `odom_pose`), then resampling when due. Returns false (and
  /// changes nothing) if !wants_update(odom_pose). A scan without usable beams, or with a
  /// non-finite or non-positive range_max, leaves the weights as they are.
  bool update(const Pose2& odom_pose, const controller::ScanView& scan);

  const PoseEstimate& estimate() const { return estimate_; }
  /// base_link in map for an odometry reading: map_to_odom composed with it.
  Pose2 map_pose(const Pose2& odom_pose) const { return compose(estimate_.map_to_odom, odom_pose); }
  std::span<const Particle> particles() const { return {particles_.data(), count_}; }
  std::span<const double> weights() const { return {weights_.data(), count_}; }
  const LocalizationParams& params() const { return params_; }
  const LikelihoodField& field() const { return *field_; }

 private:
  void reset_filter(const Pose2& odom_pose);
  Particle random_particle();
  void rebuild_table(double range_max);
  double scan_log_likelihood(const Particle& p, int beams) const;
  int inliers(const Pose2& pose, int beams) const;
  void update_estimate(const Pose2& odom_pose, int beams);
  void resample(double recovery_share);

  std::shared_ptr<const LikelihoodField> field_;
  LocalizationParams params_;
  MotionNoise noise_;
  maps::Xoshiro256pp rng_;
  maps::ZigguratNormal normal_;

  std::vector<Particle> particles_;  ///< capacity global_particles
  std::vector<Particle> scratch_;    ///< resampling target, same capacity
  std::vector<double> weights_;      ///< normalised, sum 1
  std::vector<double> log_likelihood_;
  std::size_t count_{0};
  KldBins bins_;

  std::vector<double> beam_x_, beam_y_;                   ///< selected endpoints in base_link [m]
  std::vector<double> grid_x_, grid_y_;                   ///< the same in grid units [cells]
  std::array<float, LikelihoodField::kLevels> log_pz_{};  ///< per field level
  double table_range_max_{-1.0};
  int inlier_level_{0};

  Pose2 last_odom_;
  bool force_update_{false};
  PoseEstimate estimate_;
};

}  // namespace safenav::localization
