#include "server/nav/localization_core.hpp"

#include <time.h>

#include <algorithm>
#include <span>

#include "localization/likelihood_field.hpp"

namespace safenav::server {
namespace {

double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

}  // namespace

LocalizationCore::LocalizationCore(localization::LocalizationParams params, std::uint64_t seed)
    : params_(params), seed_(seed) {
  params_.validate();
}

void LocalizationCore::set_map(const std::shared_ptr<const maps::OccupancyMap>& map) {
  mcl_.reset();
  const std::uint64_t resets = out_.resets;
  const std::uint64_t sequence = out_.sequence;
  out_ = LocalizationOutput{};
  out_.resets = resets;
  out_.sequence = sequence;
  if (map) {
    auto field = std::make_shared<const localization::LikelihoodField>(
        *map, params_.max_distance, maps::UnknownPolicy::Blocking, params_.spawn_clearance);
    if (field->spawn_cells() > 0) {
      mcl_ = std::make_unique<localization::MonteCarloLocalizer>(std::move(field), params_, seed_);
      out_.has_map = true;
    }
  }
  refresh(true);
}

void LocalizationCore::set_pose(const Pose2& map_pose, const Pose2& odom, double sigma_xy,
                                double sigma_yaw, double not_before) {
  if (!mcl_) return;
  not_before_ = not_before;
  mcl_->set_pose(map_pose, odom, sigma_xy, sigma_yaw);
  out_.last_update_odom = odom;
  refresh(true);
}

void LocalizationCore::global_localization(const Pose2& odom, double not_before) {
  if (!mcl_) return;
  not_before_ = not_before;
  mcl_->global_localization(odom);
  out_.last_update_odom = odom;
  refresh(true);
}

bool LocalizationCore::use(const LocalizationInput& in) {
  if (!mcl_ || in.stamp < not_before_) return false;
  const std::size_t n = static_cast<std::size_t>(std::clamp(in.beams, 0, int(in.ranges.size())));
  const controller::ScanView view{std::span<const float>(in.ranges.data(), n),
                                  in.angle_min,
                                  in.angle_increment,
                                  in.range_min,
                                  in.range_max,
                                  in.laser_mount};
  if (in.stationary) mcl_->request_update();
  const double c0 = thread_cpu_seconds();
  if (!mcl_->update(in.odom, view)) return false;
  out_.last_update_cpu_s = thread_cpu_seconds() - c0;
  out_.last_update_odom = in.odom;
  ++out_.inputs_used;
  refresh(false);
  return true;
}

void LocalizationCore::refresh(bool reset) {
  if (mcl_) {
    out_.estimate = mcl_->estimate();
    out_.needs_scan = mcl_->estimate().valid && mcl_->wants_update(out_.last_update_odom);
  } else {
    out_.estimate = {};
    out_.needs_scan = false;
  }
  if (reset) ++out_.resets;
  ++out_.sequence;
}

}  // namespace safenav::server
