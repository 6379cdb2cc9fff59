// The Foxglove WebSocket protocol on the lws thread (see foxglove_session.hpp).
//
// Flow: on connect a FoxgloveSession is opened with the AccessGate (token from the URL query),
// then serverInfo and advertise are queued. Each new telemetry frame marks the subscribed
// frame topics of every session that is due (20 Hz, the scan at --scan-rate), and each
// SERVER_WRITEABLE sends one message: queued replies, status, events and the map first, else
// the next due topic of the newest frame. A topic is encoded once per frame (first writer
// encodes, the rest reuse it); a client whose socket is backed up skips frames instead of
// queueing them, exactly like safenav.v1.

#include "server/api/foxglove_session.hpp"

#include <linux/sockios.h>
#include <spdlog/spdlog.h>
#include <sys/ioctl.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <deque>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>

#include "maps/clearance_map.hpp"
#include "server/api/access_gate.hpp"
#include "server/api/session_list.hpp"
#include "server/api/ws_internal.hpp"
#include "server/protocol/protocol.hpp"
#include "server/recording/foxglove_encode.hpp"
#include "server/recording/foxglove_schemas.hpp"
#include "server/runtime/runtime.hpp"

namespace safenav::server {

using nlohmann::json;
using recording::Topic;

namespace {

constexpr double kFrameRateHz = 20.0;  // frame topics per client; the scan at scan_rate_hz
constexpr std::size_t kMaxStateMessagesInSocket = 2;  // frames' worth of a client's topics
constexpr std::uint8_t kOpMessageData = 0x01;
// Per-session bounds on client-made state (a client cannot grow the server's memory).
constexpr std::size_t kMaxSubscriptions = 256;
constexpr std::size_t kMaxParamNames = 256;
// Foxglove status levels.
constexpr int kStatusWarning = 1;
constexpr int kStatusError = 2;

// Channel id of a topic on the wire: its Topic value + 1 (0 is avoided for readability).
std::uint32_t channel_id(Topic t) { return static_cast<std::uint32_t>(t) + 1; }

bool is_frame_topic(Topic t) {
  return t == Topic::Scan || t == Topic::Tf || t == Topic::RobotPose || t == Topic::Goal ||
         t == Topic::Scene || t == Topic::Controller;
}

std::size_t socket_backlog_bytes(lws* wsi) {
  int queued = 0;
  const int fd = lws_get_socket_fd(wsi);
  if (fd < 0 || ioctl(fd, SIOCOUTQ, &queued) != 0 || queued < 0) return 0;
  return static_cast<std::size_t>(queued);
}

std::string message_data(std::uint32_t subscription, std::uint64_t ns, std::string_view payload) {
  std::string out;
  out.reserve(13 + payload.size());
  out.push_back(static_cast<char>(kOpMessageData));
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((subscription >> (8 * i)) & 0xFF));
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<char>((ns >> (8 * i)) & 0xFF));
  out.append(payload);
  return out;
}

std::string dump(const json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); }

}  // namespace

struct FoxgloveSession {
  lws* wsi{nullptr};
  SessionInfo info;
  struct Out {
    bool binary;
    std::string bytes;
  };
  std::deque<Out> outbox;
  std::size_t outbox_bytes{0};
  std::map<std::uint32_t, Topic> subscriptions;  ///< subscription id -> topic
  std::set<std::uint32_t> pending;  ///< subscriptions due a message of the newest frame
  std::uint64_t last_scan_seq{0};   ///< newest scan marked due
  double last_due_t{-1e9};
  double last_scan_due_t{-1e9};
  std::uint64_t frames_skipped{0};
  bool params_all{false};
  std::set<std::string> param_names;  ///< subscribeParameterUpdates
  bool closing{false};
  std::string rx;
  bool rx_too_large{false};
  std::vector<unsigned char> tx;
};

struct FoxgloveState {
  std::vector<FoxgloveSession*> sessions;
  std::uint64_t next_session{1};
  /// The newest frame's messages, encoded on first use: [topic] = (frame seq, payload).
  std::array<std::pair<std::uint64_t, std::string>, recording::kTopicCount> cache{};
  std::string map_payload;  ///< newest /map message (latched)
  std::uint64_t map_version{~0ull};
  std::string clearance_payload;  ///< newest /clearance message (latched, made on first use)
  std::uint64_t clearance_version{~0ull};
  ~FoxgloveState() {
    for (FoxgloveSession* s : sessions) delete s;
  }
};

/// Per-connection storage: the token is read during the handshake, when the URL is at hand.
struct FoxglovePss {
  FoxgloveSession* session;
  char token[protocol::kMaxTokenLength + 1];
  bool token_given;
};

std::shared_ptr<FoxgloveState> make_foxglove_state() { return std::make_shared<FoxgloveState>(); }
std::size_t foxglove_pss_size() { return sizeof(FoxglovePss); }

namespace {

void queue(WsServer::Impl& im, FoxgloveSession* s, bool binary, std::string bytes) {
  if (s->closing) return;
  // The map and its clearance grid can be larger than the reply cap; allowed on top of it once.
  const std::size_t cap = im.config.max_outbox_bytes + im.foxglove->map_payload.size() +
                          im.foxglove->clearance_payload.size() + 64;
  if (s->outbox_bytes + bytes.size() > cap) {
    spdlog::warn("foxglove session {} ({}): outbox over {} bytes, closing the slow client",
                 s->info.id, s->info.peer, cap);
    s->closing = true;
    lws_set_timeout(s->wsi, PENDING_TIMEOUT_CLOSE_SEND, LWS_TO_KILL_ASYNC);
    return;
  }
  s->outbox_bytes += bytes.size();
  s->outbox.push_back({binary, std::move(bytes)});
  lws_callback_on_writable(s->wsi);
}

void status(WsServer::Impl& im, FoxgloveSession* s, int level, const std::string& message) {
  queue(im, s, false, dump({{"op", "status"}, {"level", level}, {"message", message}}));
}

bool may_watch(const WsServer::Impl& im, const FoxgloveSession* s) {
  return im.access == nullptr || im.access->may_watch(s->info);
}

Reply run(WsServer::Impl& im, FoxgloveSession* s, const Command& cmd) {
  if (im.access != nullptr) return im.access->handle(cmd, &s->info);
  return im.runtime.execute(cmd, s->info);
}

void refresh_map(WsServer::Impl& im) {
  FoxgloveState& fs = *im.foxglove;
  const auto v = im.runtime.map_version();
  if (v == fs.map_version && !fs.map_payload.empty()) return;
  const auto map = im.runtime.map();
  if (!map) return;
  fs.map_payload = dump(recording::grid_message(*map, recording::unix_now_ns()));
  fs.map_version = v;
}

// The clearance field is computed (a distance transform of the map, milliseconds) only when a
// client has asked for /clearance, once per map version.
void refresh_clearance(WsServer::Impl& im) {
  FoxgloveState& fs = *im.foxglove;
  const auto v = im.runtime.map_version();
  if (v == fs.clearance_version && !fs.clearance_payload.empty()) return;
  const auto map = im.runtime.map();
  if (!map) return;
  fs.clearance_payload =
      dump(recording::clearance_grid_message(maps::ClearanceMap(*map), recording::unix_now_ns()));
  fs.clearance_version = v;
}

/// The latched payload of a latched topic (/map, /clearance), brought up to date.
const std::string& latched_payload(WsServer::Impl& im, Topic t) {
  if (t == Topic::Clearance) {
    refresh_clearance(im);
    return im.foxglove->clearance_payload;
  }
  refresh_map(im);
  return im.foxglove->map_payload;
}

bool is_latched(Topic t) { return t == Topic::Map || t == Topic::Clearance; }

void send_map(WsServer::Impl& im, FoxgloveSession* s) {
  for (const auto& [sub, topic] : s->subscriptions) {
    if (is_latched(topic)) {
      queue(im, s, true, message_data(sub, recording::unix_now_ns(), latched_payload(im, topic)));
    }
  }
}

json parameter_list(const json& values, const std::set<std::string>* only) {
  json out = json::array();
  for (const auto& [name, v] : values.items()) {
    if (only != nullptr && !only->empty() && only->count(name) == 0) continue;
    out.push_back({{"name", name}, {"value", v}, {"type", "float64"}});
  }
  return out;
}

void parameter_values(WsServer::Impl& im, FoxgloveSession* s, const std::set<std::string>& names,
                      const json& id) {
  const json values = im.runtime.params_message()["values"];
  json m = {{"op", "parameterValues"}, {"parameters", parameter_list(values, &names)}};
  if (!id.is_null()) m["id"] = id;
  queue(im, s, false, dump(m));
}

void on_subscribe(WsServer::Impl& im, FoxgloveSession* s, const json& msg) {
  const json& subs = msg.value("subscriptions", json::array());
  if (!subs.is_array())
    return status(im, s, kStatusError, "subscribe: subscriptions must be an array");
  bool map_wanted = false;
  for (const auto& sub : subs) {
    if (!sub.is_object() || !sub.contains("id") || !sub.contains("channelId") ||
        !sub["id"].is_number_unsigned() || !sub["channelId"].is_number_unsigned()) {
      status(im, s, kStatusError, "subscribe: each subscription needs unsigned id and channelId");
      continue;
    }
    const auto id = sub["id"].get<std::uint32_t>();
    const auto ch = sub["channelId"].get<std::uint32_t>();
    const auto all = recording::topics();
    if (ch == 0 || ch > all.size() || !all[ch - 1].live) {
      status(im, s, kStatusWarning, "subscribe: unknown channel " + std::to_string(ch));
      continue;
    }
    if (s->subscriptions.size() >= kMaxSubscriptions) {
      status(im, s, kStatusError,
             "subscribe: at most " + std::to_string(kMaxSubscriptions) + " subscriptions");
      break;
    }
    if (s->subscriptions.count(id) != 0) {
      status(im, s, kStatusWarning,
             "subscribe: subscription id " + std::to_string(id) + " is in use");
      continue;
    }
    const Topic t = all[ch - 1].topic;
    s->subscriptions[id] = t;
    map_wanted = map_wanted || is_latched(t);
  }
  if (map_wanted) {
    // Latched: the map and the clearance field are sent at once (and again when the map
    // changes), not with every frame.
    for (const auto& sub : subs) {
      if (!sub.is_object() || !sub.contains("id") || !sub["id"].is_number_unsigned()) continue;
      const auto it = s->subscriptions.find(sub["id"].get<std::uint32_t>());
      if (it != s->subscriptions.end() && is_latched(it->second)) {
        queue(im, s, true,
              message_data(it->first, recording::unix_now_ns(), latched_payload(im, it->second)));
      }
    }
  }
}

void on_set_parameters(WsServer::Impl& im, FoxgloveSession* s, const json& msg) {
  const json id = msg.contains("id") ? msg["id"] : json(nullptr);
  const json& params = msg.value("parameters", json::array());
  Command cmd;
  cmd.op = Op::SetParams;
  cmd.values = json::object();
  std::set<std::string> names;
  if (params.is_array()) {
    for (const auto& p : params) {
      if (!p.is_object() || !p.contains("name") || !p["name"].is_string()) continue;
      const std::string name = p["name"].get<std::string>();
      names.insert(name);
      // A parameter without a value means "unset" in the protocol; safenav has no unset.
      cmd.values[name] = p.contains("value") ? p["value"] : json(nullptr);
    }
  }
  const Reply reply = run(im, s, cmd);
  if (!reply.ok) status(im, s, kStatusError, "setParameters refused: " + reply.message);
  // The protocol answers a request with an id with the values now in force (changed or not).
  if (!id.is_null()) parameter_values(im, s, names, id);
}

void handle_text(WsServer::Impl& im, FoxgloveSession* s, const std::string& text) {
  const json msg = json::parse(text, nullptr, false);
  if (msg.is_discarded() || !msg.is_object() || !msg.contains("op") || !msg["op"].is_string()) {
    return status(im, s, kStatusError, "malformed message: expected a JSON object with \"op\"");
  }
  const std::string op = msg["op"].get<std::string>();
  if (op == "subscribe") {
    on_subscribe(im, s, msg);
  } else if (op == "unsubscribe") {
    const json& ids = msg.value("subscriptionIds", json::array());
    if (!ids.is_array()) return;
    for (const auto& id : ids) {
      if (id.is_number_unsigned()) s->subscriptions.erase(id.get<std::uint32_t>());
    }
  } else if (op == "getParameters") {
    Command cmd;
    cmd.op = Op::GetParams;
    const Reply reply = run(im, s, cmd);  // role check, rate limit and audit as get_params
    if (!reply.ok) return status(im, s, kStatusError, "getParameters refused: " + reply.message);
    std::set<std::string> names;
    for (const auto& n : msg.value("parameterNames", json::array())) {
      if (n.is_string()) names.insert(n.get<std::string>());
    }
    parameter_values(im, s, names, msg.contains("id") ? msg["id"] : json(nullptr));
  } else if (op == "setParameters") {
    on_set_parameters(im, s, msg);
  } else if (op == "subscribeParameterUpdates" || op == "unsubscribeParameterUpdates") {
    const bool add = op == "subscribeParameterUpdates";
    for (const auto& n : msg.value("parameterNames", json::array())) {
      if (!n.is_string()) continue;
      if (!add) {
        s->param_names.erase(n.get<std::string>());
      } else if (s->param_names.size() < kMaxParamNames) {
        s->param_names.insert(n.get<std::string>());
      }
    }
    if (add && msg.value("parameterNames", json::array()).empty()) s->params_all = true;
    if (!add && msg.value("parameterNames", json::array()).empty()) s->params_all = false;
  } else if (op == "advertise" || op == "unadvertise") {
    status(im, s, kStatusError,
           "client publishing is not supported: safenav is driven through its own API "
           "(docs/api.md); the emergency stop is never a Foxglove topic");
  } else {
    status(im, s, kStatusWarning, "unsupported op '" + op.substr(0, 40) + "'");
  }
}

void open_session(WsServer::Impl& im, lws* wsi, FoxglovePss* pss) {
  auto* s = new FoxgloveSession;
  s->wsi = wsi;
  s->info.id = "f" + std::to_string(im.foxglove->next_session++);
  s->info.peer = peer_of(wsi);
  s->info.transport = "foxglove";
  pss->session = s;
  im.foxglove->sessions.push_back(s);
  if (im.access != nullptr) {
    im.access->open(&s->info);
    if (pss->token_given) {
      Command auth;
      auth.op = Op::Auth;
      auth.token = pss->token;
      const Reply r = im.access->handle(auth, &s->info);
      if (!r.ok)
        spdlog::warn("foxglove session {} ({}): token refused: {}", s->info.id, s->info.peer,
                     r.message);
    }
    std::memset(pss->token, 0, sizeof pss->token);
  }
  spdlog::info("foxglove session {} connected from {} ({})", s->info.id, s->info.peer,
               s->info.role);
  if (!may_watch(im, s)) {
    status(im, s, kStatusError,
           pss->token_given
               ? "token refused: connect with ?token=<a valid token> in the URL"
               : "this server requires a token: connect with ?token=<token> in the URL");
    s->closing = true;  // after the status is written
    return;
  }
  queue(im, s, false,
        dump({{"op", "serverInfo"},
              {"name", std::string(protocol::kServerName)},
              {"capabilities", {"parameters", "parametersSubscribe"}},
              {"supportedEncodings", {"json"}},
              {"metadata", {{"role", s->info.role}, {"session", s->info.id}}},
              {"sessionId", s->info.id}}));
  json channels = json::array();
  for (const auto& t : recording::topics()) {
    if (!t.live) continue;
    channels.push_back({{"id", channel_id(t.topic)},
                        {"topic", t.name},
                        {"encoding", "json"},
                        {"schemaName", t.schema_name},
                        {"schema", recording::schema_of(t.topic)},
                        {"schemaEncoding", "jsonschema"}});
  }
  queue(im, s, false, dump({{"op", "advertise"}, {"channels", channels}}));
}

const std::string& frame_payload(WsServer::Impl& im, Topic t) {
  auto& [seq, payload] = im.foxglove->cache[static_cast<std::size_t>(t)];
  if (seq != im.frame->seq || payload.empty()) {
    const TelemetryFrame& f = *im.frame;
    const std::uint64_t ns = recording::frame_time_ns(im.epoch_ns, f.t);
    json m;
    switch (t) {
      case Topic::Scan:
        m = recording::scan_message(f, ns);
        break;
      case Topic::Tf:
        m = recording::tf_message(f, ns);
        break;
      case Topic::RobotPose:
        m = recording::robot_pose_message(f, ns);
        break;
      case Topic::Goal:
        m = recording::goal_message(f, ns);
        break;
      case Topic::Scene:
        m = recording::scene_message(f, ns);
        break;
      default:
        m = recording::controller_message(f, ns);
        break;
    }
    payload = dump(m);
    seq = f.seq;
  }
  return payload;
}

int write_bytes(FoxgloveSession* s, std::string_view bytes, bool binary) {
  s->tx.resize(LWS_PRE + bytes.size());
  std::memcpy(s->tx.data() + LWS_PRE, bytes.data(), bytes.size());
  const int n = lws_write(s->wsi, s->tx.data() + LWS_PRE, bytes.size(),
                          binary ? LWS_WRITE_BINARY : LWS_WRITE_TEXT);
  if (n < static_cast<int>(bytes.size())) {
    spdlog::warn("foxglove session {} ({}): write failed, closing", s->info.id, s->info.peer);
    return -1;
  }
  return 0;
}

int write_one(WsServer::Impl& im, FoxgloveSession* s) {
  if (!s->outbox.empty()) {
    FoxgloveSession::Out out = std::move(s->outbox.front());
    s->outbox.pop_front();
    s->outbox_bytes -= out.bytes.size();
    if (write_bytes(s, out.bytes, out.binary) != 0) return -1;
  } else if (s->closing) {
    return -1;  // the refusal has been written
  } else {
    while (!s->pending.empty()) {
      const std::uint32_t sub = *s->pending.begin();
      s->pending.erase(s->pending.begin());
      const auto it = s->subscriptions.find(sub);
      if (it == s->subscriptions.end()) continue;  // unsubscribed meanwhile
      const std::string& payload = frame_payload(im, it->second);
      const std::uint64_t ns = recording::frame_time_ns(im.epoch_ns, im.frame->t);
      if (write_bytes(s, message_data(sub, ns, payload), true) != 0) return -1;
      break;
    }
  }
  if (!s->outbox.empty() || !s->pending.empty() || s->closing) lws_callback_on_writable(s->wsi);
  return 0;
}

}  // namespace

void foxglove_on_wake(WsServer::Impl& im, const std::vector<std::string>& notices, bool fresh) {
  FoxgloveState& fs = *im.foxglove;
  if (fs.sessions.empty()) return;
  for (const auto& n : notices) {
    const json m = json::parse(n, nullptr, false);
    if (m.is_discarded() || !m.is_object()) continue;
    const std::string type = m.value("type", "");
    if (type == protocol::type::kEvent) {
      const std::uint64_t ns = im.epoch_ns != 0 && m.contains("t") && m["t"].is_number()
                                   ? recording::frame_time_ns(im.epoch_ns, m["t"].get<double>())
                                   : recording::unix_now_ns();
      const std::string payload =
          dump(recording::log_message(m.value("level", "info"), m.value("message", ""), ns));
      for (FoxgloveSession* s : fs.sessions) {
        if (!may_watch(im, s) || s->closing) continue;
        for (const auto& [sub, topic] : s->subscriptions) {
          if (topic == Topic::Events) queue(im, s, true, message_data(sub, ns, payload));
        }
      }
    } else if (type == protocol::type::kParams) {
      for (FoxgloveSession* s : fs.sessions) {
        if (!may_watch(im, s) || s->closing || (!s->params_all && s->param_names.empty())) continue;
        parameter_values(im, s, s->params_all ? std::set<std::string>{} : s->param_names, nullptr);
      }
    } else if (type == protocol::type::kMap) {
      for (FoxgloveSession* s : fs.sessions) {
        if (may_watch(im, s) && !s->closing) send_map(im, s);
      }
    }
  }
  if (!fresh) return;
  const double runtime_period_s = im.frame->loop_period_ms * 1e-3;
  const double period = 1.0 / kFrameRateHz - 0.5 * runtime_period_s;
  const double scan_period = 1.0 / im.config.scan_rate_hz - 0.5 * runtime_period_s;
  for (FoxgloveSession* s : fs.sessions) {
    if (s->closing || s->subscriptions.empty() || !may_watch(im, s)) continue;
    const bool due = im.frame->t - s->last_due_t >= period;
    const bool scan_due =
        im.frame->scan_seq != 0 && im.frame->t - s->last_scan_due_t >= scan_period;
    if (!due && !scan_due) continue;
    // A client that has not taken in the last frames skips this one, all topics together
    // (coalescing per frame, never a growing queue): its socket may hold at most
    // kMaxStateMessagesInSocket frames' worth of its topics (sized as last encoded).
    std::size_t frame_bytes = 8192;
    for (const auto& [sub, topic] : s->subscriptions) {
      if (is_frame_topic(topic)) {
        frame_bytes += fs.cache[static_cast<std::size_t>(topic)].second.size() + 13;
      }
    }
    if (socket_backlog_bytes(s->wsi) > kMaxStateMessagesInSocket * frame_bytes) {
      ++s->frames_skipped;
      continue;
    }
    bool any = false;
    bool scan_marked = false;
    for (const auto& [sub, topic] : s->subscriptions) {
      if (!is_frame_topic(topic)) continue;
      if (topic == Topic::Scan) {
        if (!scan_due || s->last_scan_seq == im.frame->scan_seq) continue;
        scan_marked = true;
      } else if (!due) {
        continue;
      }
      if (topic == Topic::Goal && !im.frame->has_goal) continue;
      s->pending.insert(sub);
      any = true;
    }
    if (due) s->last_due_t = im.frame->t;
    if (scan_marked) {
      s->last_scan_due_t = im.frame->t;
      s->last_scan_seq = im.frame->scan_seq;
    }
    if (any) lws_callback_on_writable(s->wsi);
  }
}

int foxglove_callback(lws* wsi, lws_callback_reasons reason, void* user, void* in,
                      std::size_t len) {
  auto* pss = static_cast<FoxglovePss*>(user);
  WsServer::Impl* im = impl_of(wsi);
  switch (reason) {
    case LWS_CALLBACK_FILTER_PROTOCOL_CONNECTION: {
      // The printed URL's root, /ws as for safenav.v1, or /foxglove: whatever a user types.
      char uri[128] = {};
      lws_hdr_copy(wsi, uri, sizeof uri, WSI_TOKEN_GET_URI);
      if (std::strcmp(uri, "/") != 0 && std::strcmp(uri, protocol::kWsPath) != 0 &&
          std::strcmp(uri, "/foxglove") != 0) {
        spdlog::warn("refused Foxglove WebSocket from {}: path '{}'", peer_of(wsi), uri);
        return 1;
      }
      if (im->access != nullptr) {
        char origin[256] = {};
        const int n = lws_hdr_copy(wsi, origin, sizeof origin, WSI_TOKEN_ORIGIN);
        const auto header = n > 0 ? std::optional<std::string_view>(origin) : std::nullopt;
        const auto admission = im->access->admit_origin(header);
        if (!admission.allowed) {
          spdlog::warn("refused Foxglove WebSocket from {}: {}", peer_of(wsi), admission.message);
          return 1;
        }
      }
      if (pss != nullptr) {
        char arg[protocol::kMaxTokenLength + 16] = {};
        const char* token = lws_get_urlarg_by_name(wsi, "token=", arg, sizeof arg);
        pss->token_given = token != nullptr;
        if (token != nullptr) {
          std::strncpy(pss->token, token, protocol::kMaxTokenLength);
          pss->token[protocol::kMaxTokenLength] = '\0';
        }
        std::memset(arg, 0, sizeof arg);
      }
      return 0;
    }

    case LWS_CALLBACK_ESTABLISHED:
      open_session(*im, wsi, pss);
      return 0;

    case LWS_CALLBACK_RECEIVE: {
      FoxgloveSession* s = pss->session;
      if (s == nullptr) return -1;
      if (lws_frame_is_binary(wsi)) {
        s->rx_too_large = true;  // client publishing / service calls: not offered
      } else if (!s->rx_too_large) {
        if (s->rx.size() + len > protocol::kMaxClientMessageBytes) {
          s->rx_too_large = true;
          s->rx.clear();
        } else {
          s->rx.append(static_cast<const char*>(in), len);
        }
      }
      if (!lws_is_final_fragment(wsi) || lws_remaining_packet_payload(wsi) != 0) return 0;
      if (s->rx_too_large) {
        status(*im, s, kStatusError,
               lws_frame_is_binary(wsi)
                   ? "binary client messages are not supported"
                   : "message is too large: limit is " +
                         std::to_string(protocol::kMaxClientMessageBytes) + " bytes");
      } else if (!s->closing) {
        std::optional<Reply> refusal;
        if (im->access != nullptr) refusal = im->access->check_size(s->rx.size());
        if (refusal) {
          status(*im, s, kStatusError, refusal->message);
        } else {
          handle_text(*im, s, s->rx);
        }
      }
      s->rx.clear();
      s->rx_too_large = false;
      if (im->access != nullptr) im->service_access();
      return 0;
    }

    case LWS_CALLBACK_SERVER_WRITEABLE:
      if (pss->session == nullptr) return -1;
      return write_one(*im, pss->session);

    case LWS_CALLBACK_RECEIVE_PONG:
      if (pss->session != nullptr && im->access != nullptr) im->access->alive(pss->session->info);
      return 0;

    case LWS_CALLBACK_CLOSED:
      return close_session(im->foxglove->sessions, pss->session, [&](FoxgloveSession& s) {
        if (im->access != nullptr) im->access->close(s.info);
        spdlog::info("foxglove session {} ({}) disconnected ({} frames skipped)", s.info.id,
                     s.info.peer, s.frames_skipped);
      });

    default:
      return 0;
  }
}

}  // namespace safenav::server
