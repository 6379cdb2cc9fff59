#pragma once
// Internals shared by ws_server.cpp, ws_session.cpp and http_api.cpp. Everything here is used
// on the lws thread only, except where a comment says otherwise.

#include <libwebsockets.h>

#include <chrono>
#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "server/api/plot_history.hpp"
#include "server/api/ws_server.hpp"
#include "server/protocol/session.hpp"
#include "server/protocol/telemetry.hpp"

namespace safenav::logging {
class RunLog;
}
namespace safenav::server {

using SteadyClock = std::chrono::steady_clock;

/// One WebSocket client. Owned by WsServer::Impl::sessions (lws thread).
struct WsSession {
  lws* wsi{nullptr};
  SessionInfo info;
  std::deque<std::string> outbox;  ///< replies and notices, oldest first
  std::size_t outbox_bytes{0};
  double rate_hz{20.0};
  SteadyClock::time_point last_state_sent{};
  double last_state_due_t{-1e9};  ///< frame time [s] at which a state frame was last due
  SteadyClock::time_point last_scan_sent{};
  SteadyClock::time_point last_ping_sent{};  ///< last keep-alive ping written
  SteadyClock::time_point last_pong{};       ///< last pong received (renews the control lease)
  bool ping_wanted{false};                   ///< a keep-alive ping is due for this session
  std::uint64_t last_state_seq{0};
  std::uint64_t last_scan_seq{0};
  bool state_wanted{false};               ///< a newer frame is due for this session
  std::uint64_t state_frames_skipped{0};  ///< due frames left out: the socket was still full
  std::string rx;                         ///< fragments of the message being received
  bool rx_too_large{false};
  std::vector<unsigned char> tx;  ///< LWS_PRE + message, reused between sends
  SteadyClock::time_point connected_at{SteadyClock::now()};
  bool closing{false};  ///< a close was scheduled (auth deadline)
};

/// With a token file, a session that has not authenticated this long after connecting is
/// closed (issue #16: 2,000 unauthenticated sessions sat open indefinitely) [s]. Stopping needs
/// no token; a stranger's UI reconnects by itself and can stop again at once.
inline constexpr std::chrono::seconds kAuthDeadline{60};
/// With a token file, at most this many unauthenticated WebSocket sessions per peer address.
inline constexpr std::size_t kMaxUnauthenticatedPerPeer = 16;

/// One HTTP API request in flight.
struct HttpTransaction {
  std::string path;
  bool post{false};
  std::string body;
  bool body_too_large{false};
  std::string peer;          ///< peer address
  std::string content_type;  ///< Content-Type header of a POST
  std::string bearer;        ///< token of "Authorization: Bearer TOKEN", "" if none
  std::string refusal;       ///< Host / Origin / framing refusal (answered 403 or 400), "" if none
  unsigned refusal_status{0};
  std::string response;  ///< LWS_PRE bytes of padding, then the body
  bool close_after{false};
  bool responded{false};
};

/// Per-connection storage lws allocates for the HTTP protocol.
struct HttpPss {
  HttpTransaction* tx;
};
/// Per-connection storage lws allocates for the WebSocket protocol.
struct WsPss {
  WsSession* session;
};

class AccessGate;
struct FoxgloveState;  // foxglove_session.cpp

struct WsServer::Impl {
  Impl(Runtime& rt, WsServerConfig cfg) : runtime(rt), config(std::move(cfg)) {}

  Runtime& runtime;
  WsServerConfig config;
  lws_context* context{nullptr};
  lws_vhost* vhost{nullptr};
  int bound_port{0};
  std::atomic<bool> stop{false};  // any thread

  AccessGate* access{nullptr};        ///< role / lease / audit checks; null = everything allowed
  logging::RunLog* run_log{nullptr};  ///< events and sampled state; null = not logged
  SteadyClock::time_point last_state_logged{};
  std::uint64_t run_log_errors_seen{0};  ///< write errors already reported as an event
  lws_retry_bo_t keepalive{};            ///< WebSocket ping policy (dead-client detection)
  std::vector<WsSession*> sessions;
  std::uint64_t next_session{1};
  /// The newest broadcast events (serialised), oldest first: a client that connects (or signs
  /// in) gets them as one "events" message, so a reload still shows why the robot paused.
  std::deque<std::string> event_history;
  static constexpr std::size_t kEventHistory = 200;
  /// The plotted signals of the last 12 minutes (GET /api/v1/plots), sampled from the frames
  /// this thread reads anyway.
  PlotHistory plot_history;

  std::uint64_t telemetry_seen{0};
  std::unique_ptr<TelemetryFrame> frame{std::make_unique<TelemetryFrame>()};
  std::string state_with_scan;  ///< newest frame, serialised once
  std::string state_no_scan;
  std::uint64_t frame_seq{0};  ///< seq of the frame in state_with_scan / state_no_scan
  std::uint64_t frame_scan_seq{0};

  // Foxglove protocol and MCAP recording (foxglove_session.cpp, recording_tap.cpp).
  std::shared_ptr<FoxgloveState> foxglove;
  std::uint64_t recorded_generation{0};  ///< RecordingControl::generation() last seen
  std::uint64_t recorded_map_version{~0ull};
  /// Unix time [ns] of frame time 0, fixed at the first frame: the time stamps of every
  /// Foxglove message, live and recorded.
  std::uint64_t epoch_ns{0};

  // lws keeps pointers into these for the context's lifetime.
  std::string web_root;
  std::string uplot_root;
  std::vector<lws_http_mount> mounts;
  std::vector<lws_protocols> protocols;
  std::vector<lws_protocol_vhost_options> mimetypes;

  /// Handles LWS_CALLBACK_EVENT_WAIT_CANCELLED: telemetry and notices from other threads.
  void on_wake();
  /// Queues a text message for one session and asks for a writable callback.
  void send(WsSession* s, std::string message);
  void broadcast(const std::string& message);
  /// Sends the event history to one session ({"type":"events","events":[...]}).
  void send_event_history(WsSession* s);
  /// Broadcasts the access gate's events and expires a silent control-lease holder.
  void service_access();
  /// Appends events and (at most every kRunLogStatePeriod) a state summary to the run log.
  void log_run(const std::vector<std::string>& notices, SteadyClock::time_point now);
};

/// Hands events, parameter changes and map changes to the running recorder, if any
/// (recording_tap.cpp); called from on_wake.
void record_on_wake(WsServer::Impl& im, const std::vector<std::string>& notices);

/// The WebSocket protocol callback (ws_session.cpp).
int ws_callback(lws* wsi, lws_callback_reasons reason, void* user, void* in, std::size_t len);
/// The HTTP API callback (http_api.cpp); also the vhost's default protocol.
int http_callback(lws* wsi, lws_callback_reasons reason, void* user, void* in, std::size_t len);

/// The Impl behind a connection.
inline WsServer::Impl* impl_of(lws* wsi) {
  return static_cast<WsServer::Impl*>(lws_context_user(lws_get_context(wsi)));
}

/// Peer address of a connection ("127.0.0.1").
std::string peer_of(lws* wsi);

}  // namespace safenav::server
