#include "server/api/ws_server.hpp"
#include "server/api/file_mount.hpp"

#include <arpa/inet.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <stdexcept>

#include "server/api/access_gate.hpp"
#include "server/api/foxglove_session.hpp"
#include "server/api/ws_internal.hpp"
#include "server/logging/run_log.hpp"
#include "server/protocol/protocol.hpp"
#include "server/recording/foxglove_encode.hpp"
#include "server/runtime/runtime.hpp"

namespace safenav::server {
namespace {

// The run log's state sample period: 2 Hz, so a crash loses at most the last second of state
// together with the writer's <= 1 s flush bound (docs/safety.md "Run log").
constexpr auto kRunLogStatePeriod = std::chrono::milliseconds(500);

// Three pings per 3 s lease heartbeat timeout: one lost pong does not cost the lease.
constexpr auto kKeepAlivePingPeriod = std::chrono::seconds(1);

void lws_log_to_spdlog(int level, const char* line) {
  std::string text(line);
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
  if (level & LLL_ERR) {
    spdlog::error("lws: {}", text);
  } else if (level & LLL_WARN) {
    spdlog::warn("lws: {}", text);
  } else {
    spdlog::debug("lws: {}", text);
  }
}

}  // namespace

std::string peer_of(lws* wsi) {
  char name[64] = {};
  lws_get_peer_simple(wsi, name, sizeof name);
  return name;
}

WsServer::WsServer(Runtime& runtime, WsServerConfig config)
    : impl_(std::make_unique<Impl>(runtime, std::move(config))) {
  Impl& im = *impl_;
  if (im.config.port < 0 || im.config.port > 65535) {
    throw std::invalid_argument("port = " + std::to_string(im.config.port) +
                                " is invalid: must be 0..65535");
  }
  lws_set_log_level(LLL_ERR | LLL_WARN, lws_log_to_spdlog);

  // Order matters only for the default: protocols[0] gets plain HTTP and any WebSocket that
  // names no subprotocol (which it refuses).
  im.protocols.push_back({"http-api", http_callback, sizeof(HttpPss), 0, 0, nullptr, 0});
  im.protocols.push_back({protocol::kWsSubprotocol, ws_callback, sizeof(WsPss),
                          protocol::kMaxClientMessageBytes, 0, nullptr, 0});
  // Foxglove / Lichtblick: the same protocol under its current and its older name (clients
  // ask for one or both; accepting only one broke clients of other bridges).
  im.foxglove = make_foxglove_state();
  for (const char* name : {kFoxgloveSubprotocol, kFoxgloveLegacySubprotocol}) {
    im.protocols.push_back({name, foxglove_callback, foxglove_pss_size(),
                            protocol::kMaxClientMessageBytes, 0, nullptr, 0});
  }
  im.protocols.push_back({nullptr, nullptr, 0, 0, 0, nullptr, 0});

  im.mimetypes.push_back({nullptr, nullptr, ".mjs", "text/javascript"});
  im.mimetypes.push_back({nullptr, nullptr, ".map", "application/json"});
  im.mimetypes[0].next = &im.mimetypes[1];

  im.web_root = im.config.web_root.string();
  im.uplot_root = im.config.uplot_root.string();
  im.mounts.reserve(3);
  {
    lws_http_mount api{};
    api.mountpoint = protocol::kApiPrefix;
    api.mountpoint_len = static_cast<unsigned char>(std::strlen(protocol::kApiPrefix));
    api.origin = "http-api";
    api.origin_protocol = LWSMPRO_CALLBACK;
    im.mounts.push_back(api);
  }
  if (!im.uplot_root.empty()) {
    im.mounts.push_back(file_mount("/vendor/uplot", im.uplot_root));
    im.mounts.back().extra_mimetypes = im.mimetypes.data();
  }
  if (!im.web_root.empty()) {
    im.mounts.push_back(file_mount("/", im.web_root));
    im.mounts.back().extra_mimetypes = im.mimetypes.data();
  }
  for (std::size_t i = 0; i + 1 < im.mounts.size(); ++i)
    im.mounts[i].mount_next = &im.mounts[i + 1];

  lws_context_creation_info info{};
  info.port = im.config.port;
  info.iface = im.config.listen.c_str();
  info.protocols = im.protocols.data();
  info.mounts = im.mounts.data();
  info.user = &im;
  info.options = LWS_SERVER_OPTION_HTTP_HEADERS_SECURITY_BEST_PRACTICES_ENFORCE |
                 LWS_SERVER_OPTION_VALIDATE_UTF8;
  in_addr v4{};
  if (inet_pton(AF_INET, im.config.listen.c_str(), &v4) == 1) {
    info.options |= LWS_SERVER_OPTION_DISABLE_IPV6;
  }
  if (!im.config.tls_cert.empty()) {
    info.options |= LWS_SERVER_OPTION_DO_SSL_GLOBAL_INIT;
    info.ssl_cert_filepath = im.config.tls_cert.c_str();
    info.ssl_private_key_filepath = im.config.tls_key.c_str();
  }
  // lws pings a connection that has been silent this long and hangs up if nothing comes back:
  // half-open sockets of vanished clients are reclaimed. The lease has its own, faster
  // keep-alive (kKeepAlivePingPeriod pings, pongs renew it).
  im.keepalive.secs_since_valid_ping = static_cast<std::uint16_t>(im.config.ping_after_s);
  im.keepalive.secs_since_valid_hangup = static_cast<std::uint16_t>(im.config.ping_hangup_s);
  info.retry_and_idle_policy = &im.keepalive;
  info.timeout_secs = 10;
  info.ka_time = 0;
  im.context = lws_create_context(&info);
  if (im.context == nullptr) {
    throw std::runtime_error("cannot listen on " + im.config.listen + ":" +
                             std::to_string(im.config.port) +
                             " (address in use, not local, or not permitted)");
  }
  im.vhost = lws_get_vhost_by_name(im.context, "default");
  im.bound_port = im.vhost != nullptr ? lws_get_vhost_listen_port(im.vhost) : im.config.port;
  if (im.bound_port <= 0) {
    lws_context_destroy(im.context);
    im.context = nullptr;
    throw std::runtime_error("cannot listen on " + im.config.listen + ":" +
                             std::to_string(im.config.port));
  }
}

WsServer::~WsServer() {
  if (impl_->context != nullptr) lws_context_destroy(impl_->context);
  for (WsSession* s : impl_->sessions) delete s;
}

int WsServer::port() const { return impl_->bound_port; }

void WsServer::run() {
  while (!impl_->stop.load()) {
    if (lws_service(impl_->context, 0) < 0) break;
    impl_->service_access();
  }
}

void WsServer::request_stop() {
  impl_->stop.store(true);
  lws_cancel_service(impl_->context);
}

void WsServer::wake() { lws_cancel_service(impl_->context); }

void WsServer::set_access(AccessGate* gate) { impl_->access = gate; }

void WsServer::set_run_log(logging::RunLog* log) { impl_->run_log = log; }

void WsServer::Impl::log_run(const std::vector<std::string>& notices, SteadyClock::time_point now) {
  for (const auto& n : notices) {
    auto event = nlohmann::json::parse(n, nullptr, false);
    if (event.is_discarded() || event.value("type", "") != protocol::type::kEvent) continue;
    event.erase("type");
    run_log->append("event", std::move(event));
  }
  if (frame->seq == 0 || now - last_state_logged < kRunLogStatePeriod) return;
  last_state_logged = now;
  const std::uint64_t errors = run_log->stats().write_errors;
  if (errors != run_log_errors_seen) {
    // The log cannot say this about itself: tell the operator, keep driving (a full disk is
    // no reason to stop the robot, but it is a reason to know the log is incomplete).
    const std::string message = "run log: " + std::to_string(errors - run_log_errors_seen) +
                                " write(s) failed (disk full or file too large?); records lost";
    spdlog::error("{}", message);
    broadcast(nlohmann::json{
        {"type", protocol::type::kEvent}, {"level", "error"}, {"message", message}, {"t", frame->t}}
                  .dump());
    run_log_errors_seen = errors;
  }
  const TelemetryFrame& f = *frame;
  auto pose = [](const Pose2& p) { return nlohmann::json{{"x", p.x}, {"y", p.y}, {"yaw", p.yaw}}; };
  run_log->append(
      "state",
      {{"seq", f.seq},
       {"t_server", f.t},
       {"pose", pose(f.pose)},
       {"velocity", {{"v", f.velocity.v}, {"omega", f.velocity.omega}}},
       {"command", {{"v", f.command.v}, {"omega", f.command.omega}}},
       {"nav", to_string(f.nav)},
       {"goal", f.has_goal ? pose(f.goal) : nlohmann::json(nullptr)},
       {"mission", {{"index", f.mission_index}, {"count", f.mission_count}}},
       {"min_clearance",
        std::isfinite(f.min_clearance) ? nlohmann::json(f.min_clearance) : nlohmann::json(nullptr)},
       {"z_safe", f.z_safe},
       {"estop", f.estop}},
      logging::RecordPriority::state);
}

void WsServer::Impl::service_access() {
  if (access == nullptr) return;
  access->poll();
  for (const auto& n : access->take_notices()) broadcast(n);
}

void WsServer::Impl::send(WsSession* s, std::string message) {
  if (s->outbox_bytes + message.size() > config.max_outbox_bytes) {
    spdlog::warn("session {} ({}): outbox over {} bytes, closing the slow client", s->info.id,
                 s->info.peer, config.max_outbox_bytes);
    lws_set_timeout(s->wsi, PENDING_TIMEOUT_CLOSE_SEND, LWS_TO_KILL_ASYNC);
    return;
  }
  s->outbox_bytes += message.size();
  s->outbox.push_back(std::move(message));
  lws_callback_on_writable(s->wsi);
}

void WsServer::Impl::broadcast(const std::string& message) {
  // Every broadcast "event" (navigator, planner, access gate, run log) is also kept for replay.
  if (message.find("\"type\":\"event\"") != std::string::npos) {
    event_history.push_back(message);
    if (event_history.size() > kEventHistory) event_history.pop_front();
  }
  // Events name people and places ("alice took control"): a stranger learns nothing before auth.
  for (WsSession* s : sessions) {
    if (access != nullptr && !access->may_watch(s->info)) continue;
    send(s, message);
  }
}

void WsServer::Impl::send_event_history(WsSession* s) {
  if (access != nullptr && !access->may_watch(s->info)) return;
  std::string m = "{\"type\":\"events\",\"events\":[";
  for (std::size_t i = 0; i < event_history.size(); ++i) {
    if (i > 0) m += ',';
    m += event_history[i];
  }
  m += "]}";
  send(s, std::move(m));
}

void WsServer::Impl::on_wake() {
  std::vector<std::string> notices;
  runtime.drain_notices(&notices);
  for (const auto& n : notices) broadcast(n);

  const bool fresh = runtime.read_telemetry(&telemetry_seen, frame.get());
  const auto now = SteadyClock::now();
  if (run_log != nullptr) log_run(notices, now);
  if (fresh && epoch_ns == 0) {
    // The Runtime's (the recorder's too), so live and recorded stamps agree.
    epoch_ns = runtime.frame_epoch_ns() != 0
                   ? runtime.frame_epoch_ns()
                   : recording::unix_now_ns() - recording::frame_time_ns(0, frame->t);
  }
  record_on_wake(*this, notices);
  foxglove_on_wake(*this, notices, fresh);
  if (!fresh) return;
  plot_history.add(*frame);
  const double runtime_period_s = frame->loop_period_ms * 1e-3;
  bool any_due = false;
  for (WsSession* s : sessions) {
    if (access != nullptr && access->auth_required() && !s->closing &&
        now - s->connected_at > kAuthDeadline && !access->authenticated(s->info)) {
      spdlog::info("session {} ({}): not authenticated within {} s, closing", s->info.id,
                   s->info.peer, kAuthDeadline.count());
      s->closing = true;
      lws_set_timeout(s->wsi, PENDING_TIMEOUT_CLOSE_SEND, LWS_TO_KILL_ASYNC);
      continue;
    }
    if (!s->ping_wanted && now - s->last_ping_sent >= kKeepAlivePingPeriod) {
      s->ping_wanted = true;
      lws_callback_on_writable(s->wsi);
    }
    if (access != nullptr && !access->may_watch(s->info)) continue;
    // Due by the frames' own time stamps (regular, from the control loop), not by when this
    // thread got round to it: lws-thread jitter then cannot raise a 20 Hz subscription to 24 Hz.
    // Half a control period of slack keeps a 20 Hz subscriber at 20 Hz on a 40 Hz stream.
    const double period = 1.0 / s->rate_hz - 0.5 * runtime_period_s;
    if (s->state_wanted || frame->t - s->last_state_due_t >= period) {
      if (!s->state_wanted) s->last_state_due_t = frame->t;
      s->state_wanted = true;
      any_due = true;
    }
  }
  // Serialised once for every session, and only when someone is due: at 20 Hz subscriptions
  // every other 40 Hz frame costs the lws thread nothing.
  if (!any_due) return;
  frame_seq = frame->seq;
  const nlohmann::json devices = runtime.devices();
  nlohmann::json message = state_message(*frame, false);
  message["devices"] = devices;
  const nlohmann::json control =
      access != nullptr ? access->control_json() : nlohmann::json(nullptr);
  message["control"] = control;
  const nlohmann::json recording = runtime.recording_status();
  message["recording"] = recording;
  state_no_scan = message.dump();
  frame_scan_seq = frame->scan_seq;
  if (frame_scan_seq != 0) {
    message = state_message(*frame, true);
    message["devices"] = devices;
    message["control"] = control;
    message["recording"] = recording;
    state_with_scan = message.dump();
  } else {
    state_with_scan = state_no_scan;
  }
  for (WsSession* s : sessions) {
    if (s->state_wanted) lws_callback_on_writable(s->wsi);
  }
}

}  // namespace safenav::server
