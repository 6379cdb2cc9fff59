#include "localization/monte_carlo_localizer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "localization/beam_selection.hpp"

namespace safenav::localization {
namespace {

/// The estimate's mode: particles within this distance [m] and heading [rad] of the mode's
/// mean. Wide enough for the spread after a 0.5 m / 15 deg initial pose, narrow enough to keep
/// a second hypothesis (the next room, the mirrored corridor) out of the mean.
constexpr double kModeRadius = 1.0;
constexpr double kModeYaw = 0.5;

}  // namespace

MonteCarloLocalizer::MonteCarloLocalizer(std::shared_ptr<const LikelihoodField> field,
                                         LocalizationParams params, std::uint64_t seed)
    : field_(std::move(field)),
      params_(params),
      noise_{params.alpha1, params.alpha2, params.alpha3, params.alpha4},
      rng_(seed),
      bins_(params.max_particles) {
  params_.validate();
  if (!field_) throw std::invalid_argument("MonteCarloLocalizer: no likelihood field");
  if (field_->spawn_cells() == 0)
    throw std::invalid_argument("MonteCarloLocalizer: the map has no cell the robot can stand in");
  const auto capacity = static_cast<std::size_t>(params_.global_particles);
  particles_.resize(capacity);
  scratch_.resize(capacity);
  weights_.resize(capacity);
  log_likelihood_.resize(capacity);
  const auto beams = static_cast<std::size_t>(params_.max_beams);
  beam_x_.resize(beams);
  beam_y_.resize(beams);
  grid_x_.resize(beams);
  grid_y_.resize(beams);
  inlier_level_ =
      static_cast<int>(std::floor(params_.inlier_distance / field_->level_step() + 1e-9));
}

void MonteCarloLocalizer::reset_filter(const Pose2& odom_pose) {
  last_odom_ = odom_pose;
  force_update_ = true;
  estimate_ = PoseEstimate{};
  estimate_.valid = true;
  estimate_.particles = static_cast<int>(count_);
  std::fill_n(weights_.begin(), count_, 1.0 / static_cast<double>(count_));
}

void MonteCarloLocalizer::set_pose(const Pose2& map_pose, const Pose2& odom_pose, double sigma_xy,
                                   double sigma_yaw) {
  count_ = static_cast<std::size_t>(params_.max_particles);
  for (std::size_t i = 0; i < count_; ++i) {
    particles_[i] = {map_pose.x + sigma_xy * normal_(rng_), map_pose.y + sigma_xy * normal_(rng_),
                     wrap_angle(map_pose.yaw + sigma_yaw * normal_(rng_))};
  }
  reset_filter(odom_pose);
  // Until a scan has been weighed, the estimate is the pose given.
  estimate_.pose = map_pose;
  estimate_.map_to_odom = compose(map_pose, inverse(odom_pose));
  estimate_.covariance = {sigma_xy * sigma_xy,  0, 0, 0, sigma_xy * sigma_xy, 0, 0, 0,
                          sigma_yaw * sigma_yaw};
  estimate_.mode_weight = 1.0;
}

void MonteCarloLocalizer::set_pose(const Pose2& map_pose, const Pose2& odom_pose) {
  set_pose(map_pose, odom_pose, params_.initial_sigma_xy, params_.initial_sigma_yaw);
}

Particle MonteCarloLocalizer::random_particle() {
  const LikelihoodField& f = *field_;
  // Uniform over spawn cells, then uniform within the cell, heading uniform.
  const auto k = static_cast<std::uint64_t>(rng_.uniform() * static_cast<double>(f.spawn_cells()));
  int col = 0;
  int row = 0;
  f.spawn_cell(std::min(k, f.spawn_cells() - 1), &col, &row);
  const maps::Point2 p = f.frame().grid_to_world(col + rng_.uniform(), row + rng_.uniform());
  return {p.x, p.y, wrap_angle((2.0 * rng_.uniform() - 1.0) * std::numbers::pi)};
}

void MonteCarloLocalizer::global_localization(const Pose2& odom_pose) {
  count_ = static_cast<std::size_t>(params_.global_particles);
  for (std::size_t i = 0; i < count_; ++i) particles_[i] = random_particle();
  reset_filter(odom_pose);
  estimate_.mode_weight = 0.0;
  estimate_.covariance = {1e6, 0, 0, 0, 1e6, 0, 0, 0, std::numbers::pi * std::numbers::pi / 3.0};
}

bool MonteCarloLocalizer::wants_update(const Pose2& odom_pose) const {
  if (!estimate_.valid) return false;
  if (force_update_) return true;
  const double d = std::hypot(odom_pose.x - last_odom_.x, odom_pose.y - last_odom_.y);
  const double a = std::abs(wrap_angle(odom_pose.yaw - last_odom_.yaw));
  return d >= params_.update_min_d || a >= params_.update_min_a;
}

void MonteCarloLocalizer::rebuild_table(double range_max) {
  // p(z) = z_hit exp(-d^2 / 2 sigma^2) + z_rand / range_max, as nav2's likelihood field
  // (its Gaussian unnormalised, so z_hit and z_rand weigh a perfect hit against a random one).
  const double denom = 2.0 * params_.sigma_hit * params_.sigma_hit;
  const double rand = params_.z_rand / range_max;
  for (int q = 0; q < LikelihoodField::kLevels; ++q) {
    const double d = q * field_->level_step();
    log_pz_[static_cast<std::size_t>(q)] =
        static_cast<float>(std::log(params_.z_hit * std::exp(-d * d / denom) + rand));
  }
  table_range_max_ = range_max;
}

double MonteCarloLocalizer::scan_log_likelihood(const Particle& p, int beams) const {
  const maps::GridFrame& fr = field_->frame();
  const maps::Point2 g = fr.world_to_grid(p.x, p.y);
  const double a = p.yaw - fr.origin.yaw;
  const double c = std::cos(a);
  const double s = std::sin(a);
  const std::uint8_t* levels = field_->levels().data();
  const auto w = static_cast<unsigned>(fr.width);
  const auto h = static_cast<unsigned>(fr.height);
  const double* bx = grid_x_.data();
  const double* by = grid_y_.data();
  float sum = 0.0f;
  for (int b = 0; b < beams; ++b) {
    const double ex = g.x + c * bx[b] - s * by[b];
    const double ey = g.y + s * bx[b] + c * by[b];
    // Endpoints off the map read the cap. The range test in double keeps huge values out of
    // the int conversion; the unsigned compare then catches -1 < e < 0 (truncated to 0 is
    // fine: that is still cell 0) and negative values.
    std::uint8_t level = 255;
    if (ex >= 0.0 && ey >= 0.0 && ex < fr.width && ey < fr.height) {
      const auto col = static_cast<unsigned>(ex);
      const auto row = static_cast<unsigned>(ey);
      if (col < w && row < h) level = levels[static_cast<std::size_t>(row) * w + col];
    }
    sum += log_pz_[level];
  }
  return sum;
}

int MonteCarloLocalizer::inliers(const Pose2& pose, int beams) const {
  const double c = std::cos(pose.yaw);
  const double s = std::sin(pose.yaw);
  int n = 0;
  for (int b = 0; b < beams; ++b) {
    const double x = pose.x + c * beam_x_[b] - s * beam_y_[b];
    const double y = pose.y + s * beam_x_[b] + c * beam_y_[b];
    int col = 0;
    int row = 0;
    const int level =
        field_->frame().world_to_cell(x, y, &col, &row) ? field_->level_at(col, row) : 255;
    n += level <= inlier_level_ ? 1 : 0;
  }
  return n;
}

bool MonteCarloLocalizer::update(const Pose2& odom_pose, const controller::ScanView& scan) {
  if (!wants_update(odom_pose)) return false;
  // 1. Motion: every particle moves by the odometry increment with sampled noise.
  const MotionIncrement inc = decompose(last_odom_, odom_pose, noise_);
  for (std::size_t i = 0; i < count_; ++i) {
    const Pose2 moved =
        sample_motion({particles_[i].x, particles_[i].y, particles_[i].yaw}, inc, rng_, normal_);
    particles_[i] = {moved.x, moved.y, moved.yaw};
  }
  last_odom_ = odom_pose;
  force_update_ = false;
  ++estimate_.updates;

  // 2. Sensor: the likelihood field at each selected endpoint.
  const int beams = std::isfinite(scan.range_max) && scan.range_max > 0.0
                        ? select_beams(scan, params_.max_beams, beam_x_, beam_y_)
                        : 0;
  estimate_.beams = beams;
  double recovery = 0.0;
  if (beams > 0) {
    if (scan.range_max != table_range_max_) rebuild_table(scan.range_max);
    const double inv_res = 1.0 / field_->frame().resolution;
    for (int b = 0; b < beams; ++b) {
      grid_x_[b] = beam_x_[b] * inv_res;
      grid_y_[b] = beam_y_[b] * inv_res;
    }
    double best = -std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < count_; ++i) {
      const double ll = scan_log_likelihood(particles_[i], beams);
      // Tempered log posterior weight (weights_ are normalised); the per-beam mean log
      // likelihood is kept for the scan fit.
      weights_[i] = std::log(std::max(weights_[i], 1e-300)) + params_.likelihood_exponent * ll;
      log_likelihood_[i] = ll / beams;
      best = std::max(best, weights_[i]);
    }
    double total = 0.0;
    for (std::size_t i = 0; i < count_; ++i) {
      weights_[i] = std::exp(weights_[i] - best);
      total += weights_[i];
    }
    // Scan fit: the geometric-mean beam likelihood (independent of the number of beams) under
    // the *posterior* weights. Under the prior ones (the book's w_avg) the random particles of
    // the last recovery drag the average down, which asks for more random particles: a loop
    // that kept half the particles random while tracking perfectly.
    double fit = 0.0;
    for (std::size_t i = 0; i < count_; ++i) {
      weights_[i] /= total;
      fit += weights_[i] * std::exp(log_likelihood_[i]);
    }
    // 3. Recovery averages (Probabilistic Robotics table 8.3), seeded by the first scan.
    estimate_.scan_fit = fit;
    if (estimate_.updates == 1 || estimate_.fit_slow <= 0.0) {
      estimate_.fit_slow = fit;
      estimate_.fit_fast = fit;
    } else {
      estimate_.fit_slow += params_.alpha_slow * (fit - estimate_.fit_slow);
      estimate_.fit_fast += params_.alpha_fast * (fit - estimate_.fit_fast);
    }
    if (params_.alpha_slow > 0.0 && estimate_.fit_slow > 0.0)
      recovery = std::clamp(1.0 - estimate_.fit_fast / estimate_.fit_slow, 0.0,
                            params_.max_recovery_share);
  }

  // 4. Estimate from the weighted particles (before resampling throws weight information away).
  update_estimate(odom_pose, beams);

  // 5. Resampling when the weights have degenerated, recovery particles are due, or the set is
  // larger than max_particles (after a global spread).
  double sum_sq = 0.0;
  for (std::size_t i = 0; i < count_; ++i) sum_sq += weights_[i] * weights_[i];
  const double n_eff = 1.0 / sum_sq;
  estimate_.recovery_share = 0.0;
  if (beams > 0 && (n_eff < params_.resample_threshold * static_cast<double>(count_) ||
                    recovery > 0.0 || count_ > static_cast<std::size_t>(params_.max_particles)))
    resample(recovery);
  estimate_.particles = static_cast<int>(count_);
  return true;
}

void MonteCarloLocalizer::update_estimate(const Pose2& odom_pose, int beams) {
  // Mean shift from the heaviest particle over the particles within the mode's window.
  std::size_t top = 0;
  for (std::size_t i = 1; i < count_; ++i)
    if (weights_[i] > weights_[top]) top = i;
  Pose2 centre{particles_[top].x, particles_[top].y, particles_[top].yaw};
  double mass = 0.0;
  std::array<double, 9> cov{};
  for (int iteration = 0; iteration < 3; ++iteration) {
    double sw = 0.0, sx = 0.0, sy = 0.0, sa = 0.0;
    for (std::size_t i = 0; i < count_; ++i) {
      const Particle& p = particles_[i];
      const double dx = p.x - centre.x;
      const double dy = p.y - centre.y;
      const double da = wrap_angle(p.yaw - centre.yaw);
      if (dx * dx + dy * dy > kModeRadius * kModeRadius || std::abs(da) > kModeYaw) continue;
      const double w = weights_[i];
      sw += w;
      sx += w * dx;
      sy += w * dy;
      sa += w * da;
    }
    if (sw <= 0.0) break;
    centre = {centre.x + sx / sw, centre.y + sy / sw, wrap_angle(centre.yaw + sa / sw)};
    mass = sw;
  }
  // Covariance about the mode's mean, over the same window.
  double sw = 0.0;
  for (std::size_t i = 0; i < count_; ++i) {
    const Particle& p = particles_[i];
    const double d[3] = {p.x - centre.x, p.y - centre.y, wrap_angle(p.yaw - centre.yaw)};
    if (d[0] * d[0] + d[1] * d[1] > kModeRadius * kModeRadius || std::abs(d[2]) > kModeYaw)
      continue;
    const double w = weights_[i];
    sw += w;
    for (int r = 0; r < 3; ++r)
      for (int c = r; c < 3; ++c) cov[static_cast<std::size_t>(3 * r + c)] += w * d[r] * d[c];
  }
  if (sw > 0.0)
    for (double& v : cov) v /= sw;
  // Mirrored, so that the matrix is exactly symmetric (an ellipse or a Cholesky needs that).
  for (int r = 1; r < 3; ++r)
    for (int c = 0; c < r; ++c)
      cov[static_cast<std::size_t>(3 * r + c)] = cov[static_cast<std::size_t>(3 * c + r)];
  estimate_.pose = centre;
  estimate_.map_to_odom = compose(centre, inverse(odom_pose));
  estimate_.covariance = cov;
  estimate_.mode_weight = std::min(1.0, mass);
  estimate_.inlier_fraction = beams > 0 ? static_cast<double>(inliers(centre, beams)) / beams : 0.0;
  estimate_.confidence = estimate_.mode_weight * estimate_.inlier_fraction;
}

void MonteCarloLocalizer::resample(double recovery_share) {
  // KLD count: the bins a max_particles-sample of the current weights would fill (drawn with
  // the same low-variance comb as the resampling itself), then Fox's bound for that many bins.
  const auto n_max = static_cast<std::size_t>(params_.max_particles);
  bins_.clear();
  {
    const double step = 1.0 / static_cast<double>(n_max);
    double u = rng_.uniform() * step;
    double cumulative = weights_[0];
    std::size_t i = 0;
    for (std::size_t m = 0; m < n_max; ++m, u += step) {
      while (u > cumulative && i + 1 < count_) cumulative += weights_[++i];
      bins_.insert(particles_[i].x, particles_[i].y, particles_[i].yaw, params_.kld_bin_xy,
                   params_.kld_bin_yaw);
    }
  }
  const double bound = estimate_.confidence < params_.uncertain_confidence
                           ? static_cast<double>(n_max)
                           : kld_bound(bins_.count(), params_.kld_epsilon, params_.kld_z);
  const auto n = static_cast<std::size_t>(std::clamp(
      std::ceil(bound), static_cast<double>(params_.min_particles), static_cast<double>(n_max)));

  // Random particles for recovery (stochastic rounding keeps the expected share exact).
  auto n_random =
      static_cast<std::size_t>(recovery_share * static_cast<double>(n) + rng_.uniform());
  n_random = std::min(n_random, n - 1);  // keep at least one survivor
  const std::size_t n_keep = n - n_random;

  // Low-variance (systematic) resampling of n_keep survivors.
  const double step = 1.0 / static_cast<double>(n_keep);
  double u = rng_.uniform() * step;
  double cumulative = weights_[0];
  std::size_t i = 0;
  for (std::size_t m = 0; m < n_keep; ++m, u += step) {
    while (u > cumulative && i + 1 < count_) cumulative += weights_[++i];
    scratch_[m] = particles_[i];
  }
  for (std::size_t m = n_keep; m < n; ++m) scratch_[m] = random_particle();
  std::swap(particles_, scratch_);
  count_ = n;
  std::fill_n(weights_.begin(), count_, 1.0 / static_cast<double>(count_));
  estimate_.recovery_share = static_cast<double>(n_random) / static_cast<double>(n);
}

}  // namespace safenav::localization
