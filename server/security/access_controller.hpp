#pragma once
// Everything the network thread needs to decide about a connection or a message, in one object:
// listen policy, tokens, TLS checks and origin policy at construction; per-session principal and
// rate limit; the control lease and the emergency stop. The server calls:
//
//   handshake and  admit_headers(origin, host, what)             -> refuse if !allowed
//   HTTP request
//   connection     open(session, peer, now) / close(session, now) -> expiry: stop the robot
//   every message  check_size(bytes), then after parsing admit(session, op, now)
//   "auth"         authenticate(session, token)
//   lease_* ops    lease_request(session, op, target, now)
//   estop/release  engage_estop(session, reason) / release_estop(session)
//   every cycle    poll(now)                                    -> expiry: stop the robot
//
// Thread safety: none inside; owned and called by the one network thread (lws service thread).

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "server/security/access.hpp"
#include "server/security/authenticator.hpp"
#include "server/security/control_lease.hpp"
#include "server/security/origin.hpp"
#include "server/security/rate_limit.hpp"
#include "server/security/security_config.hpp"

namespace safenav::security {

/// Outcome of a message-level check, with the API error code to send if refused.
struct Admission {
  bool allowed{false};
  std::string code;     ///< "not_allowed", "busy", "rate_limited", "too_large"; "" if allowed
  std::string message;  ///< for the client and the audit log
};

/// The access controller. See the file comment.
class AccessController {
 public:
  /// Validates the listen address against the configuration, loads the token file, checks the
  /// TLS files and builds the origin policy for `bound_port`. Throws (std::invalid_argument or
  /// std::runtime_error with the reason) before any socket is served.
  AccessController(const SecurityConfig& config, std::string_view listen_address,
                   std::uint16_t bound_port);

  /// Start-up warnings to print (no TLS on a network address, certificate dates, key mode).
  const std::vector<std::string>& warnings() const { return warnings_; }
  /// True if sessions must authenticate (a token file is configured).
  bool auth_required() const { return authenticator_.has_value(); }
  const OriginPolicy& origin_policy() const { return origin_; }
  const ControlLease& lease() const { return lease_; }

  /// WebSocket handshake: may a page of this origin (nullopt: no header) connect?
  Admission admit_origin(std::optional<std::string_view> origin) const;
  /// Every HTTP request and WebSocket handshake (`what`: "WebSocket", "HTTP request"): the
  /// Host must name this server (DNS rebinding) and an Origin, when sent, must be allowed. An
  /// unreadable header of either kind is refused.
  Admission admit_headers(const HeaderField& origin, const HeaderField& host,
                          std::string_view what) const;

  /// A session connected. Without a token file it is the local principal at once.
  void open(const std::string& session, const std::string& peer, LeaseTime now);
  /// A session closed; if it held the lease the expiry is returned (stop the robot).
  std::optional<LeaseExpiry> close(std::string_view session, LeaseTime now);

  /// Size cap, before parsing.
  Admission check_size(std::size_t bytes) const;
  /// After parsing: rate limit (the emergency stop is exempt), lease activity, role and lease
  /// rules. Unknown sessions are refused.
  Admission admit(std::string_view session, Operation op, LeaseTime now);

  /// Handles {"op":"auth"} and HTTP bearer tokens: on success the session becomes that
  /// principal. Failed attempts are limited per peer address (kFailedAuthPerPeer), across all
  /// of its sessions and HTTP requests: beyond it the token is not even checked
  /// ("rate_limited", HTTP 429).
  Admission authenticate(std::string_view session, std::string_view token);
  /// After a successful authenticate() of a session that may hold the lease: ends a lease the
  /// new principal may not hold (returns the expiry: stop the robot).
  std::optional<LeaseExpiry> principal_changed(std::string_view session);
  /// Failed authentications per peer since the last call (for one aggregate audit record per
  /// peer instead of one per guess); resets the counts.
  std::vector<std::pair<std::string, std::uint64_t>> take_failed_auth_counts();

  /// lease_acquire / lease_release / lease_handover (target = session id) / lease_accept /
  /// lease_decline. Call after admit() allowed the op.
  LeaseOutcome lease_request(std::string_view session, Operation op, std::string_view target,
                             LeaseTime now);

  /// Emergency stop from `session` (always accepted; returns who, for the event).
  std::string engage_estop(std::string_view session, std::string_view reason);
  /// Releases the emergency stop (lease holder only).
  LeaseOutcome release_estop(std::string_view session);

  /// Expires a silent lease holder: stop the robot when this returns a value.
  std::optional<LeaseExpiry> poll(LeaseTime now) { return lease_.poll(now); }

  /// The session's principal, if authenticated (or local).
  std::optional<Principal> principal(std::string_view session) const;
  /// "alice" or "unauthenticated session s3": for events and the audit log.
  std::string display_name(std::string_view session) const;
  /// The session's peer address as given to open().
  std::string peer(std::string_view session) const;

 private:
  struct Session {
    std::string peer;
    std::optional<Principal> principal;
    TokenBucket bucket;
  };
  /// What is known about one peer address, over all of its connections.
  struct Peer {
    TokenBucket failed_auth;      ///< failed authentications it may still make
    std::uint64_t unreported{0};  ///< failed authentications not yet taken for the audit
  };
  Session* find(std::string_view session);
  const Session* find(std::string_view session) const;
  Peer& peer_state(const std::string& peer, LeaseTime now);

  SecurityConfig config_;
  std::optional<Authenticator> authenticator_;
  OriginPolicy origin_;
  ControlLease lease_;
  std::vector<std::string> warnings_;
  std::map<std::string, Session, std::less<>> sessions_;
  std::map<std::string, Peer, std::less<>> peers_;
};

/// Failed authentications allowed per peer address: 2 per second sustained, burst 10. A person
/// mistyping a token is never slowed down; a guesser gets 2 guesses a second however many
/// sessions it opens.
inline constexpr RateLimitConfig kFailedAuthPerPeer{2.0, 10.0};
/// Peers remembered at most; beyond it peers whose failure budget is full again are forgotten.
inline constexpr std::size_t kMaxRememberedPeers = 4096;

}  // namespace safenav::security
