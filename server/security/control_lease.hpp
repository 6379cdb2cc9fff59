#pragma once
// The control lease: at most one operator session drives the robot at a time, and everybody can
// see who. The lease is renewed by the holder's activity; if the holder disconnects or stays
// silent longer than the heartbeat timeout the lease expires and the caller is told to stop the
// robot, so a closed laptop lid or a dead Wi-Fi link never leaves a robot driving unattended.
// Handing over is two-phase (offer, then accept by the other session) so control is never given
// to someone who is not looking; the holder keeps control until the offer is accepted.
//
// The emergency stop lives here too because releasing it is tied to the lease: anyone connected
// may engage it, only the lease holder may release it.
//
// Thread safety: none inside. Pure logic with time passed in; one thread owns an instance (the
// server's network thread, which sees every session event) and forwards "stop" decisions to the
// control loop through its command queue.

#include <chrono>
#include <optional>
#include <string>
#include <string_view>

#include "server/security/roles.hpp"

namespace safenav::security {

using LeaseClock = std::chrono::steady_clock;
using LeaseTime = LeaseClock::time_point;

/// Timeouts of the lease.
struct LeaseConfig {
  /// The holder's lease expires after this long without activity or heartbeat [s].
  std::chrono::milliseconds heartbeat_timeout{std::chrono::seconds(3)};
  /// A handover offer not accepted within this time lapses (the holder keeps the lease) [s].
  std::chrono::milliseconds offer_timeout{std::chrono::seconds(20)};
};

/// A connected session as the lease sees it: server-side session id plus its principal.
struct LeaseSession {
  std::string session;
  Principal principal;
};

/// Outcome of a lease or emergency-stop request.
enum class LeaseStatus {
  ok,
  not_allowed,  ///< role missing, or not the holder for a holder-only action
  busy,         ///< someone else holds the lease / has a pending offer
  no_offer,     ///< accept/decline without an offer addressed to this session
};

/// Result of a request: status, a message for the client, and whether the robot must stop.
struct LeaseOutcome {
  LeaseStatus status{LeaseStatus::ok};
  std::string message;
  bool stop_robot{false};  ///< the caller must stop the robot (no one is in control any more)
};

/// Reported when the holder vanished: the lease is gone and the robot must be stopped.
struct LeaseExpiry {
  std::string holder_name;
  std::string session;
  std::string reason;  ///< "disconnected" or "no activity for 3.0 s (timeout 3.0 s)"
};

/// Who holds the lease, for display ("control: alice").
struct LeaseHolder {
  std::string name;
  std::string session;
  LeaseTime since{};
};

/// An open handover offer.
struct LeaseOffer {
  std::string from_session;
  std::string to_session;
  std::string to_name;
  LeaseTime expires{};
};

/// The emergency-stop latch.
struct EstopState {
  bool engaged{false};
  std::string reason;
  std::string engaged_by;  ///< principal name, or "unauthenticated session <id>"
};

/// The lease and the emergency stop. See the file comment for semantics and thread safety.
class ControlLease {
 public:
  /// Throws std::invalid_argument if a timeout is not positive.
  explicit ControlLease(LeaseConfig config = {});

  /// Takes the free lease (needs the operator role); renews it if already held by `who`.
  /// (Every request first expires a silent holder; poll() reports that expiry.)
  LeaseOutcome acquire(const LeaseSession& who, LeaseTime now);
  /// Gives the lease up; the robot must stop because nobody is in control.
  LeaseOutcome release(std::string_view session, LeaseTime now);
  /// Offers the lease from its holder to another operator session.
  LeaseOutcome offer(std::string_view from_session, const LeaseSession& to, LeaseTime now);
  /// Accepts the offer addressed to `who`; control passes without a gap (no stop).
  LeaseOutcome accept(const LeaseSession& who, LeaseTime now);
  /// Declines the offer addressed to `session`; the holder keeps the lease.
  LeaseOutcome decline(std::string_view session, LeaseTime now);

  /// Any message or heartbeat from `session`; renews the lease if it is the holder.
  void activity(std::string_view session, LeaseTime now);
  /// The session re-authenticated as `now_as`. If it holds the lease and `now_as` is another
  /// principal or lacks the operator role, the lease ends: returns that expiry (stop). An open
  /// offer to it ends as well if it may no longer accept. (Issue #16: a holder re-authenticated
  /// as a viewer stayed the holder under its old name.)
  std::optional<LeaseExpiry> reauthenticated(std::string_view session, const Principal& now_as);
  /// The session closed. If it held the lease, the lease ends: returns that expiry (stop).
  /// Never returns (or clears) an expiry noticed earlier for another session: that one is
  /// poll()'s alone, so closing an unrelated connection cannot cancel a pending stop.
  std::optional<LeaseExpiry> disconnected(std::string_view session, LeaseTime now);
  /// Call periodically (every cycle of the network thread): expires a silent holder and lapses
  /// old offers. Returns each expiry noticed by any call exactly once, and the caller must then
  /// stop the robot. This is the only way to consume such an expiry.
  std::optional<LeaseExpiry> poll(LeaseTime now);

  /// The current holder, if any.
  const std::optional<LeaseHolder>& holder() const { return holder_; }
  /// The open handover offer, if any.
  const std::optional<LeaseOffer>& pending_offer() const { return offer_; }
  /// True if `session` holds the lease.
  bool is_holder(std::string_view session) const;
  /// When the holder's lease lapses if it stays silent from now on (nullopt: nobody holds it).
  std::optional<LeaseTime> expires_at() const {
    if (!holder_) return std::nullopt;
    return last_activity_ + config_.heartbeat_timeout;
  }

  /// Engages the emergency stop. Anyone connected may; `name` is who, for display and audit.
  void engage_estop(std::string_view name, std::string_view reason);
  /// Releases the emergency stop; only the lease holder may.
  LeaseOutcome release_estop(std::string_view session);
  /// The emergency-stop latch.
  const EstopState& estop() const { return estop_; }

  const LeaseConfig& config() const { return config_; }

 private:
  LeaseConfig config_;
  std::optional<LeaseHolder> holder_;
  LeaseTime last_activity_{};
  std::optional<LeaseOffer> offer_;
  std::optional<LeaseExpiry> unreported_;  // expiry noticed but not yet returned by poll()
  EstopState estop_;

  bool expire_if_due(LeaseTime now);
};

}  // namespace safenav::security
