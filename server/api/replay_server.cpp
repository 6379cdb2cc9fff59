// Replay of an MCAP recording over the Foxglove WebSocket protocol (see replay_server.hpp).
// Two threads: the player (std::jthread) reads the file and waits until each message is due,
// then hands it over through a mutex-guarded deque and lws_cancel_service(); the lws thread
// (run()) fans it out to the subscribed sessions, each with its own bounded outbox (a slow
// client skips messages instead of growing memory).

#include "server/api/replay_server.hpp"

#include <libwebsockets.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <thread>
#include <vector>

#include "server/api/foxglove_session.hpp"
#include "server/api/session_list.hpp"
#include "server/protocol/protocol.hpp"
#include "server/recording/mcap_reader.hpp"

namespace safenav::server {

using nlohmann::json;

namespace {

constexpr std::size_t kMaxOutboxBytes = 16u << 20;  // per session; the map alone can be MBs
constexpr std::size_t kMaxHandOver = 4096;          // messages between player and lws thread

std::string binary(std::uint8_t op, std::uint32_t sub, bool with_sub, std::uint64_t ns,
                   std::string_view payload) {
  std::string out;
  out.push_back(static_cast<char>(op));
  if (with_sub) {
    for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((sub >> (8 * i)) & 0xFF));
  }
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<char>((ns >> (8 * i)) & 0xFF));
  out.append(payload);
  return out;
}

struct Session {
  lws* wsi{nullptr};
  std::map<std::uint32_t, std::uint16_t> subscriptions;  ///< subscription id -> channel id
  struct Out {
    bool binary;
    std::string bytes;
  };
  std::deque<Out> outbox;
  std::size_t outbox_bytes{0};
  std::uint64_t skipped{0};
  std::string rx;
  std::vector<unsigned char> tx;
};

struct Pss {
  Session* session;
};

}  // namespace

struct ReplayServer::Impl {
  ReplayConfig config;
  lws_context* context{nullptr};
  int bound_port{0};
  std::atomic<bool> stop{false};
  std::vector<lws_protocols> protocols;
  std::vector<Session*> sessions;

  std::map<std::uint16_t, recording::McapSchema> schemas;
  std::map<std::uint16_t, recording::McapChannel> channels;
  std::map<std::uint16_t, recording::McapMessage> latched;  ///< newest /map message

  std::mutex mutex;  // player <-> lws thread
  std::condition_variable_any room;
  std::deque<recording::McapMessage> handed;
  bool started{false};  ///< a client has subscribed: playback runs
  std::condition_variable_any start_cv;
  std::jthread player;

  void queue(Session* s, bool bin, std::string bytes, bool droppable) {
    if (s->outbox_bytes + bytes.size() > kMaxOutboxBytes) {
      if (droppable) {
        ++s->skipped;
        return;
      }
    }
    s->outbox_bytes += bytes.size();
    s->outbox.push_back({bin, std::move(bytes)});
    lws_callback_on_writable(s->wsi);
  }

  json advertise() const {
    json list = json::array();
    for (const auto& [id, ch] : channels) {
      const auto it = schemas.find(ch.schema_id);
      list.push_back({{"id", id},
                      {"topic", ch.topic},
                      {"encoding", ch.message_encoding},
                      {"schemaName", it != schemas.end() ? it->second.name : ""},
                      {"schema", it != schemas.end() ? it->second.data : ""},
                      {"schemaEncoding", it != schemas.end() ? it->second.encoding : ""}});
    }
    return {{"op", "advertise"}, {"channels", list}};
  }

  void play(std::stop_token st) {
    {
      std::unique_lock lock(mutex);
      start_cv.wait(lock, st, [&] { return started; });
      if (st.stop_requested()) return;
    }
    do {
      recording::McapReader reader(config.file);
      recording::McapMessage m;
      std::uint64_t first = 0;
      const auto wall0 = std::chrono::steady_clock::now();
      bool have_first = false;
      while (!st.stop_requested() && reader.next(&m)) {
        if (!have_first) {
          first = m.log_time;
          have_first = true;
        }
        const double dt = (m.log_time >= first ? double(m.log_time - first) : 0.0) * 1e-9;
        const auto due = wall0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                     std::chrono::duration<double>(dt / config.speed));
        std::this_thread::sleep_until(due);
        {
          std::unique_lock lock(mutex);
          room.wait(lock, st, [&] { return handed.size() < kMaxHandOver; });
          handed.push_back(std::move(m));
        }
        lws_cancel_service(context);
      }
      if (!reader.error().empty())
        spdlog::warn("replay: {}: {}", config.file.string(), reader.error());
      spdlog::info("replay: end of {}", config.file.string());
    } while (config.loop && !st.stop_requested());
  }

  void on_wake() {
    std::deque<recording::McapMessage> batch;
    {
      std::lock_guard lock(mutex);
      batch.swap(handed);
    }
    room.notify_all();
    if (batch.empty()) return;
    for (auto& m : batch) {
      const auto ch = channels.find(m.channel_id);
      if (ch == channels.end()) continue;
      const bool latch = ch->second.topic == "/map";
      for (Session* s : sessions) {
        for (const auto& [sub, cid] : s->subscriptions) {
          if (cid == m.channel_id) {
            queue(s, true, binary(0x01, sub, true, m.log_time, m.data), !latch);
          }
        }
      }
      if (latch) latched[m.channel_id] = m;
    }
    // The client's clock follows the recording (capability "time").
    const std::uint64_t now = batch.back().log_time;
    for (Session* s : sessions) queue(s, true, binary(0x02, 0, false, now, {}), true);
  }

  void on_text(Session* s, const std::string& text) {
    const json msg = json::parse(text, nullptr, false);
    if (msg.is_discarded() || !msg.is_object()) return;
    const std::string op = msg.value("op", "");
    if (op == "subscribe") {
      for (const auto& sub : msg.value("subscriptions", json::array())) {
        if (!sub.is_object() || !sub.value("id", json()).is_number_unsigned() ||
            !sub.value("channelId", json()).is_number_unsigned()) {
          continue;
        }
        const auto cid = sub["channelId"].get<std::uint16_t>();
        if (channels.count(cid) == 0) continue;
        const auto id = sub["id"].get<std::uint32_t>();
        s->subscriptions[id] = cid;
        const auto l = latched.find(cid);
        if (l != latched.end()) {
          queue(s, true, binary(0x01, id, true, l->second.log_time, l->second.data), false);
        }
      }
      {
        std::lock_guard lock(mutex);
        started = true;
      }
      start_cv.notify_all();
    } else if (op == "unsubscribe") {
      for (const auto& id : msg.value("subscriptionIds", json::array())) {
        if (id.is_number_unsigned()) s->subscriptions.erase(id.get<std::uint32_t>());
      }
    } else {
      queue(s, false,
            json{{"op", "status"},
                 {"level", 1},
                 {"message", "replay: '" + op.substr(0, 40) + "' is not supported"}}
                .dump(),
            false);
    }
  }
};

namespace {

int replay_callback(lws* wsi, lws_callback_reasons reason, void* user, void* in, std::size_t len) {
  auto* im = static_cast<ReplayServer::Impl*>(lws_context_user(lws_get_context(wsi)));
  auto* pss = static_cast<Pss*>(user);
  switch (reason) {
    case LWS_CALLBACK_EVENT_WAIT_CANCELLED:
      if (im != nullptr) im->on_wake();
      return 0;
    case LWS_CALLBACK_ESTABLISHED: {
      auto* s = new Session;
      s->wsi = wsi;
      pss->session = s;
      im->sessions.push_back(s);
      im->queue(s, false,
                json{{"op", "serverInfo"},
                     {"name", std::string(protocol::kServerName) + " (replay)"},
                     {"capabilities", {"time"}},
                     {"supportedEncodings", {"json"}},
                     {"metadata", {{"replay", im->config.file.filename().string()}}}}
                    .dump(),
                false);
      im->queue(s, false, im->advertise().dump(), false);
      return 0;
    }
    case LWS_CALLBACK_RECEIVE: {
      Session* s = pss->session;
      if (s == nullptr) return -1;
      if (!lws_frame_is_binary(wsi) && s->rx.size() + len <= protocol::kMaxClientMessageBytes) {
        s->rx.append(static_cast<const char*>(in), len);
      }
      if (!lws_is_final_fragment(wsi) || lws_remaining_packet_payload(wsi) != 0) return 0;
      im->on_text(s, s->rx);
      s->rx.clear();
      return 0;
    }
    case LWS_CALLBACK_SERVER_WRITEABLE: {
      Session* s = pss->session;
      if (s == nullptr) return -1;
      if (s->outbox.empty()) return 0;
      Session::Out out = std::move(s->outbox.front());
      s->outbox.pop_front();
      s->outbox_bytes -= out.bytes.size();
      s->tx.resize(LWS_PRE + out.bytes.size());
      std::memcpy(s->tx.data() + LWS_PRE, out.bytes.data(), out.bytes.size());
      if (lws_write(wsi, s->tx.data() + LWS_PRE, out.bytes.size(),
                    out.binary ? LWS_WRITE_BINARY : LWS_WRITE_TEXT) <
          static_cast<int>(out.bytes.size())) {
        return -1;
      }
      if (!s->outbox.empty()) lws_callback_on_writable(wsi);
      return 0;
    }
    case LWS_CALLBACK_CLOSED:
      return close_session(im->sessions, pss->session);
    default:
      return 0;
  }
}

int http_refuse(lws* wsi, lws_callback_reasons reason, void* user, void* in, std::size_t len) {
  if (reason == LWS_CALLBACK_HTTP) {
    lws_return_http_status(wsi, HTTP_STATUS_NOT_FOUND, "replay: only the Foxglove WebSocket");
    return -1;
  }
  return lws_callback_http_dummy(wsi, reason, user, in, len);
}

}  // namespace

ReplayServer::ReplayServer(ReplayConfig config) : impl_(std::make_unique<Impl>()) {
  Impl& im = *impl_;
  im.config = std::move(config);
  if (!(im.config.speed > 0.0)) throw std::invalid_argument("replay speed must be > 0");
  {
    // Channels and schemas come first in safenav's recordings (the first chunk); one message
    // read is enough to know them. Other writers' channels met later are simply not offered.
    recording::McapReader probe(im.config.file);
    recording::McapMessage first;
    if (!probe.next(&first)) {
      throw std::runtime_error(im.config.file.string() + ": no message to replay" +
                               (probe.error().empty() ? "" : " (" + probe.error() + ")"));
    }
    im.schemas = probe.schemas();
    im.channels = probe.channels();
  }
  lws_set_log_level(LLL_ERR | LLL_WARN, nullptr);
  im.protocols.push_back({"http-only", http_refuse, 0, 0, 0, nullptr, 0});
  for (const char* name : {kFoxgloveSubprotocol, kFoxgloveLegacySubprotocol}) {
    im.protocols.push_back(
        {name, replay_callback, sizeof(Pss), protocol::kMaxClientMessageBytes, 0, nullptr, 0});
  }
  im.protocols.push_back({nullptr, nullptr, 0, 0, 0, nullptr, 0});
  lws_context_creation_info info{};
  info.port = im.config.port;
  info.iface = "127.0.0.1";
  info.protocols = im.protocols.data();
  info.user = &im;
  info.options = LWS_SERVER_OPTION_DISABLE_IPV6 | LWS_SERVER_OPTION_VALIDATE_UTF8;
  im.context = lws_create_context(&info);
  if (im.context == nullptr) {
    throw std::runtime_error("cannot listen on 127.0.0.1:" + std::to_string(im.config.port));
  }
  lws_vhost* vh = lws_get_vhost_by_name(im.context, "default");
  im.bound_port = vh != nullptr ? lws_get_vhost_listen_port(vh) : im.config.port;
  im.player = std::jthread([&im](std::stop_token st) { im.play(st); });
}

ReplayServer::~ReplayServer() {
  impl_->player.request_stop();
  impl_->room.notify_all();
  impl_->start_cv.notify_all();
  if (impl_->player.joinable()) impl_->player.join();
  if (impl_->context != nullptr) lws_context_destroy(impl_->context);
  for (Session* s : impl_->sessions) delete s;
}

int ReplayServer::port() const { return impl_->bound_port; }

void ReplayServer::run() {
  while (!impl_->stop.load()) {
    if (lws_service(impl_->context, 0) < 0) break;
  }
}

void ReplayServer::request_stop() {
  impl_->stop.store(true);
  lws_cancel_service(impl_->context);
}

}  // namespace safenav::server
