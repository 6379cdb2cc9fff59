#include "localization/localization_params.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace safenav::localization {
namespace {

void require(bool ok, const char* field, double value, const char* rule) {
  if (ok) return;
  std::ostringstream m;
  m << "localization parameter " << field << " = " << value << ": must be " << rule;
  throw std::invalid_argument(m.str());
}

bool finite(double v) { return std::isfinite(v); }

}  // namespace

void LocalizationParams::validate() const {
  require(finite(z_hit) && z_hit > 0.0 && z_hit <= 1.0, "z_hit", z_hit, "in (0, 1]");
  require(finite(z_rand) && z_rand >= 0.0 && z_rand <= 1.0, "z_rand", z_rand, "in [0, 1]");
  require(finite(sigma_hit) && sigma_hit > 0.0, "sigma_hit", sigma_hit, "> 0 m");
  require(max_beams >= 1, "max_beams", max_beams, ">= 1");
  require(finite(max_distance) && max_distance > 0.0, "max_distance", max_distance, "> 0 m");
  require(finite(likelihood_exponent) && likelihood_exponent > 0.0 && likelihood_exponent <= 1.0,
          "likelihood_exponent", likelihood_exponent, "in (0, 1]");
  require(finite(inlier_distance) && inlier_distance > 0.0, "inlier_distance", inlier_distance,
          "> 0 m");
  require(finite(alpha1) && alpha1 >= 0.0, "alpha1", alpha1, ">= 0");
  require(finite(alpha2) && alpha2 >= 0.0, "alpha2", alpha2, ">= 0");
  require(finite(alpha3) && alpha3 >= 0.0, "alpha3", alpha3, ">= 0");
  require(finite(alpha4) && alpha4 >= 0.0, "alpha4", alpha4, ">= 0");
  require(min_particles >= 1, "min_particles", min_particles, ">= 1");
  require(max_particles >= min_particles, "max_particles", max_particles, ">= min_particles");
  require(finite(kld_epsilon) && kld_epsilon > 0.0, "kld_epsilon", kld_epsilon, "> 0");
  require(finite(kld_z) && kld_z > 0.0, "kld_z", kld_z, "> 0");
  require(finite(kld_bin_xy) && kld_bin_xy > 0.0, "kld_bin_xy", kld_bin_xy, "> 0 m");
  require(finite(kld_bin_yaw) && kld_bin_yaw > 0.0, "kld_bin_yaw", kld_bin_yaw, "> 0 rad");
  require(
      finite(uncertain_confidence) && uncertain_confidence >= 0.0 && uncertain_confidence <= 1.0,
      "uncertain_confidence", uncertain_confidence, "in [0, 1]");
  require(finite(resample_threshold) && resample_threshold > 0.0 && resample_threshold <= 1.0,
          "resample_threshold", resample_threshold, "in (0, 1]");
  require(finite(alpha_slow) && alpha_slow >= 0.0 && alpha_slow < 1.0, "alpha_slow", alpha_slow,
          "in [0, 1)");
  require(finite(alpha_fast) && alpha_fast >= 0.0 && alpha_fast < 1.0, "alpha_fast", alpha_fast,
          "in [0, 1)");
  require(alpha_slow == 0.0 || alpha_slow < alpha_fast, "alpha_slow", alpha_slow,
          "< alpha_fast (or 0: recovery off)");
  require(finite(max_recovery_share) && max_recovery_share >= 0.0 && max_recovery_share <= 1.0,
          "max_recovery_share", max_recovery_share, "in [0, 1]");
  require(global_particles >= max_particles, "global_particles", global_particles,
          ">= max_particles");
  require(finite(spawn_clearance) && spawn_clearance >= 0.0, "spawn_clearance", spawn_clearance,
          ">= 0 m");
  require(finite(update_min_d) && update_min_d >= 0.0, "update_min_d", update_min_d, ">= 0 m");
  require(finite(update_min_a) && update_min_a >= 0.0, "update_min_a", update_min_a, ">= 0 rad");
  require(finite(initial_sigma_xy) && initial_sigma_xy >= 0.0, "initial_sigma_xy", initial_sigma_xy,
          ">= 0 m");
  require(finite(initial_sigma_yaw) && initial_sigma_yaw >= 0.0, "initial_sigma_yaw",
          initial_sigma_yaw, ">= 0 rad");
}

}  // namespace safenav::localization
