#pragma once
// Every parameter of the Monte Carlo localizer, with its unit, default and valid range
// (docs/localization.md lists them with the reasons for the defaults). Defaults follow nav2_amcl
// where the issue names it as the anchor; departures are marked.

#include <numbers>

namespace safenav::localization {

struct LocalizationParams {
  // --- Likelihood-field sensor model ---
  double z_hit{0.5};         ///< [-] weight of the Gaussian around the map's surfaces, (0, 1]
  double z_rand{0.5};        ///< [-] weight of the uniform over [0, range_max), [0, 1]
  double sigma_hit{0.2};     ///< [m] std dev of the endpoint's distance to a surface, > 0
  int max_beams{60};         ///< beams used per update, evenly spread over the valid ones, >= 1
  double max_distance{2.0};  ///< [m] the field's cap (nav2 laser_likelihood_max_dist), > 0
  /// [-] exponent of each particle's scan likelihood, (0, 1]: 1 = beams independent. Beams of a
  /// scan are not independent (map detail, glass, people), and with 1 the filter collapses
  /// onto one particle after a single scan; below 1 it keeps neighbouring hypotheses.
  double likelihood_exponent{0.5};
  /// [m] an endpoint this close to a surface counts as agreeing with the map (confidence)
  double inlier_distance{0.15};

  // --- Odometry motion model (Thrun et al., Probabilistic Robotics, table 5.6; nav2's
  // DifferentialMotionModel): variances of the three motion parts grow with rotation [rad]
  // and translation [m]. All >= 0.
  double alpha1{0.2};  ///< [rad^2/rad^2] rotation noise from rotation
  double alpha2{0.2};  ///< [rad^2/m^2] rotation noise from translation
  double alpha3{0.2};  ///< [m^2/m^2] translation noise from translation
  double alpha4{0.2};  ///< [m^2/rad^2] translation noise from rotation

  // --- Particles ---
  int min_particles{500};    ///< KLD lower bound, >= 1
  int max_particles{2000};   ///< KLD upper bound, >= min_particles
  double kld_epsilon{0.05};  ///< [-] KLD error bound (nav2 pf_err), > 0
  double kld_z{0.99};        ///< [-] standard normal quantile in Fox's bound (nav2 pf_z), > 0
  double kld_bin_xy{0.5};    ///< [m] histogram bin side for the KLD count, > 0
  double kld_bin_yaw{std::numbers::pi / 18.0};  ///< [rad] histogram bin (10 deg), > 0
  /// [-] below this confidence the particle count stays at max_particles, [0, 1]: KLD's bound
  /// assumes the particles already represent the posterior, and one still split between
  /// hypotheses (after a global spread or a kidnap) is not represented by 500.
  double uncertain_confidence{0.8};
  /// [-] resample when the effective sample size falls below this share of the particles, or
  /// when recovery particles are due; (0, 1]. 1 = every update (nav2's resample_interval 1).
  double resample_threshold{0.5};

  // --- Recovery (Augmented MCL, Probabilistic Robotics table 8.3) ---
  double alpha_slow{0.001};  ///< [-] slow average of the scan fit, [0, 1), < alpha_fast
  double alpha_fast{0.1};    ///< [-] fast average of the scan fit, [0, 1)
  /// [-] largest share of particles replaced by random ones in one update, [0, 1]
  double max_recovery_share{0.5};

  // --- Global localization ---
  /// Particles of the uniform spread over free space (the first update brings them down to
  /// max_particles), >= max_particles. Departure: nav2 spreads max_particles.
  int global_particles{50000};
  /// [m] poses closer than this to a surface are impossible for the robot and not spread, >= 0
  double spawn_clearance{0.3};

  // --- When to update ---
  double update_min_d{0.25};  ///< [m] odometry translation since the last update, >= 0
  double update_min_a{0.2};   ///< [rad] odometry rotation since the last update, >= 0

  // --- Initial pose ---
  double initial_sigma_xy{0.5};                       ///< [m] per axis, >= 0
  double initial_sigma_yaw{std::numbers::pi / 12.0};  ///< [rad], >= 0

  /// Throws std::invalid_argument naming the first invalid field, its value and rule.
  void validate() const;
};

}  // namespace safenav::localization
