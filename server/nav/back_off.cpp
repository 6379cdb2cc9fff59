#include "server/nav/back_off.hpp"

#include <algorithm>
#include <cmath>

namespace safenav::server {
namespace {
// [m] A trail point this close counts as reached.
constexpr double kReached = 0.08;
// [1/s] Heading gain of the reversing steer.
constexpr double kSteerGain = 1.5;
// [m] Slack on "no nearer than now" (laser noise of a return beside the robot).
constexpr double kTolerance = 0.01;
// [rad] Heading error of the robot's back beyond which it turns in place before reversing.
constexpr double kTurnFirst = 0.5;
}  // namespace

void Trail::record(const Pose2& p) {
  if (count_ > 0) {
    const Pose2& newest = at(count_ - 1);
    if (std::hypot(p.x - newest.x, p.y - newest.y) < kSpacing) return;
  }
  if (count_ == kCapacity) {
    head_ = (head_ + 1) % kCapacity;
    --count_;
  }
  ring_[static_cast<std::size_t>((head_ + count_) % kCapacity)] = p;
  ++count_;
}

const Pose2& Trail::at(int i) const {
  return ring_[static_cast<std::size_t>((head_ + std::clamp(i, 0, kCapacity - 1)) % kCapacity)];
}

BackOffStep back_off_step(const Pose2& pose, Trail* trail, const controller::ObstacleSet& obstacles,
                          const BackOffLimits& limits) {
  BackOffStep out;
  while (trail->size() > 0) {
    const Pose2& p = trail->at(trail->size() - 1);
    if (std::hypot(p.x - pose.x, p.y - pose.y) > kReached) break;
    trail->pop();
  }
  if (trail->size() == 0) {
    out.trail_end = true;
    return out;
  }
  const Pose2& target = trail->at(trail->size() - 1);
  // Heading error of the robot's back (yaw + pi) from the direction to the target.
  const double to_target = std::atan2(target.y - pose.y, target.x - pose.x);
  const double error = std::remainder(to_target - (pose.yaw + M_PI), 2.0 * M_PI);
  out.command.omega = std::clamp(kSteerGain * error, -limits.max_yaw_rate, limits.max_yaw_rate);
  // Far off the trail's direction: turn in place first (a disc turning about its centre moves
  // no point of its footprint), then reverse.
  if (std::abs(error) > kTurnFirst) return out;
  // Returns in the band the disc sweeps while reversing check_length: it must not bring any
  // return nearer than the clearance, or, beside a wall the robot already stands nearer than
  // that, nearer than the nearest return is now (reversing along that wall is fine).
  double nearest = INFINITY;
  for (const controller::Obstacle& o : obstacles.view())
    nearest = std::min(nearest, std::hypot(o.x, o.y) - o.radius);
  const double keep = std::min(limits.clearance, nearest) - kTolerance;
  for (const controller::Obstacle& o : obstacles.view()) {
    if (o.x >= 0.0) continue;  // reversing only moves away from it
    const double along = std::clamp(o.x, -limits.check_length, 0.0);
    if (std::hypot(o.x - along, o.y) - o.radius < keep) {
      out.blocked = true;
      out.command = {};
      return out;
    }
  }
  out.command.v = -limits.speed * std::cos(error);
  return out;
}

}  // namespace safenav::server
