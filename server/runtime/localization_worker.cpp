#include "server/runtime/localization_worker.hpp"

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <span>

namespace safenav::server {
namespace {

double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

}  // namespace

LocalizationWorker::LocalizationWorker(localization::LocalizationParams params, std::uint64_t seed)
    : params_(params), seed_(seed) {
  params_.validate();
  thread_ = std::jthread([this](std::stop_token stop) { run(stop); });
}

LocalizationWorker::~LocalizationWorker() {
  thread_.request_stop();
  if (thread_.joinable()) thread_.join();
}

bool LocalizationWorker::set_map(std::shared_ptr<const maps::OccupancyMap> map) {
  Command c;
  c.kind = Command::Kind::SetMap;
  c.map = std::move(map);
  return commands_.push(std::move(c));
}

bool LocalizationWorker::set_pose(const Pose2& map_pose, const Pose2& odom, double sigma_xy,
                                  double sigma_yaw) {
  Command c;
  c.kind = Command::Kind::SetPose;
  c.pose = map_pose;
  c.odom = odom;
  c.sigma_xy = sigma_xy;
  c.sigma_yaw = sigma_yaw;
  return commands_.push(std::move(c));
}

bool LocalizationWorker::global_localization(const Pose2& odom) {
  Command c;
  c.kind = Command::Kind::Global;
  c.odom = odom;
  return commands_.push(std::move(c));
}

bool LocalizationWorker::offer(const LocalizationInput& input) {
  if (inputs_.try_push(input)) return true;
  dropped_.fetch_add(1, std::memory_order_relaxed);
  return false;
}

bool LocalizationWorker::try_latest(std::uint64_t* seen, LocalizationOutput* out) const {
  std::unique_lock lock(out_mutex_, std::try_to_lock);
  if (!lock.owns_lock() || out_.sequence == *seen) return false;
  *out = out_;
  *seen = out_.sequence;
  return true;
}

void LocalizationWorker::run(std::stop_token stop) {
  Command c;
  LocalizationInput in;
  while (!stop.stop_requested()) {
    bool worked = false;
    while (commands_.pop(&c)) {
      execute(c);
      c = Command{};
      worked = true;
    }
    if (inputs_.pop(&in)) {
      use(in);
      worked = true;
    }
    // Polling keeps the control thread's side a plain try_push (no condition variable to
    // signal); 2 ms is well under the 25 ms control period and costs nothing measurable.
    if (!worked) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

void LocalizationWorker::execute(const Command& c) {
  switch (c.kind) {
    case Command::Kind::SetMap: {
      mcl_.reset();
      current_ = LocalizationOutput{};
      if (c.map) {
        auto field = std::make_shared<const localization::LikelihoodField>(
            *c.map, params_.max_distance, maps::UnknownPolicy::Blocking, params_.spawn_clearance);
        if (field->spawn_cells() > 0) {
          mcl_ =
              std::make_unique<localization::MonteCarloLocalizer>(std::move(field), params_, seed_);
          current_.has_map = true;
        }
      }
      break;
    }
    case Command::Kind::SetPose:
      if (!mcl_) return;
      mcl_->set_pose(c.pose, c.odom, c.sigma_xy, c.sigma_yaw);
      current_.last_update_odom = c.odom;
      break;
    case Command::Kind::Global:
      if (!mcl_) return;
      mcl_->global_localization(c.odom);
      current_.last_update_odom = c.odom;
      break;
  }
  publish();
}

void LocalizationWorker::use(const LocalizationInput& in) {
  if (!mcl_) return;
  const std::size_t n = static_cast<std::size_t>(std::clamp(in.beams, 0, int(in.ranges.size())));
  const controller::ScanView view{std::span<const float>(in.ranges.data(), n),
                                  in.angle_min,
                                  in.angle_increment,
                                  in.range_min,
                                  in.range_max,
                                  in.laser_mount};
  const double c0 = thread_cpu_seconds();
  if (!mcl_->update(in.odom, view)) return;
  current_.last_update_cpu_s = thread_cpu_seconds() - c0;
  current_.last_update_odom = in.odom;
  ++current_.inputs_used;
  publish();
}

void LocalizationWorker::publish() {
  if (mcl_) {
    current_.estimate = mcl_->estimate();
    current_.needs_scan = mcl_->estimate().valid && mcl_->wants_update(current_.last_update_odom);
  } else {
    current_.estimate = {};
    current_.needs_scan = false;
  }
  ++current_.sequence;
  std::lock_guard lock(out_mutex_);
  out_ = current_;
}

}  // namespace safenav::server
