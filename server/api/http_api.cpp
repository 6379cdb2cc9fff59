// The HTTP API under /api/v1 (docs/api.md): JSON in and out, commands mapped onto the same
// parser and Runtime::execute as the WebSocket ops. Also the vhost's default protocol, so it
// refuses WebSocket upgrades that name no subprotocol. Runs on the lws thread.

#include <spdlog/spdlog.h>

#include <cstring>
#include <optional>
#include <string>
#include <string_view>

#include "server/api/access_gate.hpp"
#include "server/api/request_headers.hpp"
#include "server/api/static_files.hpp"
#include "server/api/ws_internal.hpp"
#include "server/protocol/protocol.hpp"
#include "server/runtime/runtime.hpp"

namespace safenav::server {
namespace {

using nlohmann::json;
using protocol::ErrorCode;

struct Response {
  unsigned status{HTTP_STATUS_OK};
  std::string content_type{"application/json"};
  std::string body;
};

unsigned http_status_of(ErrorCode code) {
  switch (code) {
    case ErrorCode::MalformedJson:
    case ErrorCode::UnknownOp:
    case ErrorCode::InvalidField:
    case ErrorCode::InvalidParam:
      return HTTP_STATUS_BAD_REQUEST;
    case ErrorCode::NotAllowed:
      return HTTP_STATUS_FORBIDDEN;
    case ErrorCode::Busy:
      return HTTP_STATUS_CONFLICT;
    case ErrorCode::Unavailable:
      return HTTP_STATUS_SERVICE_UNAVAILABLE;
    case ErrorCode::RateLimited:
      return 429;
    case ErrorCode::TooLarge:
      return HTTP_STATUS_REQ_ENTITY_TOO_LARGE;
  }
  return HTTP_STATUS_BAD_REQUEST;
}

Response json_error(unsigned status, std::string_view code, const std::string& message) {
  return {status, "application/json",
          json{{"error", {{"code", code}, {"message", message}}}}.dump()};
}

Response from_reply(const Reply& reply) {
  if (reply.ok) return {HTTP_STATUS_OK, "application/json", reply.result.dump()};
  return json_error(http_status_of(reply.code), protocol::to_string(reply.code), reply.message);
}

// Maps a POST route and its body onto an API v1 command message.
bool command_for(std::string_view route, const json& body, json* message) {
  if (route == "/goal") {
    *message = {{"op", "goal"}, {"pose", body}};
  } else if (route == "/mission") {
    *message = body;
    (*message)["op"] = "mission";
  } else if (route == "/pose_estimate") {
    *message = body.is_object() ? body : json::object();
    (*message)["op"] = "set_pose_estimate";
  } else if (route == "/global_localization") {
    *message = body.is_null() ? json::object() : body;
    (*message)["op"] = "global_localization";
  } else if (route == "/params") {
    *message = {{"op", "set_params"}, {"values", body}};
  } else if (route == "/teleop") {
    *message = body.is_object() ? body : json::object();
    (*message)["op"] = "teleop";
  } else if (route == "/cancel" || route == "/pause" || route == "/resume" || route == "/release" ||
             route == "/estop" || route == "/initial_pose") {
    if (route == "/initial_pose") {
      *message = {{"op", "set_initial_pose"}, {"pose", body}};
    } else {
      *message = body.is_null() ? json::object() : body;
      (*message)["op"] = std::string(route.substr(1));
    }
  } else {
    return false;
  }
  return true;
}

Response handle(WsServer::Impl& im, const HttpTransaction& tx) {
  std::string_view route = tx.path;
  if (route.starts_with(protocol::kApiPrefix))
    route.remove_prefix(std::strlen(protocol::kApiPrefix));
  if (const auto q = route.find('?'); q != std::string_view::npos) route = route.substr(0, q);
  Runtime& rt = im.runtime;
  SessionInfo who{"http", tx.peer, "operator", "http"};
  if (!tx.refusal.empty()) {
    return json_error(tx.refusal_status,
                      tx.refusal_status == HTTP_STATUS_FORBIDDEN ? "not_allowed" : "invalid_field",
                      tx.refusal);
  }
  // Reading needs a watching role; a POST is checked as a command by handle_http (so the
  // emergency stop needs no token, as over the WebSocket: anyone may stop).
  if (im.access != nullptr && !tx.post) {
    if (auto refusal = im.access->check_http_watch(who, tx.bearer)) {
      return from_reply(*refusal);
    }
  }

  if (!tx.post) {
    if (route == "/health") return {HTTP_STATUS_OK, "application/json", rt.health().dump()};
    if (route == "/params")
      return {HTTP_STATUS_OK, "application/json", rt.params_message()["values"].dump()};
    if (route == "/map") return {HTTP_STATUS_OK, "application/json", rt.map_message().dump()};
    if (route == "/map.png") {
      auto png = rt.map_png();
      if (!png || png->empty())
        return json_error(HTTP_STATUS_SERVICE_UNAVAILABLE, "unavailable", "no map loaded");
      return {HTTP_STATUS_OK, "image/png", std::string(png->begin(), png->end())};
    }
    if (route == "/zones") return {HTTP_STATUS_OK, "application/json", rt.zones_message().dump()};
    if (route.starts_with("/zones/") && route.ends_with(".png")) {
      const std::string_view digits = route.substr(7, route.size() - 11);
      std::size_t index = 0;
      bool ok = !digits.empty() && digits.size() <= 2;
      for (const char c : digits) {
        ok = ok && c >= '0' && c <= '9';
        index = index * 10 + static_cast<std::size_t>(c - '0');
      }
      auto png = ok ? rt.zone_png(index) : nullptr;
      if (!png) return json_error(HTTP_STATUS_NOT_FOUND, "unavailable", "no such zone mask");
      return {HTTP_STATUS_OK, "image/png", std::string(png->begin(), png->end())};
    }
    if (route == "/clearance") {
      json meta = rt.clearance_message();
      if (meta.is_null()) {
        return json_error(HTTP_STATUS_SERVICE_UNAVAILABLE, "unavailable",
                          "no roadmap yet: the clearance overlay comes with the first one");
      }
      return {HTTP_STATUS_OK, "application/json", meta.dump()};
    }
    if (route == "/clearance.png") {
      auto png = rt.clearance_png();
      if (!png || png->empty())
        return json_error(HTTP_STATUS_SERVICE_UNAVAILABLE, "unavailable",
                          "no roadmap yet: the clearance overlay comes with the first one");
      return {HTTP_STATUS_OK, "image/png", std::string(png->begin(), png->end())};
    }
    if (route == "/plots") {
      return {HTTP_STATUS_OK, "application/json", im.plot_history.to_json()};
    }
    if (route == "/state") {
      auto frame = std::make_unique<TelemetryFrame>();
      std::uint64_t seen = 0;
      if (!rt.read_telemetry(&seen, frame.get())) {
        return json_error(HTTP_STATUS_SERVICE_UNAVAILABLE, "unavailable",
                          "no state yet: the control loop has not run");
      }
      nlohmann::json state = state_message(*frame, true);
      state["devices"] = rt.devices();
      return {HTTP_STATUS_OK, "application/json", state.dump()};
    }
    json probe;
    if (command_for(route, json::object(), &probe)) {
      return json_error(HTTP_STATUS_METHOD_NOT_ALLOWED, "not_allowed",
                        "use POST for " + std::string(route));
    }
    return json_error(HTTP_STATUS_NOT_FOUND, "not_found", "no such endpoint: " + tx.path);
  }

  if (tx.body_too_large) {
    return json_error(HTTP_STATUS_REQ_ENTITY_TOO_LARGE, "too_large",
                      "body is too large: limit is " +
                          std::to_string(protocol::kMaxClientMessageBytes) + " bytes");
  }
  // A page on another site can POST text/plain or a form without asking (no CORS preflight),
  // but not application/json: requiring it keeps such pages from driving the robot.
  if (!tx.content_type.starts_with("application/json")) {
    return json_error(415, "invalid_field",
                      "POST needs Content-Type: application/json (got '" + tx.content_type + "')");
  }
  json body = nullptr;
  if (!tx.body.empty()) {
    std::string why;
    body = parse_json_strict(tx.body, &why);
    if (body.is_discarded()) return json_error(HTTP_STATUS_BAD_REQUEST, "malformed_json", why);
  }
  json message;
  if (!command_for(route, body, &message)) {
    return json_error(HTTP_STATUS_NOT_FOUND, "not_found", "no such endpoint: POST " + tx.path);
  }
  ParseResult parsed = parse_command_json(message);
  if (auto* err = std::get_if<CommandError>(&parsed)) {
    return json_error(http_status_of(err->code), protocol::to_string(err->code), err->message);
  }
  const Command& cmd = std::get<Command>(parsed);
  if (im.access != nullptr) return from_reply(im.access->handle_http(cmd, who, tx.bearer));
  return from_reply(rt.execute(cmd, who));
}

// Content-Type and the bearer token (headers lws keeps only until the body arrives).
void read_request_headers(lws* wsi, HttpTransaction* tx) {
  char buf[512] = {};
  if (lws_hdr_copy(wsi, buf, sizeof buf, WSI_TOKEN_HTTP_CONTENT_TYPE) > 0) tx->content_type = buf;
  std::memset(buf, 0, sizeof buf);
  if (lws_hdr_copy(wsi, buf, sizeof buf, WSI_TOKEN_HTTP_AUTHORIZATION) > 0) {
    std::string_view value(buf);
    constexpr std::string_view kBearer = "Bearer ";
    if (value.starts_with(kBearer)) {
      value.remove_prefix(kBearer.size());
      tx->bearer = std::string(value);
    }
  }
}

// Content-Length sent twice (even with the same value), or not a plain decimal number: the
// framing is ambiguous, like Content-Length with Transfer-Encoding, which lws refuses itself.
std::optional<std::string> framing_error(lws* wsi) {
  char value[32] = {};
  if (lws_hdr_copy_fragment(wsi, value, sizeof value, WSI_TOKEN_HTTP_CONTENT_LENGTH, 1) >= 0) {
    return "Content-Length is given more than once";
  }
  const int total = lws_hdr_total_length(wsi, WSI_TOKEN_HTTP_CONTENT_LENGTH);
  if (total <= 0) return std::nullopt;
  if (total >= static_cast<int>(sizeof value) ||
      lws_hdr_copy(wsi, value, sizeof value, WSI_TOKEN_HTTP_CONTENT_LENGTH) != total) {
    return "Content-Length is too long";
  }
  for (int i = 0; i < total; ++i) {
    if (value[i] < '0' || value[i] > '9') return "Content-Length is not a decimal number";
  }
  return std::nullopt;
}

// Host and Origin (DNS rebinding, foreign pages): the same check as the WebSocket handshake,
// on every HTTP API request, whatever the Content-Type.
void check_request_headers(WsServer::Impl& im, lws* wsi, HttpTransaction* tx) {
  if (im.access == nullptr) return;
  const auto a = im.access->admit_headers(read_header(wsi, WSI_TOKEN_ORIGIN),
                                          read_header(wsi, WSI_TOKEN_HOST), "HTTP request");
  if (!a.allowed) {
    spdlog::warn("refused HTTP request from {}: {}", tx->peer, a.message);
    tx->refusal = a.message;
    tx->refusal_status = HTTP_STATUS_FORBIDDEN;
  }
}

int begin_response(lws* wsi, HttpTransaction* tx, const Response& r) {
  // lws may also report the completion of an empty body: answer each request once.
  if (tx->responded) return 0;
  tx->responded = true;
  unsigned char headers[LWS_PRE + 1024];
  unsigned char* start = headers + LWS_PRE;
  unsigned char* p = start;
  unsigned char* end = headers + sizeof headers - 1;
  if (lws_add_http_common_headers(wsi, r.status, r.content_type.c_str(), r.body.size(), &p, end))
    return 1;
  static constexpr char kNoStore[] = "no-store";
  if (lws_add_http_header_by_token(wsi, WSI_TOKEN_HTTP_CACHE_CONTROL,
                                   reinterpret_cast<const unsigned char*>(kNoStore),
                                   sizeof kNoStore - 1, &p, end)) {
    return 1;
  }
  if (lws_finalize_write_http_header(wsi, start, &p, end)) return 1;
  tx->response.assign(LWS_PRE, '\0');
  tx->response += r.body;
  lws_callback_on_writable(wsi);
  return 0;
}

}  // namespace

int http_callback(lws* wsi, lws_callback_reasons reason, void* user, void* in, std::size_t len) {
  auto* pss = static_cast<HttpPss*>(user);
  switch (reason) {
    case LWS_CALLBACK_EVENT_WAIT_CANCELLED:
      return 0;
    case LWS_CALLBACK_ESTABLISHED:
      spdlog::warn("refused WebSocket from {}: no subprotocol (expected \"{}\")", peer_of(wsi),
                   protocol::kWsSubprotocol);
      return -1;

    case LWS_CALLBACK_FILTER_HTTP_CONNECTION: {
      // Every HTTP request, before lws serves a file: the API answers its own refusals (JSON,
      // in LWS_CALLBACK_HTTP); a static file needs this server's Host, an allowed Origin if
      // any, and must be part of the UI.
      const char* text = static_cast<const char*>(in);
      const std::string_view uri = text == nullptr ? std::string_view()
                                   : len > 0       ? std::string_view(text, len)
                                                   : std::string_view(text);
      if (uri.starts_with(protocol::kApiPrefix) || uri == protocol::kWsPath) return 0;
      WsServer::Impl& im = *impl_of(wsi);
      if (im.access != nullptr) {
        const auto a = im.access->admit_headers(read_header(wsi, WSI_TOKEN_ORIGIN),
                                                read_header(wsi, WSI_TOKEN_HOST), "HTTP request");
        if (!a.allowed) {
          spdlog::warn("refused HTTP request from {}: {}", peer_of(wsi), a.message);
          lws_return_http_status(wsi, HTTP_STATUS_FORBIDDEN, nullptr);
          return 1;
        }
      }
      if (!is_ui_file(uri)) {
        lws_return_http_status(wsi, HTTP_STATUS_NOT_FOUND, nullptr);
        return 1;
      }
      return 0;
    }

    case LWS_CALLBACK_HTTP: {
      delete pss->tx;
      pss->tx = new HttpTransaction;
      HttpTransaction* tx = pss->tx;
      // lws passes the whole path for a callback mount; older versions passed the rest only.
      tx->path.assign(static_cast<const char*>(in), len);
      if (!tx->path.starts_with(protocol::kApiPrefix)) tx->path = protocol::kApiPrefix + tx->path;
      tx->post = lws_hdr_total_length(wsi, WSI_TOKEN_POST_URI) > 0;
      tx->peer = peer_of(wsi);
      read_request_headers(wsi, tx);
      check_request_headers(*impl_of(wsi), wsi, tx);
      if (auto framing = framing_error(wsi)) {
        // Where this body ends is ambiguous: answer, then close, so no byte of it is read as
        // the next request on this connection.
        tx->refusal = *framing;
        tx->refusal_status = HTTP_STATUS_BAD_REQUEST;
        tx->close_after = true;
        return begin_response(wsi, tx, handle(*impl_of(wsi), *tx));
      }
      if (tx->post) {
        char length[32] = {};
        lws_hdr_copy(wsi, length, sizeof length, WSI_TOKEN_HTTP_CONTENT_LENGTH);
        const long long n = std::atoll(length);
        if (n > static_cast<long long>(protocol::kMaxClientMessageBytes)) {
          tx->body_too_large = true;
          tx->close_after = true;
        } else if (n > 0) {
          return 0;  // the body arrives in LWS_CALLBACK_HTTP_BODY
        }
      }
      return begin_response(wsi, tx, handle(*impl_of(wsi), *tx));
    }

    case LWS_CALLBACK_HTTP_BODY: {
      HttpTransaction* tx = pss->tx;
      if (tx == nullptr) return -1;
      if (tx->body.size() + len > protocol::kMaxClientMessageBytes) {
        tx->body_too_large = true;
        tx->body.clear();
      } else if (!tx->body_too_large) {
        tx->body.append(static_cast<const char*>(in), len);
      }
      return 0;
    }

    case LWS_CALLBACK_HTTP_BODY_COMPLETION:
      if (pss->tx == nullptr) return -1;
      return begin_response(wsi, pss->tx, handle(*impl_of(wsi), *pss->tx));

    case LWS_CALLBACK_HTTP_WRITEABLE: {
      HttpTransaction* tx = pss->tx;
      if (tx == nullptr || tx->response.size() < LWS_PRE) return -1;
      const std::size_t n = tx->response.size() - LWS_PRE;
      auto* data = reinterpret_cast<unsigned char*>(tx->response.data()) + LWS_PRE;
      if (lws_write(wsi, data, n, LWS_WRITE_HTTP_FINAL) < static_cast<int>(n)) return -1;
      const bool close = tx->close_after;
      delete tx;
      pss->tx = nullptr;
      if (close || lws_http_transaction_completed(wsi)) return -1;
      return 0;
    }

    case LWS_CALLBACK_CLOSED_HTTP:
    case LWS_CALLBACK_HTTP_DROP_PROTOCOL:
      if (pss != nullptr) {
        delete pss->tx;
        pss->tx = nullptr;
      }
      return 0;

    default:
      return lws_callback_http_dummy(wsi, reason, user, in, len);
  }
}

}  // namespace safenav::server
