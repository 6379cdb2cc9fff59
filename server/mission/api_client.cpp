#include "server/mission/api_client.hpp"

#include <libwebsockets.h>

#include <chrono>
#include <cstring>
#include <deque>
#include <stdexcept>
#include <vector>

#include "server/protocol/protocol.hpp"

namespace safenav::server {
namespace {

using Clock = std::chrono::steady_clock;

/// lws_service() no longer honours its timeout (lws >= 3.2): a 10 ms timer bounds every wait.
/// Standard layout with the sul first, so the timer callback can find the context.
struct Tick {
  lws_sorted_usec_list_t sul;
  lws_context* context;
};

void on_tick(lws_sorted_usec_list_t* sul) {
  Tick* tick = reinterpret_cast<Tick*>(sul);
  lws_sul_schedule(tick->context, 0, &tick->sul, on_tick, 10 * LWS_US_PER_MS);
}

int parse_port(const std::string& text, const std::string& url) {
  if (text.empty() || text.size() > 5 || text.find_first_not_of("0123456789") != std::string::npos)
    throw std::invalid_argument("server URL '" + url + "' is invalid: port '" + text +
                                "' must be a number 1..65535");
  const int port = std::stoi(text);
  if (port < 1 || port > 65535)
    throw std::invalid_argument("server URL '" + url + "' is invalid: port " + text +
                                " must be in 1..65535");
  return port;
}

}  // namespace

std::string ApiEndpoint::url() const {
  return std::string(tls ? "wss://" : "ws://") + host + ":" + std::to_string(port) + path;
}

ApiEndpoint parse_endpoint(const std::string& url) {
  ApiEndpoint e;
  std::string rest;
  bool http = false;
  for (const auto& [scheme, tls, is_http] :
       {std::tuple{"ws://", false, false}, std::tuple{"wss://", true, false},
        std::tuple{"http://", false, true}, std::tuple{"https://", true, true}}) {
    if (url.rfind(scheme, 0) == 0) {
      rest = url.substr(std::strlen(scheme));
      e.tls = tls;
      http = is_http;
      break;
    }
  }
  if (rest.empty()) {
    throw std::invalid_argument("server URL '" + url +
                                "' is invalid: must start with ws://, wss://, http:// or https:// "
                                "and name a host, e.g. ws://127.0.0.1:8080");
  }
  const auto slash = rest.find('/');
  const std::string authority = rest.substr(0, slash);
  std::string path = slash == std::string::npos ? "" : rest.substr(slash);
  e.port = e.tls ? 443 : 80;
  if (!authority.empty() && authority.front() == '[') {  // [IPv6]:port
    const auto close = authority.find(']');
    if (close == std::string::npos)
      throw std::invalid_argument("server URL '" + url + "' is invalid: unterminated '['");
    e.host = authority.substr(1, close - 1);
    if (close + 1 < authority.size()) {
      if (authority[close + 1] != ':')
        throw std::invalid_argument("server URL '" + url + "' is invalid: junk after ']'");
      e.port = parse_port(authority.substr(close + 2), url);
    }
  } else {
    const auto colon = authority.find(':');
    e.host = authority.substr(0, colon);
    if (colon != std::string::npos) e.port = parse_port(authority.substr(colon + 1), url);
  }
  if (e.host.empty()) throw std::invalid_argument("server URL '" + url + "' has no host");
  // The address the server prints is its HTTP root: the API socket lives at /ws.
  if (http || path.empty() || path == "/") path = "/ws";
  e.path = path;
  return e;
}

struct ApiClient::Impl {
  ApiClientOptions options;
  std::string url;
  lws_context* context{nullptr};
  lws* wsi{nullptr};
  Tick tick{};
  bool established{false};
  bool closed{false};
  std::string close_reason;
  std::string partial;  // fragments of the message being received
  std::deque<std::string> inbox;
  std::deque<std::vector<unsigned char>> outbox;  // LWS_PRE bytes of headroom, then the text
  std::vector<lws_protocols> protocols;

  void close(std::string why) {
    if (!closed) close_reason = std::move(why);
    closed = true;
    wsi = nullptr;
  }
  int callback(lws* w, lws_callback_reasons reason, void* in, std::size_t len);
  /// Services the socket until `done()` or the deadline.
  template <class Done>
  void service_until(Clock::time_point deadline, Done done) {
    while (!done() && Clock::now() < deadline) lws_service(context, 0);
  }
};

int ApiClient::Impl::callback(lws* w, lws_callback_reasons reason, void* in, std::size_t len) {
  switch (reason) {
    case LWS_CALLBACK_CLIENT_ESTABLISHED:
      established = true;
      return 0;
    case LWS_CALLBACK_CLIENT_CONNECTION_ERROR:
      // lws passes a NUL-terminated reason ("connection refused", "HS: ..." for a rejected
      // handshake) or nothing.
      close(in ? std::string(static_cast<const char*>(in)) : "connection failed");
      return 0;
    case LWS_CALLBACK_WS_PEER_INITIATED_CLOSE: {
      // Payload: 2-byte close code (RFC 6455 §5.5.1) then an optional reason.
      std::string why = "closed by the server";
      if (len >= 2) {
        const auto* p = static_cast<const unsigned char*>(in);
        why += " (code " + std::to_string(p[0] << 8 | p[1]);
        if (len > 2) why += ": " + std::string(reinterpret_cast<const char*>(p + 2), len - 2);
        why += ")";
      }
      close(why);
      return 0;
    }
    case LWS_CALLBACK_CLIENT_CLOSED:
      close("connection closed by the server");
      return 0;
    case LWS_CALLBACK_CLIENT_RECEIVE: {
      if (lws_frame_is_binary(w)) {
        close("server sent a binary frame: API v1 is text (JSON) only");
        return -1;
      }
      if (partial.size() + len > options.max_message) {
        close("server sent a message over " + std::to_string(options.max_message) + " bytes");
        return -1;
      }
      partial.append(static_cast<const char*>(in), len);
      if (lws_is_final_fragment(w) && lws_remaining_packet_payload(w) == 0) {
        inbox.push_back(std::move(partial));
        partial.clear();
      }
      return 0;
    }
    case LWS_CALLBACK_CLIENT_WRITEABLE: {
      if (outbox.empty()) return 0;
      std::vector<unsigned char>& m = outbox.front();
      const std::size_t n = m.size() - LWS_PRE;
      if (lws_write(w, m.data() + LWS_PRE, n, LWS_WRITE_TEXT) < static_cast<int>(n)) {
        close("write to the server failed");
        return -1;
      }
      outbox.pop_front();
      if (!outbox.empty()) lws_callback_on_writable(w);
      return 0;
    }
    default:
      return 0;
  }
}

namespace {

int client_callback(lws* wsi, lws_callback_reasons reason, void* /*user*/, void* in,
                    std::size_t len) {
  lws_context* context = lws_get_context(wsi);
  auto* impl = context ? static_cast<ApiClient::Impl*>(lws_context_user(context)) : nullptr;
  if (!impl) return 0;
  return impl->callback(wsi, reason, in, len);
}

}  // namespace

ApiClient::ApiClient(const ApiEndpoint& endpoint, const ApiClientOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& im = *impl_;
  im.options = options;
  im.url = endpoint.url();
  lws_set_log_level(LLL_ERR, nullptr);
  im.protocols.push_back({protocol::kWsSubprotocol, client_callback, 0, 0, 0, nullptr, 0});
  im.protocols.push_back({nullptr, nullptr, 0, 0, 0, nullptr, 0});

  lws_context_creation_info info{};
  info.port = CONTEXT_PORT_NO_LISTEN;
  info.protocols = im.protocols.data();
  info.user = &im;
  info.gid = static_cast<gid_t>(-1);
  info.uid = static_cast<uid_t>(-1);
  if (endpoint.tls) {
    info.options |= LWS_SERVER_OPTION_DO_SSL_GLOBAL_INIT;
    if (!options.ca_file.empty()) info.client_ssl_ca_filepath = options.ca_file.c_str();
  }
  im.context = lws_create_context(&info);
  if (!im.context) throw std::runtime_error("cannot connect to " + im.url + ": lws context failed");
  im.tick.context = im.context;
  lws_sul_schedule(im.context, 0, &im.tick.sul, on_tick, 10 * LWS_US_PER_MS);

  const std::string host_header = endpoint.host + ":" + std::to_string(endpoint.port);
  lws_client_connect_info ci{};
  ci.context = im.context;
  ci.address = endpoint.host.c_str();
  ci.port = endpoint.port;
  ci.path = endpoint.path.c_str();
  ci.host = host_header.c_str();
  ci.origin = nullptr;  // not a browser page: scripts send no Origin (docs/security.md)
  ci.protocol = protocol::kWsSubprotocol;
  ci.local_protocol_name = protocol::kWsSubprotocol;
  if (endpoint.tls) {
    ci.ssl_connection = LCCSCF_USE_SSL;
    if (options.allow_self_signed)
      ci.ssl_connection |= LCCSCF_ALLOW_SELFSIGNED | LCCSCF_SKIP_SERVER_CERT_HOSTNAME_CHECK;
  }
  ci.pwsi = &im.wsi;
  if (!lws_client_connect_via_info(&ci) && !im.closed) im.close("connect failed");
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(options.connect_timeout));
  im.service_until(deadline, [&] { return im.established || im.closed; });
  if (!im.established) {
    const std::string why = im.closed ? im.close_reason
                                      : "no WebSocket handshake within " +
                                            std::to_string(options.connect_timeout) + " s";
    lws_context_destroy(im.context);
    im.context = nullptr;
    throw std::runtime_error("cannot connect to " + im.url + ": " + why);
  }
}

ApiClient::~ApiClient() {
  if (impl_->context) {
    lws_sul_cancel(&impl_->tick.sul);
    lws_context_destroy(impl_->context);
  }
}

bool ApiClient::send(const std::string& text) {
  Impl& im = *impl_;
  if (im.closed || !im.wsi) return false;
  std::vector<unsigned char> m(LWS_PRE + text.size());
  std::memcpy(m.data() + LWS_PRE, text.data(), text.size());
  im.outbox.push_back(std::move(m));
  lws_callback_on_writable(im.wsi);
  return true;
}

LinkStatus ApiClient::receive(double timeout, std::string* out) {
  Impl& im = *impl_;
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(std::max(0.0, timeout)));
  // Always service once, so queued writes go out even with a zero timeout.
  if (im.inbox.empty() && !im.closed) lws_service(im.context, 0);
  im.service_until(deadline, [&] { return !im.inbox.empty() || im.closed; });
  if (!im.inbox.empty()) {
    *out = std::move(im.inbox.front());
    im.inbox.pop_front();
    return LinkStatus::Message;
  }
  return im.closed ? LinkStatus::Closed : LinkStatus::Timeout;
}

std::string ApiClient::close_reason() const { return impl_->close_reason; }

}  // namespace safenav::server
