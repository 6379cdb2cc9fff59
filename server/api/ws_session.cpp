// The WebSocket protocol "safenav.v1": hello on connect, commands in, acks / errors /
// notices / state frames out. Runs on the lws thread.

#include <linux/sockios.h>
#include <spdlog/spdlog.h>
#include <sys/ioctl.h>

#include <algorithm>
#include <cstring>
#include <optional>

#include "server/api/access_gate.hpp"
#include "server/api/request_headers.hpp"
#include "server/api/session_list.hpp"
#include "server/api/ws_internal.hpp"
#include "server/protocol/protocol.hpp"
#include "server/runtime/runtime.hpp"

namespace safenav::server {
namespace {

constexpr std::size_t kMaxOutgoingBytes = 1u << 20;
// A state frame is written only while fewer bytes than this many frames are still in the
// socket (unsent or unacknowledged): enough to keep a 20 Hz stream flowing over a 100 ms link,
// few enough that a slow reader always gets recent state (coalescing, not queueing).
constexpr std::size_t kMaxStateFramesInSocket = 2;

// Bytes written to the TCP socket that the peer has not acknowledged yet; 0 if unknown.
std::size_t socket_backlog_bytes(lws* wsi) {
  int queued = 0;
  const int fd = lws_get_socket_fd(wsi);
  if (fd < 0 || ioctl(fd, SIOCOUTQ, &queued) != 0 || queued < 0) return 0;
  return static_cast<std::size_t>(queued);
}

void handle_message(WsServer::Impl& im, WsSession* s, const std::string& text) {
  ParseResult parsed = parse_command(text);
  if (auto* err = std::get_if<CommandError>(&parsed)) {
    im.send(s, error_message(*err).dump());
    return;
  }
  const Command& cmd = std::get<Command>(parsed);
  Reply reply;
  if (im.access != nullptr) {
    reply = im.access->handle(cmd, &s->info);
  } else if (!is_session_op(cmd.op)) {
    reply = im.runtime.execute(cmd, s->info);
  } else {
    reply.code = protocol::ErrorCode::Unavailable;
    reply.message = "access control is not configured";
  }
  if (reply.ok && cmd.op == Op::Auth && im.access != nullptr && im.access->may_watch(s->info)) {
    // Now allowed to watch: what the hello left out.
    reply.result["params_schema"] = im.runtime.hello(s->info)["params_schema"];
    reply.result["map"] = im.runtime.map_message();
    reply.result["zones"] = im.runtime.zones_message();
  }
  if (reply.ok && cmd.op == Op::Subscribe) {
    s->rate_hz = cmd.rate_hz;
    reply.result = {{"rate_hz", cmd.rate_hz}};
  }
  im.send(s, reply_message(cmd, reply).dump());
  if (reply.ok && cmd.op == Op::Auth) im.send_event_history(s);
  im.service_access();
}

// Writes a keep-alive ping. Every RFC 6455 client (browsers included) answers with a pong
// by itself; a client that has vanished, hangs or stopped reading does not, and its control
// lease expires (LWS_CALLBACK_RECEIVE_PONG is the only renewal besides commands).
int write_ping(WsSession* s, SteadyClock::time_point now) {
  static constexpr char kPayload[] = "safenav";
  constexpr std::size_t kLen = sizeof kPayload - 1;
  unsigned char buf[LWS_PRE + kLen];
  std::memcpy(buf + LWS_PRE, kPayload, kLen);
  if (lws_write(s->wsi, buf + LWS_PRE, kLen, LWS_WRITE_PING) < static_cast<int>(kLen)) {
    spdlog::warn("session {} ({}): ping failed, closing", s->info.id, s->info.peer);
    return -1;
  }
  s->ping_wanted = false;
  s->last_ping_sent = now;
  return 0;
}

// Sends one message: a due ping first, then the oldest queued reply or notice, else the newest
// state frame.
int write_one(WsServer::Impl& im, WsSession* s) {
  const auto now = SteadyClock::now();
  if (s->ping_wanted) {
    if (write_ping(s, now) != 0) return -1;
    if (!s->outbox.empty() || s->state_wanted) lws_callback_on_writable(s->wsi);
    return 0;
  }
  const std::string* message = nullptr;
  bool from_outbox = false;
  bool with_scan = false;
  if (!s->outbox.empty()) {
    message = &s->outbox.front();
    from_outbox = true;
  } else if (s->state_wanted && im.frame_seq != s->last_state_seq && !im.state_no_scan.empty()) {
    with_scan =
        im.frame_scan_seq != s->last_scan_seq &&
        now - s->last_scan_sent >= std::chrono::duration<double>(1.0 / im.config.scan_rate_hz);
    message = with_scan ? &im.state_with_scan : &im.state_no_scan;
    if (socket_backlog_bytes(s->wsi) > kMaxStateFramesInSocket * message->size()) {
      // The client is not keeping up: leave the frame out rather than let the kernel queue
      // grow (its send buffer autotunes to megabytes). The next wake offers the newest frame.
      ++s->state_frames_skipped;
      return 0;
    }
  } else {
    return 0;
  }
  if (message->size() > kMaxOutgoingBytes) {
    spdlog::error("session {}: dropping a {} byte message (limit {})", s->info.id, message->size(),
                  kMaxOutgoingBytes);
  } else {
    s->tx.resize(LWS_PRE + message->size());
    std::memcpy(s->tx.data() + LWS_PRE, message->data(), message->size());
    const int n = lws_write(s->wsi, s->tx.data() + LWS_PRE, message->size(), LWS_WRITE_TEXT);
    if (n < static_cast<int>(message->size())) {
      spdlog::warn("session {} ({}): write failed, closing", s->info.id, s->info.peer);
      return -1;
    }
  }
  if (from_outbox) {
    s->outbox_bytes -= s->outbox.front().size();
    s->outbox.pop_front();
  } else {
    s->state_wanted = false;
    s->last_state_seq = im.frame_seq;
    s->last_state_sent = now;
    if (with_scan) {
      s->last_scan_seq = im.frame_scan_seq;
      s->last_scan_sent = now;
    }
  }
  if (!s->outbox.empty() || s->state_wanted) lws_callback_on_writable(s->wsi);
  return 0;
}

}  // namespace

int ws_callback(lws* wsi, lws_callback_reasons reason, void* user, void* in, std::size_t len) {
  auto* pss = static_cast<WsPss*>(user);
  WsServer::Impl* im = impl_of(wsi);
  switch (reason) {
    case LWS_CALLBACK_EVENT_WAIT_CANCELLED:
      im->on_wake();
      return 0;

    case LWS_CALLBACK_FILTER_PROTOCOL_CONNECTION: {
      char uri[128] = {};
      lws_hdr_copy(wsi, uri, sizeof uri, WSI_TOKEN_GET_URI);
      if (std::strcmp(uri, protocol::kWsPath) != 0) {
        spdlog::warn("refused WebSocket from {}: path '{}' is not {}", peer_of(wsi), uri,
                     protocol::kWsPath);
        return 1;
      }
      if (im->access != nullptr) {
        // An Origin (or Host) that cannot be read is refused, never taken as absent.
        const auto admission = im->access->admit_headers(
            read_header(wsi, WSI_TOKEN_ORIGIN), read_header(wsi, WSI_TOKEN_HOST), "WebSocket");
        if (!admission.allowed) {
          spdlog::warn("refused WebSocket from {}: {}", peer_of(wsi), admission.message);
          return 1;
        }
        if (im->access->auth_required()) {
          const std::string peer = peer_of(wsi);
          const auto strangers =
              std::count_if(im->sessions.begin(), im->sessions.end(), [&](const WsSession* other) {
                return other->info.peer == peer && !im->access->authenticated(other->info);
              });
          if (static_cast<std::size_t>(strangers) >= kMaxUnauthenticatedPerPeer) {
            spdlog::warn("refused WebSocket from {}: {} unauthenticated sessions already open",
                         peer, strangers);
            return 1;
          }
        }
      }
      return 0;
    }

    case LWS_CALLBACK_ESTABLISHED: {
      auto* s = new WsSession;
      s->wsi = wsi;
      s->info.id = "s" + std::to_string(im->next_session++);
      s->info.peer = peer_of(wsi);
      s->info.transport = "ws";
      s->rate_hz = protocol::kDefaultRateHz;
      pss->session = s;
      im->sessions.push_back(s);
      if (im->access != nullptr) im->access->open(&s->info);
      spdlog::info("session {} connected from {} ({})", s->info.id, s->info.peer, s->info.role);
      nlohmann::json hello = im->runtime.hello(s->info);
      hello["auth_required"] = im->access != nullptr && im->access->auth_required();
      if (im->access != nullptr) hello["control"] = im->access->control_json();
      if (im->access != nullptr && !im->access->may_watch(s->info)) {
        // Watching needs a role: a stranger learns nothing about the site before auth (not
        // even who operates it; the auth ack carries "control").
        hello.erase("params_schema");
        hello.erase("map");
        hello.erase("zones");
        hello.erase("control");
      }
      im->send(s, hello.dump());
      im->send_event_history(s);
      return 0;
    }

    case LWS_CALLBACK_RECEIVE: {
      WsSession* s = pss->session;
      if (s == nullptr) return -1;
      if (lws_frame_is_binary(wsi)) {
        // Read the whole binary message, then refuse it once.
        s->rx_too_large = true;
      } else if (!s->rx_too_large) {
        if (s->rx.size() + len > protocol::kMaxClientMessageBytes) {
          s->rx_too_large = true;
          s->rx.clear();
        } else {
          s->rx.append(static_cast<const char*>(in), len);
        }
      }
      if (!lws_is_final_fragment(wsi) || lws_remaining_packet_payload(wsi) != 0) return 0;
      if (!s->rx_too_large && im->access != nullptr) {
        if (auto refusal = im->access->check_size(s->rx.size())) {
          s->rx.clear();
          CommandError err;
          err.code = refusal->code;
          err.message = refusal->message;
          im->send(s, error_message(err).dump());
          return 0;
        }
      }
      if (s->rx_too_large) {
        CommandError err;
        err.code = lws_frame_is_binary(wsi) ? protocol::ErrorCode::MalformedJson
                                            : protocol::ErrorCode::TooLarge;
        err.message = lws_frame_is_binary(wsi)
                          ? "binary messages are not accepted: send JSON text"
                          : "message is too large: limit is " +
                                std::to_string(protocol::kMaxClientMessageBytes) + " bytes";
        im->send(s, error_message(err).dump());
      } else {
        handle_message(*im, s, s->rx);
      }
      s->rx.clear();
      s->rx_too_large = false;
      if (s->info.close_requested) {
        // The access gate gave up on it (refused over and over): hang up.
        static constexpr char kWhy[] = "too many refused messages";
        lws_close_reason(wsi, LWS_CLOSE_STATUS_POLICY_VIOLATION,
                         reinterpret_cast<unsigned char*>(const_cast<char*>(kWhy)),
                         sizeof kWhy - 1);
        return -1;
      }
      return 0;
    }

    case LWS_CALLBACK_SERVER_WRITEABLE:
      if (pss->session == nullptr) return -1;
      return write_one(*im, pss->session);

    case LWS_CALLBACK_RECEIVE_PONG:
      if (pss->session == nullptr) return 0;
      pss->session->last_pong = SteadyClock::now();
      if (im->access != nullptr) im->access->alive(pss->session->info);
      return 0;

    case LWS_CALLBACK_CLOSED:
      return close_session(im->sessions, pss->session, [&](WsSession& s) {
        if (im->access != nullptr) im->access->close(s.info);
        spdlog::info("session {} ({}) disconnected", s.info.id, s.info.peer);
      });

    default:
      return 0;
  }
}

}  // namespace safenav::server
