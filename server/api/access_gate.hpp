#pragma once
// Joins the network front end to the security and logging modules: every message a session
// sends passes through AccessGate::handle, which checks it against the access controller (role,
// control lease, rate limit), applies the session-level ops itself (auth, heartbeat, lease_*),
// hands the rest to the Runtime and writes the decision to the audit log. A lease that ends
// with nobody in control (holder disconnected, silent, or released) pauses the robot.
//
// Thread safety: none inside; owned and called by the lws thread only, like AccessController.

#include <chrono>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "server/api/refusal_ledger.hpp"
#include "server/protocol/command.hpp"
#include "server/protocol/session.hpp"
#include "server/runtime/runtime.hpp"
#include "server/security/access_controller.hpp"

namespace safenav::logging {
class AuditLog;
}

namespace safenav::server {

class AccessGate {
 public:
  /// `audit` may be null (no audit trail). Both must outlive the gate.
  AccessGate(Runtime& runtime, security::AccessController& acl, logging::AuditLog* audit);

  /// True if sessions must send {"op":"auth"} before anything but watching.
  bool auth_required() const { return acl_.auth_required(); }
  /// WebSocket handshake: may a page of this origin (nullopt: no header) connect?
  security::Admission admit_origin(std::optional<std::string_view> origin) const;
  /// Every HTTP request and WebSocket handshake: Host (DNS rebinding) and Origin checks.
  security::Admission admit_headers(const security::HeaderField& origin,
                                    const security::HeaderField& host,
                                    std::string_view what) const {
    return acl_.admit_headers(origin, host, what);
  }

  /// A WebSocket session connected: registers it and fills in its role(s).
  void open(SessionInfo* session);
  /// A WebSocket session closed; if it held the control lease the robot is paused.
  void close(const SessionInfo& session);
  /// May this session see the state stream, parameters and map? (With a token file only an
  /// authenticated principal with a role may; a stranger can still press the emergency stop.)
  bool may_watch(const SessionInfo& session) const;
  /// True if the session has a principal (always, without a token file).
  bool authenticated(const SessionInfo& session) const {
    return acl_.principal(session.id).has_value();
  }
  /// Transport-level liveness (a WebSocket pong): renews the lease of its holder.
  void alive(const SessionInfo& session);
  /// Size cap, before parsing (the reply to send if refused).
  std::optional<Reply> check_size(std::size_t bytes) const;

  /// One parsed WebSocket command: access checks, then the op, then the audit record.
  Reply handle(const Command& cmd, SessionInfo* session);
  /// One parsed HTTP command. `bearer` is the Authorization: Bearer token ("" if none). HTTP
  /// has no connection to hold a lease with: motion commands are allowed only while nobody
  /// holds control, and they do not take it.
  Reply handle_http(const Command& cmd, const SessionInfo& request, std::string_view bearer);

  /// May this HTTP request read state (GET)? Always with no token file; otherwise the bearer
  /// token must name a principal with a watching role. Returns the refusal, if any.
  std::optional<Reply> check_http_watch(const SessionInfo& request, std::string_view bearer);

  /// Every service cycle: expires a silent lease holder (the robot is paused).
  void poll();
  /// Events (serialised "event" messages) produced since the last call, for broadcasting.
  std::vector<std::string> take_notices();

  /// The "control" object of hello and state: holder, offer, request, expiry times and the
  /// operator sessions a holder may hand over to (docs/api.md, "Access control").
  nlohmann::json control_json() const;

 private:
  using Clock = security::LeaseClock;

  /// A non-holder operator's "please hand control to me"; it is also that session's consent,
  /// so a handover to it completes at once while the request is open.
  struct ControlRequest {
    std::string session;
    std::string name;
    Clock::time_point expires;
  };
  /// A connected session whose principal has the operator role.
  struct OperatorSession {
    std::string session;
    std::string name;
  };

  Reply run_session_op(const Command& cmd, SessionInfo* session);
  Reply request_control(const SessionInfo& session, Clock::time_point now);
  Reply hand_over_to_requester(const SessionInfo& session, Clock::time_point now);
  std::optional<Reply> decline_request(const SessionInfo& session);
  /// Drops a request that lapsed, was granted, or has nobody left to ask.
  void prune_request(Clock::time_point now);
  void refresh_operator(std::string_view session);
  /// What a command is about to change, for the audit record's old value (null: nothing).
  nlohmann::json value_before(const Command& cmd) const;
  Reply execute_checked(const Command& cmd, const SessionInfo& session);
  void stop_robot(const std::string& why);
  void event(std::string_view level, const std::string& message);
  void audit(const SessionInfo& session, const Command& cmd, const Reply& reply,
             const nlohmann::json& old_value);
  /// Audits a decision, or counts it: rate-limited refusals and failed authentications are
  /// written in aggregate (write_summaries); a session refused kMaxRefusalsInARow times in a
  /// row is marked for closing.
  void account(SessionInfo* session, const Command& cmd, const Reply& reply,
               const nlohmann::json& old_value);
  void write_summaries(const std::vector<RefusalLedger::Summary>& summaries);
  void write_failed_auth();
  void audit_record(std::string session, std::string peer, std::string op, nlohmann::json value,
                    std::string reason);
  std::string roles_of(std::string_view session) const;

  Runtime& runtime_;
  security::AccessController& acl_;
  logging::AuditLog* audit_;
  std::vector<std::string> notices_;
  std::optional<ControlRequest> request_;
  std::vector<OperatorSession> operators_;  // in connection order; kept small (operators only)
  Clock::time_point started_{Clock::now()};
  RefusalLedger refusals_;
  Clock::time_point last_summary_{};
};

/// The access-table operation for a command (heartbeat and subscribe are "watch").
security::Operation operation_of(Op op);

}  // namespace safenav::server
