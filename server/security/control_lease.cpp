#include "server/security/control_lease.hpp"

#include <cstdio>
#include <stdexcept>

namespace safenav::security {

namespace {

std::string seconds_text(std::chrono::nanoseconds d) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.1f s", std::chrono::duration<double>(d).count());
  return buffer;
}

LeaseOutcome refuse(LeaseStatus status, std::string message) {
  return LeaseOutcome{status, std::move(message), false};
}

}  // namespace

ControlLease::ControlLease(LeaseConfig config) : config_(config) {
  if (config_.heartbeat_timeout.count() <= 0) {
    throw std::invalid_argument(
        "lease heartbeat_timeout = " + seconds_text(config_.heartbeat_timeout) +
        " is invalid: must be > 0");
  }
  if (config_.offer_timeout.count() <= 0) {
    throw std::invalid_argument("lease offer_timeout = " + seconds_text(config_.offer_timeout) +
                                " is invalid: must be > 0");
  }
}

bool ControlLease::is_holder(std::string_view session) const {
  return holder_ && holder_->session == session;
}

LeaseOutcome ControlLease::acquire(const LeaseSession& who, LeaseTime now) {
  expire_if_due(now);
  if (!has_role(who.principal, Role::operator_)) {
    return refuse(LeaseStatus::not_allowed,
                  "taking control needs the operator role; " + who.principal.name + " lacks it");
  }
  if (holder_ && holder_->session != who.session) {
    return refuse(LeaseStatus::busy, "control is held by " + holder_->name +
                                         "; ask for a handover or wait until it is released");
  }
  if (!holder_) holder_ = LeaseHolder{who.principal.name, who.session, now};
  last_activity_ = now;
  return {LeaseStatus::ok, "control held by " + who.principal.name, false};
}

LeaseOutcome ControlLease::release(std::string_view session, LeaseTime now) {
  expire_if_due(now);
  if (!is_holder(session)) {
    return refuse(LeaseStatus::not_allowed, "release refused: this session does not hold control");
  }
  const std::string name = holder_->name;
  holder_.reset();
  offer_.reset();
  return {LeaseStatus::ok, "control released by " + name + "; robot stopped", true};
}

LeaseOutcome ControlLease::offer(std::string_view from_session, const LeaseSession& to,
                                 LeaseTime now) {
  expire_if_due(now);
  if (!is_holder(from_session)) {
    return refuse(LeaseStatus::not_allowed, "handover refused: this session does not hold control");
  }
  if (to.session == from_session) {
    return refuse(LeaseStatus::not_allowed, "handover refused: this session already holds control");
  }
  if (!has_role(to.principal, Role::operator_)) {
    return refuse(LeaseStatus::not_allowed,
                  "handover refused: " + to.principal.name + " does not hold the operator role");
  }
  last_activity_ = now;
  offer_ = LeaseOffer{std::string(from_session), to.session, to.principal.name,
                      now + config_.offer_timeout};
  return {LeaseStatus::ok, "control offered to " + to.principal.name, false};
}

LeaseOutcome ControlLease::accept(const LeaseSession& who, LeaseTime now) {
  expire_if_due(now);
  if (!offer_ || offer_->to_session != who.session) {
    return refuse(LeaseStatus::no_offer, "accept refused: no control offer for this session");
  }
  if (!has_role(who.principal, Role::operator_)) {
    return refuse(LeaseStatus::not_allowed,
                  "accept refused: " + who.principal.name + " does not hold the operator role");
  }
  const std::string from = holder_ ? holder_->name : std::string("nobody");
  holder_ = LeaseHolder{who.principal.name, who.session, now};
  last_activity_ = now;
  offer_.reset();
  return {LeaseStatus::ok, "control handed over from " + from + " to " + who.principal.name, false};
}

LeaseOutcome ControlLease::decline(std::string_view session, LeaseTime now) {
  expire_if_due(now);
  if (!offer_ || offer_->to_session != session) {
    return refuse(LeaseStatus::no_offer, "decline refused: no control offer for this session");
  }
  offer_.reset();
  return {LeaseStatus::ok, "control offer declined", false};
}

void ControlLease::activity(std::string_view session, LeaseTime now) {
  // An expired holder must not be revived by a late message: expire first, then renew.
  expire_if_due(now);
  if (is_holder(session) && now > last_activity_) last_activity_ = now;
}

std::optional<LeaseExpiry> ControlLease::reauthenticated(std::string_view session,
                                                         const Principal& now_as) {
  const bool may_hold = has_role(now_as, Role::operator_);
  if (offer_ && offer_->to_session == session && !may_hold) offer_.reset();
  if (!is_holder(session) || (may_hold && holder_->name == now_as.name)) return std::nullopt;
  LeaseExpiry expiry{holder_->name, holder_->session,
                     "re-authenticated as " + now_as.name +
                         (may_hold ? std::string() : std::string(", who may not drive"))};
  holder_.reset();
  offer_.reset();
  return expiry;
}

std::optional<LeaseExpiry> ControlLease::disconnected(std::string_view session, LeaseTime now) {
  if (offer_ && (offer_->to_session == session || offer_->from_session == session)) {
    offer_.reset();
  }
  // Only this session's own expiry is returned. An expiry noticed earlier (a silent holder)
  // stays pending for poll(): a stranger's connection closing must never swallow the stop.
  expire_if_due(now);
  if (!is_holder(session)) return std::nullopt;
  LeaseExpiry expiry{holder_->name, holder_->session, "disconnected"};
  holder_.reset();
  offer_.reset();
  return expiry;
}

std::optional<LeaseExpiry> ControlLease::poll(LeaseTime now) {
  expire_if_due(now);
  std::optional<LeaseExpiry> expiry;
  expiry.swap(unreported_);
  return expiry;
}

bool ControlLease::expire_if_due(LeaseTime now) {
  if (offer_ && now >= offer_->expires) offer_.reset();
  if (!holder_) return false;
  // A clock that never goes backwards is assumed; if it did, treat the silence as zero.
  const auto silent = now > last_activity_ ? now - last_activity_ : LeaseClock::duration::zero();
  if (silent <= config_.heartbeat_timeout) return false;
  unreported_ = LeaseExpiry{holder_->name, holder_->session,
                            "no activity for " + seconds_text(silent) + " (timeout " +
                                seconds_text(config_.heartbeat_timeout) + ")"};
  holder_.reset();
  offer_.reset();
  return true;
}

void ControlLease::engage_estop(std::string_view name, std::string_view reason) {
  if (!estop_.engaged) {
    estop_.engaged = true;
    estop_.engaged_by = std::string(name);
    estop_.reason = reason.empty() ? std::string("emergency stop") : std::string(reason);
  }
}

LeaseOutcome ControlLease::release_estop(std::string_view session) {
  if (!is_holder(session)) {
    const std::string who = holder_ ? "the control holder (" + holder_->name + ")"
                                    : std::string("the control holder (take control first)");
    return refuse(LeaseStatus::not_allowed, "emergency stop can be released only by " + who);
  }
  if (!estop_.engaged) return {LeaseStatus::ok, "emergency stop was not engaged", false};
  estop_ = EstopState{};
  return {LeaseStatus::ok, "emergency stop released by " + holder_->name, false};
}

}  // namespace safenav::security
