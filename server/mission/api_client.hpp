#pragma once
// A small client for the safenav API v1 WebSocket (libwebsockets, one thread, no threads of its
// own): connect to ws[s]://HOST:PORT/ws with the safenav.v1 subprotocol, send text messages,
// receive whole messages with a timeout. The headless mission runner's transport.

#include <memory>
#include <string>

namespace safenav::server {

/// Where a live server listens, parsed from a URL.
struct ApiEndpoint {
  std::string host;
  int port{8080};
  std::string path{"/ws"};
  bool tls{false};
  /// ws[s]://host:port/path, for messages.
  std::string url() const;
};

/// Parses ws://HOST[:PORT][/PATH], wss://..., or http[s]://HOST[:PORT] (the address the server
/// prints; mapped to ws[s]://HOST:PORT/ws). Throws std::invalid_argument naming the URL and rule.
ApiEndpoint parse_endpoint(const std::string& url);

/// One received event of an ApiLink.
enum class LinkStatus {
  Message,  ///< a whole text message was received
  Timeout,  ///< nothing within the timeout; the link is still up
  Closed,   ///< the connection is gone (closed by the server, reset, or never established)
};

/// A message link to a server: the seam the live mission runner talks through (tests may fake
/// it). Not thread safe: one thread sends and receives.
class ApiLink {
 public:
  virtual ~ApiLink() = default;
  /// Queues one text message; false if the link is closed.
  virtual bool send(const std::string& text) = 0;
  /// Waits up to timeout [s] for the next message (Message: *out holds it).
  virtual LinkStatus receive(double timeout, std::string* out) = 0;
  /// Why the link closed ("" while it is up).
  virtual std::string close_reason() const = 0;
};

struct ApiClientOptions {
  double connect_timeout{10.0};      ///< [s] TCP + TLS + WebSocket handshake
  std::string ca_file;               ///< wss: CA bundle to trust (default: the system's)
  bool allow_self_signed{false};     ///< wss: accept a self-signed server certificate
  std::size_t max_message{8 << 20};  ///< [bytes] a longer message from the server closes the link
};

/// The libwebsockets implementation of ApiLink.
class ApiClient final : public ApiLink {
 public:
  /// Connects and completes the WebSocket handshake; throws std::runtime_error naming the URL
  /// and the reason (refused, timed out, handshake rejected).
  ApiClient(const ApiEndpoint& endpoint, const ApiClientOptions& options = {});
  ~ApiClient() override;
  ApiClient(const ApiClient&) = delete;
  ApiClient& operator=(const ApiClient&) = delete;

  bool send(const std::string& text) override;
  LinkStatus receive(double timeout, std::string* out) override;
  std::string close_reason() const override;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace safenav::server
