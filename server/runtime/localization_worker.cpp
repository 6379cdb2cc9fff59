#include "server/runtime/localization_worker.hpp"

#include <chrono>

namespace safenav::server {

LocalizationWorker::LocalizationWorker(localization::LocalizationParams params, std::uint64_t seed)
    : core_(params, seed) {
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
                                  double sigma_yaw, double not_before) {
  Command c;
  c.kind = Command::Kind::SetPose;
  c.pose = map_pose;
  c.odom = odom;
  c.sigma_xy = sigma_xy;
  c.sigma_yaw = sigma_yaw;
  c.not_before = not_before;
  return commands_.push(std::move(c));
}

bool LocalizationWorker::global_localization(const Pose2& odom, double not_before) {
  Command c;
  c.kind = Command::Kind::Global;
  c.odom = odom;
  c.not_before = not_before;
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
      if (core_.use(in)) publish();
      worked = true;
    }
    // Polling keeps the control thread's side a plain try_push (no condition variable to
    // signal); 2 ms is well under the 25 ms control period and costs nothing measurable.
    if (!worked) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

void LocalizationWorker::execute(const Command& c) {
  switch (c.kind) {
    case Command::Kind::SetMap:
      core_.set_map(c.map);
      break;
    case Command::Kind::SetPose:
      core_.set_pose(c.pose, c.odom, c.sigma_xy, c.sigma_yaw, c.not_before);
      break;
    case Command::Kind::Global:
      core_.global_localization(c.odom, c.not_before);
      break;
  }
  publish();
}

void LocalizationWorker::publish() {
  std::lock_guard lock(out_mutex_);
  out_ = core_.output();
}

}  // namespace safenav::server
