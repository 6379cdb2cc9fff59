#include "server/security/access_controller.hpp"

#include <cstdio>

#include "server/security/listen_policy.hpp"
#include "server/security/tls_check.hpp"

namespace safenav::security {

namespace {

Admission allow() { return Admission{true, "", ""}; }
Admission refuse(std::string code, std::string message) {
  return Admission{false, std::move(code), std::move(message)};
}

std::optional<Authenticator> load_authenticator(const SecurityConfig& config) {
  if (!config.tokens_file) return std::nullopt;
  return Authenticator(load_token_file(*config.tokens_file));
}

}  // namespace

AccessController::AccessController(const SecurityConfig& config, std::string_view listen_address,
                                   std::uint16_t bound_port)
    : config_(config),
      authenticator_(load_authenticator(config)),
      origin_(OriginPolicy::defaults_for(listen_address, bound_port, config.tls.has_value(),
                                         config.allowed_origins, config.allow_missing_origin)),
      lease_(config.lease) {
  const ListenCheck listen =
      validate_listen(listen_address, authenticator_.has_value(), config.tls.has_value());
  warnings_ = listen.warnings;
  if (config.tls) {
    const TlsCheck tls = check_tls_files(config.tls->cert, config.tls->key);
    warnings_.insert(warnings_.end(), tls.warnings.begin(), tls.warnings.end());
  }
  // Throws now, not on the first message, if the limits are invalid.
  TokenBucket probe(config_.rate_limit, LeaseClock::now());
  (void)probe;
}

Admission AccessController::admit_origin(std::optional<std::string_view> origin) const {
  if (origin_.allows(origin)) return allow();
  return refuse("not_allowed", "WebSocket from origin '" + std::string(origin.value_or("")) +
                                   "' refused: not in the allowed origins");
}

Admission AccessController::admit_headers(const HeaderField& origin, const HeaderField& host,
                                          std::string_view what) const {
  const std::string kind(what);
  if (!origin_.allows_host(host)) {
    return refuse("not_allowed",
                  host.state == HeaderField::State::unreadable
                      ? kind + " refused: the Host header cannot be read"
                      : kind + " for host '" + host.value +
                            "' refused: not a name of this server (add its origin to "
                            "security.allowed_origins)");
  }
  if (!origin_.allows(origin)) {
    return refuse("not_allowed", origin.state == HeaderField::State::unreadable
                                     ? kind + " refused: the Origin header cannot be read"
                                     : kind + " from origin '" + origin.value +
                                           "' refused: not in the allowed origins");
  }
  return allow();
}

void AccessController::open(const std::string& session, const std::string& peer, LeaseTime now) {
  Session s{peer, std::nullopt, TokenBucket(config_.rate_limit, now)};
  if (!authenticator_) s.principal = local_principal();
  sessions_.insert_or_assign(session, std::move(s));
}

std::optional<LeaseExpiry> AccessController::close(std::string_view session, LeaseTime now) {
  if (auto it = sessions_.find(session); it != sessions_.end()) sessions_.erase(it);
  return lease_.disconnected(session, now);
}

Admission AccessController::check_size(std::size_t bytes) const {
  if (auto error = check_message_size(bytes, config_.max_message_bytes)) {
    return refuse("too_large", *error);
  }
  return allow();
}

Admission AccessController::admit(std::string_view session, Operation op, LeaseTime now) {
  Session* s = find(session);
  if (s == nullptr) return refuse("not_allowed", "unknown session");
  // A panicking user hammering the stop button must never be rate-limited out of stopping.
  if (op != Operation::estop && !s->bucket.try_consume(now)) {
    char limit[96];
    std::snprintf(limit, sizeof limit, "too many messages: at most %g per second (burst %g)",
                  config_.rate_limit.messages_per_second, config_.rate_limit.burst);
    return refuse("rate_limited", limit);
  }
  lease_.activity(session, now);
  const Decision d = authorize(s->principal, op, session, lease_);
  if (d.allowed) return allow();
  return refuse(std::string(refusal_code(d.refusal)), d.message);
}

Admission AccessController::authenticate(std::string_view session, std::string_view token) {
  Session* s = find(session);
  if (s == nullptr) return refuse("not_allowed", "unknown session");
  if (!authenticator_) return allow();  // loopback without tokens: already the local principal
  const auto now = LeaseClock::now();
  Peer& peer = peer_state(s->peer, now);
  // Out of failures: refused without looking at the token, so guessing stays at the rate.
  if (peer.failed_auth.available(now) < 1.0) {
    ++peer.unreported;
    return refuse("rate_limited",
                  "too many failed authentications from " + s->peer + ": at most " +
                      std::to_string(static_cast<int>(kFailedAuthPerPeer.messages_per_second)) +
                      " per second; try again later");
  }
  auto principal = authenticator_->authenticate(token);
  if (!principal) {
    (void)peer.failed_auth.try_consume(now);
    ++peer.unreported;
    return refuse("not_allowed", "authentication failed: unknown token");
  }
  s->principal = std::move(principal);
  return allow();
}

std::optional<LeaseExpiry> AccessController::principal_changed(std::string_view session) {
  const Session* s = find(session);
  if (s == nullptr || !s->principal) return std::nullopt;
  return lease_.reauthenticated(session, *s->principal);
}

AccessController::Peer& AccessController::peer_state(const std::string& peer, LeaseTime now) {
  if (auto it = peers_.find(peer); it != peers_.end()) return it->second;
  if (peers_.size() >= kMaxRememberedPeers) {
    std::erase_if(peers_, [&](const auto& item) {
      TokenBucket bucket = item.second.failed_auth;  // (available() refills: a copy)
      return item.second.unreported == 0 && bucket.available(now) >= kFailedAuthPerPeer.burst;
    });
  }
  // (Still full of peers guessing right now: they share the last entry's fate, bounded.)
  if (peers_.size() >= kMaxRememberedPeers) return peers_.begin()->second;
  return peers_.emplace(peer, Peer{TokenBucket(kFailedAuthPerPeer, now), 0}).first->second;
}

std::vector<std::pair<std::string, std::uint64_t>> AccessController::take_failed_auth_counts() {
  std::vector<std::pair<std::string, std::uint64_t>> out;
  for (auto& [address, peer] : peers_) {
    if (peer.unreported == 0) continue;
    out.emplace_back(address, peer.unreported);
    peer.unreported = 0;
  }
  return out;
}

LeaseOutcome AccessController::lease_request(std::string_view session, Operation op,
                                             std::string_view target, LeaseTime now) {
  const Session* s = find(session);
  if (s == nullptr || !s->principal) {
    return LeaseOutcome{LeaseStatus::not_allowed, "control needs an authenticated session", false};
  }
  const LeaseSession me{std::string(session), *s->principal};
  switch (op) {
    case Operation::lease_acquire:
      return lease_.acquire(me, now);
    case Operation::lease_release:
      return lease_.release(session, now);
    case Operation::lease_accept:
      return lease_.accept(me, now);
    case Operation::lease_decline:
      return lease_.decline(session, now);
    case Operation::lease_handover: {
      const Session* to = find(target);
      if (to == nullptr || !to->principal) {
        return LeaseOutcome{
            LeaseStatus::not_allowed,
            "handover refused: no authenticated session '" + std::string(target) + "'", false};
      }
      return lease_.offer(session, LeaseSession{std::string(target), *to->principal}, now);
    }
    default:
      return LeaseOutcome{LeaseStatus::not_allowed,
                          std::string(operation_name(op)) + " is not a lease operation", false};
  }
}

std::string AccessController::engage_estop(std::string_view session, std::string_view reason) {
  const std::string who = display_name(session);
  lease_.engage_estop(who, reason);
  return who;
}

LeaseOutcome AccessController::release_estop(std::string_view session) {
  return lease_.release_estop(session);
}

std::optional<Principal> AccessController::principal(std::string_view session) const {
  const Session* s = find(session);
  return s != nullptr ? s->principal : std::nullopt;
}

std::string AccessController::display_name(std::string_view session) const {
  const Session* s = find(session);
  if (s != nullptr && s->principal) return s->principal->name;
  std::string name = "unauthenticated session ";
  name.append(session);
  return name;
}

std::string AccessController::peer(std::string_view session) const {
  const Session* s = find(session);
  return s != nullptr ? s->peer : std::string();
}

AccessController::Session* AccessController::find(std::string_view session) {
  const auto it = sessions_.find(session);
  return it == sessions_.end() ? nullptr : &it->second;
}

const AccessController::Session* AccessController::find(std::string_view session) const {
  const auto it = sessions_.find(session);
  return it == sessions_.end() ? nullptr : &it->second;
}

}  // namespace safenav::security
