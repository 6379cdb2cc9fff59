#include "server/nav/route_progress.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace safenav::server {
namespace {
double distance(double ax, double ay, double bx, double by) { return std::hypot(bx - ax, by - ay); }
// [rad] The carrot does not go round a corner sharper than this (from the leg being driven).
constexpr double kCarrotMaxTurn = 0.6;
}  // namespace

void RouteProgress::reset(const Pose2* waypoints, int count, const Pose2& pose, double t,
                          double max_leg) {
  count = std::clamp(count, 0, kMaxTelemetryRoute);
  count_ = 0;
  for (int i = 0; i < count; ++i) {
    if (i > 0 && std::isfinite(max_leg) && max_leg > 0.0) {
      const Pose2& a = waypoints[i - 1];
      const Pose2& b = waypoints[i];
      const double length = distance(a.x, a.y, b.x, b.y);
      const int pieces = static_cast<int>(std::ceil(length / max_leg));
      const double yaw = std::atan2(b.y - a.y, b.x - a.x);
      // Room for the split points and every original waypoint still to come.
      for (int k = 1; k < pieces && count_ + (count - i) < kMaxTelemetryRoute; ++k) {
        const double u = static_cast<double>(k) / pieces;
        route_[static_cast<std::size_t>(count_++)] = {a.x + u * (b.x - a.x), a.y + u * (b.y - a.y),
                                                      yaw};
      }
    }
    route_[static_cast<std::size_t>(count_++)] = waypoints[i];
  }
  index_ = 0;
  best_remaining_ = remaining(pose);
  progress_time_ = t;
}

int RouteProgress::update(const Pose2& pose, double pass_radius) {
  while (count_ > 0 && index_ < count_ - 1) {
    const Pose2& target = route_[static_cast<std::size_t>(index_)];
    const Pose2& next = route_[static_cast<std::size_t>(index_ + 1)];
    const bool near = distance(pose.x, pose.y, target.x, target.y) < pass_radius;
    // Crossed the line through the target perpendicular to the segment toward the next one.
    const double dx = next.x - target.x;
    const double dy = next.y - target.y;
    const bool passed = dx * (pose.x - target.x) + dy * (pose.y - target.y) > 0.0 &&
                        distance(pose.x, pose.y, target.x, target.y) < 4.0 * pass_radius;
    if (!near && !passed) break;
    ++index_;
  }
  return index_;
}

double RouteProgress::remaining(const Pose2& pose) const {
  if (count_ == 0) return 0.0;
  const Pose2& target = route_[static_cast<std::size_t>(index_)];
  double d = distance(pose.x, pose.y, target.x, target.y);
  for (int i = index_; i + 1 < count_; ++i) {
    const Pose2& a = route_[static_cast<std::size_t>(i)];
    const Pose2& b = route_[static_cast<std::size_t>(i + 1)];
    d += distance(a.x, a.y, b.x, b.y);
  }
  return d;
}

bool RouteProgress::carrot(const Pose2& pose, double lookahead, Pose2* out) const {
  if (count_ < 2 || !(lookahead > 0.0)) return false;
  if (index_ == 0) {  // not yet at the route's first point (an escape step away): go there
    *out = route_[0];
    return true;
  }
  // Projection onto the leg being driven, index_-1 -> index_.
  const int seg = index_ - 1;
  double u = 0.0;
  {
    const Pose2& a = route_[static_cast<std::size_t>(seg)];
    const Pose2& b = route_[static_cast<std::size_t>(seg + 1)];
    const double dx = b.x - a.x, dy = b.y - a.y, l2 = dx * dx + dy * dy;
    u = l2 > 0.0 ? std::clamp(((pose.x - a.x) * dx + (pose.y - a.y) * dy) / l2, 0.0, 1.0) : 1.0;
  }
  // Walk `lookahead` along the route from there, but not around a corner: the carrot stops at
  // the vertex where the route has turned by more than kCarrotMaxTurn from the leg being
  // driven (pure pursuit would otherwise aim across the inside of the corner, at a door post).
  const Pose2& a0 = route_[static_cast<std::size_t>(seg)];
  const Pose2& b0 = route_[static_cast<std::size_t>(seg + 1)];
  const double heading0 = std::atan2(b0.y - a0.y, b0.x - a0.x);
  double left = lookahead;
  for (int i = seg; i + 1 < count_; ++i, u = 0.0) {
    const Pose2& a = route_[static_cast<std::size_t>(i)];
    const Pose2& b = route_[static_cast<std::size_t>(i + 1)];
    const double length = distance(a.x, a.y, b.x, b.y);
    if (length <= 0.0) continue;
    const double heading = std::atan2(b.y - a.y, b.x - a.x);
    if (i > seg && std::abs(std::remainder(heading - heading0, 2.0 * M_PI)) > kCarrotMaxTurn) {
      const Pose2& before = route_[static_cast<std::size_t>(i - 1)];
      *out = {a.x, a.y, std::atan2(a.y - before.y, a.x - before.x)};
      return true;
    }
    const double rest = (1.0 - u) * length;
    if (rest >= left) {
      const double v = u + left / length;
      *out = {a.x + v * (b.x - a.x), a.y + v * (b.y - a.y), heading};
      return true;
    }
    left -= rest;
  }
  return false;
}

bool RouteProgress::stuck(const Pose2& pose, double t, double min_progress, double timeout,
                          double arrival) {
  const double r = remaining(pose);
  // [m] Floor of the progress asked for near the goal: below it, odometry noise would count.
  constexpr double kMinNearGoalProgress = 0.002;
  const double wanted =
      std::min(min_progress, std::max(kMinNearGoalProgress, 0.5 * (best_remaining_ - arrival)));
  if (best_remaining_ - r >= wanted) {
    best_remaining_ = r;
    progress_time_ = t;
  }
  return t - progress_time_ > timeout;
}

void RouteProgress::hold(const Pose2& pose, double t) {
  best_remaining_ = remaining(pose);
  progress_time_ = t;
}

const char* to_string(RecoveryPhase phase) {
  switch (phase) {
    case RecoveryPhase::Idle:
      return "idle";
    case RecoveryPhase::BackingOff:
      return "backing_off";
    case RecoveryPhase::Replanning:
      return "replanning";
    case RecoveryPhase::Stopping:
      return "stopping";
    case RecoveryPhase::Rotating:
      return "rotating";
  }
  return "idle";
}

const char* to_string(RecoveryStep step) {
  switch (step) {
    case RecoveryStep::None:
      return "none";
    case RecoveryStep::Replan:
      return "replan";
    case RecoveryStep::BackOffAvoid:
      return "back_off_avoid";
    case RecoveryStep::OtherSide:
      return "other_side";
  }
  return "none";
}

StallRecovery::StallRecovery(RecoveryConfig config) : config_(config) {
  auto require = [](bool ok, const char* field, double value, const char* unit, const char* rule) {
    if (!ok) {
      throw std::invalid_argument(std::string(field) + " = " + std::to_string(value) + " " + unit +
                                  " is invalid: " + rule);
    }
  };
  require(config_.max_attempts >= 0, "max_attempts", config_.max_attempts, "", "must be >= 0");
  require(std::isfinite(config_.lookahead) && config_.lookahead >= 0.0, "lookahead",
          config_.lookahead, "m", "must be finite and >= 0");
  require(std::isfinite(config_.stop_speed) && config_.stop_speed > 0.0, "stop_speed",
          config_.stop_speed, "m/s", "must be finite and > 0");
  require(std::isfinite(config_.rotate_timeout) && config_.rotate_timeout > 0.0, "rotate_timeout",
          config_.rotate_timeout, "s", "must be finite and > 0");
  require(std::isfinite(config_.reset_distance) && config_.reset_distance >= 0.0, "reset_distance",
          config_.reset_distance, "m", "must be finite and >= 0");
  require(config_.max_total >= config_.max_attempts, "max_total", config_.max_total, "",
          "must be >= max_attempts");
  require(std::isfinite(config_.backoff_distance) && config_.backoff_distance >= 0.0,
          "backoff_distance", config_.backoff_distance, "m", "must be finite and >= 0");
  require(std::isfinite(config_.backoff_speed) && config_.backoff_speed > 0.0, "backoff_speed",
          config_.backoff_speed, "m/s", "must be finite and > 0");
  require(std::isfinite(config_.backoff_timeout) && config_.backoff_timeout > 0.0,
          "backoff_timeout", config_.backoff_timeout, "s", "must be finite and > 0");
  require(std::isfinite(config_.avoid_radius) && config_.avoid_radius >= 0.0, "avoid_radius",
          config_.avoid_radius, "m", "must be finite and >= 0");
  require(std::isfinite(config_.avoid_penalty) && config_.avoid_penalty >= 1.0, "avoid_penalty",
          config_.avoid_penalty, "", "must be finite and >= 1");
}

double StallRecovery::avoid_penalty() const {
  switch (step_) {
    case RecoveryStep::BackOffAvoid:
      return config_.avoid_penalty;
    case RecoveryStep::OtherSide:
      return INFINITY;
    default:
      return 1.0;
  }
}

void StallRecovery::backed_off() {
  if (phase_ == RecoveryPhase::BackingOff) phase_ = RecoveryPhase::Replanning;
}

void StallRecovery::reset() {
  phase_ = RecoveryPhase::Idle;
  step_ = RecoveryStep::None;
  attempts_ = 0;
  total_ = 0;
  have_stall_ = false;
  timed_out_ = false;
}

bool StallRecovery::begin(const Pose2& pose, double t) {
  // A stall far from the previous one is a new obstacle, not the same deadlock again.
  if (have_stall_ &&
      distance(pose.x, pose.y, stall_pose_.x, stall_pose_.y) > config_.reset_distance) {
    attempts_ = 0;
  }
  have_stall_ = true;
  stall_pose_ = pose;
  if (attempts_ >= config_.max_attempts || total_ >= config_.max_total) {
    phase_ = RecoveryPhase::Idle;
    return false;
  }
  ++attempts_;
  ++total_;
  // Escalate at the same spot: the same recovery again would stall the same way.
  step_ = attempts_ == 1   ? RecoveryStep::Replan
          : attempts_ == 2 ? RecoveryStep::BackOffAvoid
                           : RecoveryStep::OtherSide;
  phase_ = step_ == RecoveryStep::Replan || config_.backoff_distance <= 0.0
               ? RecoveryPhase::Replanning
               : RecoveryPhase::BackingOff;
  phase_start_ = t;
  timed_out_ = false;
  return true;
}

void StallRecovery::route_ready(const RouteProgress& route, const Pose2& pose, double t) {
  if (phase_ != RecoveryPhase::Replanning || route.count() == 0) {
    phase_ = RecoveryPhase::Idle;
    return;
  }
  // The first route point beyond the look-ahead: the escape from the margin band and the
  // start itself sit within centimetres of the robot and say nothing about the direction.
  int i = 0;
  while (i + 1 < route.count() &&
         distance(pose.x, pose.y, route.at(i).x, route.at(i).y) < config_.lookahead) {
    ++i;
  }
  const Pose2& w = route.at(i);
  heading_ =
      distance(pose.x, pose.y, w.x, w.y) > 1e-6 ? std::atan2(w.y - pose.y, w.x - pose.x) : w.yaw;
  phase_ = RecoveryPhase::Stopping;
  phase_start_ = t;
}

bool StallRecovery::advance(const Pose2& pose, double speed, bool aligned, double t) {
  (void)pose;
  if (!turning()) return false;
  if (t - phase_start_ > config_.rotate_timeout) {
    timed_out_ = true;
    phase_ = RecoveryPhase::Idle;
    return true;
  }
  if (phase_ == RecoveryPhase::Stopping) {
    if (std::abs(speed) < config_.stop_speed) phase_ = RecoveryPhase::Rotating;
    return false;
  }
  if (aligned) {
    phase_ = RecoveryPhase::Idle;
    return true;
  }
  return false;
}

}  // namespace safenav::server
