#pragma once
// The libwebsockets front end: one thread (the one calling run()) owns every socket. It serves
// web/ and /vendor/uplot/ through file mounts, the HTTP API (/api/v1, http_api.cpp) and the
// WebSocket protocol "safenav.v1" on /ws (ws_session.cpp), and the Foxglove WebSocket
// protocol ("foxglove.sdk.v1" / "foxglove.websocket.v1", foxglove_session.cpp) on the same port.
// Other threads only call wake() or request_stop(), which go through lws_cancel_service().

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

namespace safenav::logging {
class RunLog;
}

namespace safenav::server {

class Runtime;
class AccessGate;

struct WsServerConfig {
  std::string listen{"127.0.0.1"};         ///< interface address
  int port{8080};                          ///< 0 = ephemeral (see port())
  std::filesystem::path web_root;          ///< served at /; empty = no UI mount
  std::filesystem::path uplot_root;        ///< served at /vendor/uplot/; empty = none
  double scan_rate_hz{10.0};               ///< most scans per second sent to one client [Hz]
  std::size_t max_outbox_bytes{4u << 20};  ///< per-session queue cap before it is dropped [bytes]
  std::string tls_cert;                    ///< PEM certificate; empty = plain HTTP/WS
  std::string tls_key;                     ///< PEM private key (with tls_cert)
  /// lws's own dead-socket reaper: a connection with no pong for ping_hangup_s is closed [s].
  /// Generous on purpose: a slow reader's pong can sit behind its socket buffers, and the
  /// control lease does not depend on it (the lease expires after 3 s without a pong).
  unsigned ping_after_s{5};
  unsigned ping_hangup_s{30};
};

class WsServer {
 public:
  /// Binds the listening socket (throws std::runtime_error naming address and port on failure).
  WsServer(Runtime& runtime, WsServerConfig config);
  ~WsServer();
  WsServer(const WsServer&) = delete;
  WsServer& operator=(const WsServer&) = delete;

  /// The port actually bound (the ephemeral one when configured with 0).
  int port() const;

  /// Services sockets until request_stop(). Runs on the calling thread (the lws thread).
  void run();

  /// Any thread: asks run() to return.
  void request_stop();

  /// Any thread: wakes the lws thread to pick up telemetry and notices.
  void wake();

  /// Before run(): every message then passes the access gate (roles, lease, audit). The gate
  /// must outlive run(); without one every local session may do everything.
  void set_access(AccessGate* gate);

  /// Before run(): events and the state (at kRunLogStateHz) go to this run log, next to the
  /// audit records. It must outlive run(); null = no run log.
  void set_run_log(logging::RunLog* log);

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace safenav::server
