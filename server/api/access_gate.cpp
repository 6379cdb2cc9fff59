#include "server/api/access_gate.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "server/logging/audit_log.hpp"
#include "server/protocol/protocol.hpp"

namespace safenav::server {

using nlohmann::json;
using protocol::ErrorCode;
using security::Operation;

namespace {

ErrorCode code_of(std::string_view code) {
  if (code == "busy") return ErrorCode::Busy;
  if (code == "rate_limited") return ErrorCode::RateLimited;
  if (code == "too_large") return ErrorCode::TooLarge;
  return ErrorCode::NotAllowed;
}

ErrorCode code_of(security::LeaseStatus status) {
  return status == security::LeaseStatus::busy ? ErrorCode::Busy : ErrorCode::NotAllowed;
}

json pose_json(const Pose2& p) { return {{"x", p.x}, {"y", p.y}, {"yaw", p.yaw}}; }

// What the command asked for, for the audit record (never the token).
json requested_value(const Command& cmd) {
  switch (cmd.op) {
    case Op::Goal:
    case Op::SetInitialPose:
      return pose_json(cmd.pose);
    case Op::SetPoseEstimate: {
      json v = pose_json(cmd.pose);
      if (std::isfinite(cmd.sigma_xy)) v["sigma_xy"] = cmd.sigma_xy;
      if (std::isfinite(cmd.sigma_yaw)) v["sigma_yaw"] = cmd.sigma_yaw;
      return v;
    }
    case Op::Mission: {
      json goals = json::array();
      for (const Pose2& g : cmd.goals) goals.push_back(pose_json(g));
      return goals;
    }
    case Op::Estop:
      return {{"reason", cmd.reason}};
    case Op::SetParams:
      return cmd.values;
    case Op::LoadMap:
      return {{"path", cmd.path}};
    case Op::SetZones:
      if (!cmd.path.empty()) return {{"path", cmd.path}};
      return {{"filters", cmd.zone_filters.size()}};
    case Op::RecordStart:
      return {{"dir", cmd.path}};
    case Op::LeaseHandover:
      return {{"to", cmd.target}};
    case Op::Subscribe:
      return {{"rate_hz", cmd.rate_hz}};
    case Op::Teleop:
      return {{"v", cmd.twist.v}, {"omega", cmd.twist.omega}};
    default:
      return nullptr;
  }
}

// Operations whose outcome does not change anything: not audited (a viewer's 20 Hz stream
// of heartbeats would drown the trail).
// Teleop arrives at 10 Hz while a key is held: its start and end are the Navigator's events
// (in the run log), a refused one is still audited.
bool audited(Op op, bool accepted) {
  return op != Op::GetParams && op != Op::Subscribe && op != Op::Heartbeat &&
         (op != Op::Teleop || !accepted);
}

// Hand-over targets listed in the control object (the rest are only counted).
constexpr std::size_t kMaxListedOperators = 8;

// Seconds from `now` until `t`, never negative, rounded to 0.1 s (for display) [s].
double seconds_until(security::LeaseTime t, security::LeaseTime now) {
  const double s = std::chrono::duration<double>(t - now).count();
  return s > 0 ? std::round(s * 10.0) / 10.0 : 0.0;
}

Command pause_command() {
  Command c;
  c.op = Op::Pause;
  return c;
}

}  // namespace

security::Operation operation_of(Op op) {
  switch (op) {
    case Op::Goal:
      return Operation::goal;
    case Op::Mission:
      return Operation::mission;
    case Op::Cancel:
      return Operation::cancel;
    case Op::Pause:
      return Operation::pause;
    case Op::Resume:
      return Operation::resume;
    case Op::Estop:
      return Operation::estop;
    case Op::Release:
      return Operation::release;
    case Op::SetParams:
      return Operation::set_params;
    case Op::LoadMap:
    case Op::SetZones:  // zones change where a moving robot may go: the rights of load_map
      return Operation::load_map;
    case Op::SetInitialPose:
      return Operation::set_initial_pose;
    case Op::SetPoseEstimate:
      return Operation::set_pose_estimate;
    case Op::GlobalLocalization:
      return Operation::global_localization;
    case Op::Auth:
      return Operation::auth;
    case Op::LeaseAcquire:
      return Operation::lease_acquire;
    case Op::LeaseRelease:
      return Operation::lease_release;
    case Op::LeaseHandover:
      return Operation::lease_handover;
    case Op::LeaseAccept:
      return Operation::lease_accept;
    case Op::LeaseDecline:
      return Operation::lease_decline;
    case Op::LeaseRequest:
      // Asking needs what taking needs: the operator role.
      return Operation::lease_acquire;
    case Op::RecordStart:
    case Op::RecordStop:
      return Operation::record;
    case Op::Teleop:
      return Operation::teleop;
    case Op::GetParams:
    case Op::Subscribe:
    case Op::Heartbeat:
      return Operation::watch;
  }
  return Operation::watch;
}

AccessGate::AccessGate(Runtime& runtime, security::AccessController& acl, logging::AuditLog* audit)
    : runtime_(runtime), acl_(acl), audit_(audit) {}

security::Admission AccessGate::admit_origin(std::optional<std::string_view> origin) const {
  return acl_.admit_origin(origin);
}

std::string AccessGate::roles_of(std::string_view session) const {
  const auto principal = acl_.principal(session);
  if (!principal) return "unauthenticated";
  std::string roles;
  for (const auto role : principal->roles) {
    if (!roles.empty()) roles += ",";
    roles += security::role_name(role);
  }
  return roles.empty() ? "none" : roles;
}

void AccessGate::open(SessionInfo* session) {
  acl_.open(session->id, session->peer, Clock::now());
  session->role = roles_of(session->id);
  refresh_operator(session->id);
}

void AccessGate::refresh_operator(std::string_view session) {
  std::erase_if(operators_, [&](const OperatorSession& o) { return o.session == session; });
  const auto principal = acl_.principal(session);
  if (principal && security::has_role(*principal, security::Role::operator_)) {
    operators_.push_back({std::string(session), principal->name});
  }
}

void AccessGate::close(const SessionInfo& session) {
  const auto now = Clock::now();
  std::erase_if(operators_, [&](const OperatorSession& o) { return o.session == session.id; });
  if (request_ && request_->session == session.id) request_.reset();
  write_summaries(refusals_.closed(session.id));
  if (const auto expiry = acl_.close(session.id, now)) {
    stop_robot("control lease of " + expiry->holder_name + " ended (" + expiry->reason +
               "): robot paused");
  }
  prune_request(now);
}

bool AccessGate::may_watch(const SessionInfo& session) const {
  const auto principal = acl_.principal(session.id);
  return principal && security::permits(*principal, Operation::watch);
}

void AccessGate::alive(const SessionInfo& session) {
  // A pong counts as activity; a refusal here (rate limit) only means it did not renew.
  (void)acl_.admit(session.id, Operation::watch, Clock::now());
}

std::optional<Reply> AccessGate::check_size(std::size_t bytes) const {
  const auto a = acl_.check_size(bytes);
  if (a.allowed) return std::nullopt;
  return Reply::refused(code_of(a.code), a.message);
}

void AccessGate::poll() {
  const auto now = Clock::now();
  if (const auto expiry = acl_.poll(now)) {
    stop_robot("control lease of " + expiry->holder_name + " expired (" + expiry->reason +
               "): robot paused");
  }
  prune_request(now);
  if (now - last_summary_ >= kRefusalReportPeriod) {
    last_summary_ = now;
    write_summaries(refusals_.take());
    write_failed_auth();
  }
}

void AccessGate::prune_request(Clock::time_point now) {
  if (!request_) return;
  const auto& holder = acl_.lease().holder();
  if (now >= request_->expires) {
    event("info", request_->name + "'s request for control lapsed");
    request_.reset();
  } else if (!holder || holder->session == request_->session) {
    // Granted, or the lease is free (the requester can simply take it).
    request_.reset();
  }
}

std::vector<std::string> AccessGate::take_notices() {
  std::vector<std::string> out;
  out.swap(notices_);
  return out;
}

json AccessGate::control_json() const {
  const auto now = Clock::now();
  const auto& lease = acl_.lease();
  const auto& holder = lease.holder();
  const auto& offer = lease.pending_offer();
  const auto expires = lease.expires_at();
  const bool requested = request_ && now < request_->expires;
  // Every state frame carries this object, to every client: list a few hand-over targets, not
  // all of them (without a token file each of 200 load-test clients is an operator).
  json operators = json::array();
  for (std::size_t i = 0; i < operators_.size() && i < kMaxListedOperators; ++i) {
    operators.push_back({{"session", operators_[i].session}, {"name", operators_[i].name}});
  }
  const auto timeout = std::chrono::duration<double>(lease.config().heartbeat_timeout).count();
  return {{"holder", holder ? json(holder->name) : json(nullptr)},
          {"session", holder ? json(holder->session) : json(nullptr)},
          {"expires_in", expires ? json(seconds_until(*expires, now)) : json(nullptr)},
          {"timeout_s", timeout},
          {"offer_to", offer ? json(offer->to_session) : json(nullptr)},
          {"offer_to_name", offer ? json(offer->to_name) : json(nullptr)},
          {"offer_expires_in", offer ? json(seconds_until(offer->expires, now)) : json(nullptr)},
          {"request_from", requested ? json(request_->session) : json(nullptr)},
          {"request_name", requested ? json(request_->name) : json(nullptr)},
          {"request_expires_in",
           requested ? json(seconds_until(request_->expires, now)) : json(nullptr)},
          {"operators", std::move(operators)},
          {"operators_total", operators_.size()}};
}

void AccessGate::event(std::string_view level, const std::string& message) {
  const double t = std::chrono::duration<double>(Clock::now() - started_).count();
  notices_.push_back(json{
      {"type", protocol::type::kEvent},
      {"level", level},
      {"message", message},
      {"t", t}}.dump());
}

void AccessGate::stop_robot(const std::string& why) {
  // Nobody is in control any more: hold the robot (a new holder may resume).
  SessionInfo system{"server", "", "system", "internal"};
  const Reply r = runtime_.execute(pause_command(), system);
  spdlog::warn("{}", why);
  event("warn", r.ok ? why : why + " (pause refused: " + r.message + ")");
}

void AccessGate::audit(const SessionInfo& session, const Command& cmd, const Reply& reply,
                       const json& old_value) {
  if (audit_ == nullptr || !audited(cmd.op, reply.ok)) return;
  logging::AuditEntry e;
  if (const auto p = acl_.principal(session.id)) e.principal = p->name;
  e.session = session.id;
  e.peer = session.peer;
  e.op = std::string(to_string(cmd.op));
  e.old_value = old_value;
  e.new_value = requested_value(cmd);
  e.accepted = reply.ok;
  e.reason = reply.ok ? std::string() : reply.message;
  audit_->record(std::move(e));
}

void AccessGate::account(SessionInfo* session, const Command& cmd, const Reply& reply,
                         const json& old_value) {
  if (reply.ok) {
    refusals_.accepted(session->id);
    audit(*session, cmd, reply, old_value);
    return;
  }
  if (reply.code == ErrorCode::RateLimited) {
    refusals_.count(session->id, session->peer, "rate_limited");
  } else if (cmd.op != Op::Auth) {
    audit(*session, cmd, reply, old_value);  // (failed tokens: per peer, from the acl)
  }
  if (refusals_.refused(session->id)) {
    session->close_requested = true;
    const std::string why =
        "session closed: " + std::to_string(kMaxRefusalsInARow) + " messages refused in a row";
    spdlog::warn("session {} ({}): {}", session->id, session->peer, why);
    audit_record(session->id, session->peer, "close", nullptr, why);
  }
}

void AccessGate::write_summaries(const std::vector<RefusalLedger::Summary>& summaries) {
  for (const auto& s : summaries) {
    audit_record(
        s.session, s.peer, s.what, json{{"refused", s.count}},
        std::to_string(s.count) + " refused (" + s.what + "), counted, not written singly");
  }
}

void AccessGate::write_failed_auth() {
  for (const auto& [peer, count] : acl_.take_failed_auth_counts()) {
    audit_record("", peer, "auth", json{{"failed", count}},
                 std::to_string(count) + " failed authentication(s) from " + peer);
  }
}

void AccessGate::audit_record(std::string session, std::string peer, std::string op, json value,
                              std::string reason) {
  if (audit_ == nullptr) return;
  logging::AuditEntry e;
  e.session = std::move(session);
  e.peer = std::move(peer);
  e.op = std::move(op);
  e.new_value = std::move(value);
  e.accepted = false;
  e.reason = std::move(reason);
  audit_->record(std::move(e));
}

Reply AccessGate::handle(const Command& cmd, SessionInfo* session) {
  const auto now = Clock::now();
  const Operation op = operation_of(cmd.op);
  const auto& rule = security::rule_for(op);
  // A motion command while nobody holds control takes the lease first (one driver at a time,
  // without a separate "take control" click); someone else's lease refuses it below.
  bool took_control = false;
  if (rule.lease == security::LeaseRule::holder && !acl_.lease().holder()) {
    const auto principal = acl_.principal(session->id);
    if (principal && security::permits(*principal, op)) {
      const auto outcome = acl_.lease_request(session->id, Operation::lease_acquire, {}, now);
      took_control = outcome.status == security::LeaseStatus::ok;
    }
  }
  const security::Admission admission = acl_.admit(session->id, op, now);
  Reply reply;
  json old_value = nullptr;
  if (!admission.allowed) {
    reply = Reply::refused(code_of(admission.code), admission.message);
  } else if (is_session_op(cmd.op)) {
    reply = run_session_op(cmd, session);
  } else {
    old_value = value_before(cmd);
    reply = execute_checked(cmd, *session);
  }
  if (took_control && reply.ok) {
    reply.result["control"] = "acquired";
    event("info", acl_.display_name(session->id) + " took control");
  } else if (took_control) {
    // The command was refused (e.g. during an emergency stop): it must not leave its sender
    // holding control (issue #16). Nobody held it before, so nothing else changes.
    (void)acl_.lease_request(session->id, Operation::lease_release, {}, now);
  }
  account(session, cmd, reply, old_value);
  prune_request(Clock::now());
  return reply;
}

json AccessGate::value_before(const Command& cmd) const {
  if (cmd.op == Op::SetParams) {
    const json all = runtime_.params_message()["values"];
    json old = json::object();
    for (const auto& item : cmd.values.items()) {
      if (all.contains(item.key())) old[item.key()] = all[item.key()];
    }
    return old;
  }
  if (cmd.op == Op::LoadMap) {
    const json map = runtime_.map_message();
    return {{"map", map["source"]}, {"version", map["version"]}};
  }
  return nullptr;
}

Reply AccessGate::execute_checked(const Command& cmd, const SessionInfo& session) {
  Reply reply = runtime_.execute(cmd, session);
  if (!reply.ok) return reply;
  if (cmd.op == Op::Estop) {
    const std::string who = acl_.engage_estop(session.id, cmd.reason);
    event("warn", "emergency stop engaged by " + who + ": " + cmd.reason);
  } else if (cmd.op == Op::Release) {
    (void)acl_.release_estop(session.id);
  }
  return reply;
}

Reply AccessGate::run_session_op(const Command& cmd, SessionInfo* session) {
  const auto now = Clock::now();
  switch (cmd.op) {
    case Op::Auth: {
      const auto a = acl_.authenticate(session->id, cmd.token);
      if (!a.allowed) return Reply::refused(code_of(a.code), a.message);
      session->role = roles_of(session->id);
      refresh_operator(session->id);
      if (const auto expiry = acl_.principal_changed(session->id)) {
        stop_robot("control lease of " + expiry->holder_name + " ended (" + expiry->reason +
                   "): robot paused");
      }
      return Reply::accepted({{"name", acl_.display_name(session->id)},
                              {"roles", session->role},
                              {"control", control_json()}});
    }
    case Op::Heartbeat:
      return Reply::accepted({{"control", acl_.lease().is_holder(session->id)}});
    case Op::LeaseRequest:
      return request_control(*session, now);
    case Op::LeaseHandover:
      if (request_ && request_->session == cmd.target && now < request_->expires) {
        return hand_over_to_requester(*session, now);
      }
      break;
    case Op::LeaseDecline:
      if (auto reply = decline_request(*session)) return *reply;
      break;
    default:
      break;
  }
  const auto outcome = acl_.lease_request(session->id, operation_of(cmd.op), cmd.target, now);
  if (outcome.status != security::LeaseStatus::ok) {
    return Reply::refused(code_of(outcome.status), outcome.message);
  }
  event("info", outcome.message.empty()
                    ? std::string(to_string(cmd.op)) + " by " + acl_.display_name(session->id)
                    : outcome.message);
  if (outcome.stop_robot) stop_robot("nobody is in control: robot paused");
  return Reply::accepted({{"message", outcome.message}, {"control", control_json()}});
}

Reply AccessGate::request_control(const SessionInfo& session, Clock::time_point now) {
  const auto& holder = acl_.lease().holder();
  const std::string me = acl_.display_name(session.id);
  if (!holder) {
    return Reply::refused(ErrorCode::NotAllowed,
                          "nobody holds control: take it (lease_acquire) instead of asking");
  }
  if (holder->session == session.id) {
    return Reply::refused(ErrorCode::NotAllowed, "this session already holds control");
  }
  if (request_ && request_->session != session.id && now < request_->expires) {
    return Reply::refused(ErrorCode::Busy, request_->name + " has already asked " + holder->name +
                                               " for control; wait for the answer");
  }
  const bool renewed = request_.has_value();
  request_ = ControlRequest{session.id, me, now + acl_.lease().config().offer_timeout};
  if (!renewed) event("info", me + " asks " + holder->name + " for control");
  return Reply::accepted(
      {{"message", "asked " + holder->name + " for control"}, {"control", control_json()}});
}

Reply AccessGate::hand_over_to_requester(const SessionInfo& session, Clock::time_point now) {
  // The request is the receiver's consent (given less than offer_timeout ago): offer and
  // accept in one step, so control passes without a gap and without a second click.
  const ControlRequest request = *request_;
  const auto offered =
      acl_.lease_request(session.id, Operation::lease_handover, request.session, now);
  if (offered.status != security::LeaseStatus::ok) {
    return Reply::refused(code_of(offered.status), offered.message);
  }
  const auto accepted = acl_.lease_request(request.session, Operation::lease_accept, {}, now);
  if (accepted.status != security::LeaseStatus::ok) {
    return Reply::refused(code_of(accepted.status), accepted.message);
  }
  request_.reset();
  event("info", accepted.message + " (on request)");
  return Reply::accepted({{"message", accepted.message}, {"control", control_json()}});
}

std::optional<Reply> AccessGate::decline_request(const SessionInfo& session) {
  // An offer addressed to this session is what lease_decline is for; only without one does
  // it answer (holder) or withdraw (requester) a request.
  const auto& offer = acl_.lease().pending_offer();
  if (!request_ || (offer && offer->to_session == session.id)) return std::nullopt;
  std::string message;
  if (acl_.lease().is_holder(session.id)) {
    message =
        acl_.display_name(session.id) + " keeps control: " + request_->name + "'s request declined";
  } else if (request_->session == session.id) {
    message = request_->name + " withdrew the request for control";
  } else {
    return std::nullopt;
  }
  request_.reset();
  event("info", message);
  return Reply::accepted({{"message", message}, {"control", control_json()}});
}

std::optional<Reply> AccessGate::check_http_watch(const SessionInfo& request,
                                                  std::string_view bearer) {
  if (!acl_.auth_required()) return std::nullopt;
  const auto now = Clock::now();
  acl_.open(request.id, request.peer, now);
  std::optional<Reply> refusal;
  const auto a = bearer.empty() ? security::Admission{} : acl_.authenticate(request.id, bearer);
  if (bearer.empty() || !a.allowed) {
    refusal = Reply::refused(
        bearer.empty() ? ErrorCode::NotAllowed : code_of(a.code),
        bearer.empty() ? "authentication required: send Authorization: Bearer TOKEN" : a.message);
  } else if (const auto p = acl_.principal(request.id);
             !p || !security::permits(*p, Operation::watch)) {
    refusal = Reply::refused(ErrorCode::NotAllowed, "this token has no role that may watch");
  }
  if (const auto expiry = acl_.close(request.id, now)) {
    stop_robot("control lease of " + expiry->holder_name + " ended (" + expiry->reason +
               "): robot paused");
  }
  return refusal;
}

Reply AccessGate::handle_http(const Command& cmd, const SessionInfo& request,
                              std::string_view bearer) {
  const auto now = Clock::now();
  acl_.open(request.id, request.peer, now);
  Reply reply;
  const Operation op = operation_of(cmd.op);
  const auto& rule = security::rule_for(op);
  std::optional<security::Principal> principal = acl_.principal(request.id);
  if (!bearer.empty()) {
    const auto a = acl_.authenticate(request.id, bearer);
    principal = a.allowed ? acl_.principal(request.id) : std::nullopt;
    if (!a.allowed) reply = Reply::refused(code_of(a.code), a.message);
  }
  const auto& holder = acl_.lease().holder();
  json old_value = nullptr;
  if (!reply.message.empty()) {
    // authentication failed: reply already set
  } else if (!rule.anyone && !principal) {
    reply = Reply::refused(
        ErrorCode::NotAllowed,
        std::string(to_string(cmd.op)) + " needs authentication: send Authorization: Bearer TOKEN");
  } else if (!rule.anyone && !security::permits(*principal, op)) {
    reply = Reply::refused(ErrorCode::NotAllowed, std::string(to_string(cmd.op)) +
                                                      " is not allowed for " + principal->name +
                                                      " (" + roles_of(request.id) + ")");
  } else if (rule.lease != security::LeaseRule::none && holder) {
    reply = Reply::refused(ErrorCode::Busy, std::string(to_string(cmd.op)) + " is refused while " +
                                                holder->name + " is in control of the robot");
  } else if (is_session_op(cmd.op)) {
    reply = Reply::refused(ErrorCode::NotAllowed, "use the WebSocket API for sessions and control");
  } else {
    old_value = value_before(cmd);
    reply = execute_checked(cmd, request);
  }
  if (!reply.ok && !principal) {
    // A stranger's refused requests (and failed tokens, counted per peer by the acl) are
    // written in aggregate: HTTP keep-alive made 5,600 of them a second (issue #16).
    refusals_.count(request.id, request.peer, "unauthenticated_http");
  } else {
    audit(request, cmd, reply, old_value);
  }
  if (const auto expiry = acl_.close(request.id, now)) {
    stop_robot("control lease of " + expiry->holder_name + " ended (" + expiry->reason +
               "): robot paused");
  }
  return reply;
}

}  // namespace safenav::server
