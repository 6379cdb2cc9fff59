#include "server/nav/localization_guard.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>
#include <string>

namespace safenav::server {

const char* to_string(LocalizationState state) {
  switch (state) {
    case LocalizationState::Off:
      return "off";
    case LocalizationState::Converging:
      return "converging";
    case LocalizationState::Ok:
      return "ok";
    case LocalizationState::Lost:
      return "lost";
  }
  return "off";
}

LocalizationGuard::LocalizationGuard(LocalizationGuardConfig config) : config_(config) {
  if (config_.converge_updates < 1 || config_.lost_updates < 1 || config_.recover_updates < 1 ||
      !(config_.lost_confidence <= config_.trust_confidence) || !(config_.max_jump_xy > 0.0) ||
      !(config_.max_jump_yaw > 0.0) || !(config_.degraded_speed >= 0.0) ||
      !(config_.stationary_update_period > 0.0)) {
    throw std::invalid_argument(
        "localization guard: need converge_updates, lost_updates, recover_updates >= 1, "
        "lost_confidence <= "
        "trust_confidence, max_jump_xy, max_jump_yaw, stationary_update_period > 0, "
        "degraded_speed >= 0");
  }
  verdict_.state = LocalizationState::Converging;
  verdict_.degraded_speed = config_.degraded_speed;
  verdict_.reason.assign("waiting for the first estimate");
}

void LocalizationGuard::lose(const char* why) {
  needed_ = config_.recover_updates;
  verdict_.state = LocalizationState::Lost;
  verdict_.degraded = false;
  verdict_.reason.assign(why);
  good_ = 0;
}

void LocalizationGuard::on_output(const LocalizationOutput& out) {
  verdict_.has_estimate = out.estimate.valid;
  if (out.estimate.valid) verdict_.map_to_odom = out.estimate.map_to_odom;
  if (out.resets != resets_) {
    // Started afresh: nothing before this estimate says anything about it.
    resets_ = out.resets;
    inputs_used_ = out.inputs_used;
    good_ = 0;
    bad_ = 0;
    have_previous_ = false;
    verdict_.degraded = false;
    if (!out.has_map) {
      lose("no map to localize on (none loaded, or no free cell the robot fits in)");
    } else if (!out.estimate.valid) {
      lose("no pose estimate (set one, or start global localization)");
    } else {
      verdict_.state = LocalizationState::Converging;
      verdict_.reason.assign("converging on a new estimate");
      // A spread over the whole map (global localization) is judged like a lost estimate.
      const bool global =
          out.estimate.covariance[0] > 100.0 * config_.max_sigma_xy * config_.max_sigma_xy;
      needed_ = global ? config_.recover_updates : config_.converge_updates;
    }
  }
  if (!out.estimate.valid || out.inputs_used == inputs_used_) return;
  inputs_used_ = out.inputs_used;
  judge_update(out);
}

void LocalizationGuard::judge_update(const LocalizationOutput& out) {
  const localization::PoseEstimate& e = out.estimate;
  if (verdict_.state == LocalizationState::Ok && have_previous_) {
    // Where the previous map<-odom put the robot at this update's odometry, against the new one.
    const Pose2 before = compose(previous_map_to_odom_, out.last_update_odom);
    const double d = std::hypot(e.pose.x - before.x, e.pose.y - before.y);
    const double a = std::abs(wrap_angle(e.pose.yaw - before.yaw));
    if (d > config_.max_jump_xy || a > config_.max_jump_yaw) {
      previous_map_to_odom_ = e.map_to_odom;
      char why[kMaxTextLength];
      std::snprintf(why, sizeof why, "the estimate jumped %.2f m / %.0f deg in one update", d,
                    a * 180.0 / std::numbers::pi);
      lose(why);
      bad_ = config_.lost_updates;
      return;
    }
  }
  previous_map_to_odom_ = e.map_to_odom;
  have_previous_ = true;
  const double sx = std::sqrt(std::max(e.covariance[0], 0.0));
  const double sy = std::sqrt(std::max(e.covariance[4], 0.0));
  const double syaw = std::sqrt(std::max(e.covariance[8], 0.0));
  const bool tight =
      sx <= config_.max_sigma_xy && sy <= config_.max_sigma_xy && syaw <= config_.max_sigma_yaw;
  // While the filter still draws recovery particles it does not trust its own fit either.
  const bool settled = e.recovery_share <= 0.0;
  const bool strict =
      verdict_.state == LocalizationState::Lost || needed_ > config_.converge_updates;
  if (e.confidence >= config_.trust_confidence && tight && (settled || !strict)) {
    bad_ = 0;
    ++good_;
    if (verdict_.state == LocalizationState::Ok || good_ >= needed_) {
      verdict_.state = LocalizationState::Ok;
      verdict_.degraded = false;
      verdict_.reason.assign("");
    }
    return;
  }
  good_ = 0;
  bad_ = e.confidence < config_.lost_confidence ? bad_ + 1 : 0;
  if (verdict_.state == LocalizationState::Ok) {
    if (bad_ >= config_.lost_updates) {
      char why[kMaxTextLength];
      std::snprintf(why, sizeof why, "confidence %.2f below %.2f", e.confidence,
                    config_.lost_confidence);
      lose(why);
    } else {
      verdict_.degraded = true;  // below par once: slow down, see the next update
    }
  }
}

}  // namespace safenav::server
