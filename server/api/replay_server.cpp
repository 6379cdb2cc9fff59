// Replay of an MCAP recording over the Foxglove WebSocket protocol (see replay_server.hpp).
// Two threads: the player (std::jthread) reads the file and waits until each message is due at
// the current speed, then hands it over through a mutex-guarded deque and lws_cancel_service();
// the lws thread (run()) fans it out to the subscribed sessions, each with its own bounded
// outbox (a slow client skips messages instead of growing memory), and turns the clients'
// playback requests into the player's Control (pause, speed, seek).

#include "server/api/replay_server.hpp"
#include "server/api/file_mount.hpp"

#include <libwebsockets.h>
#include <linux/sockios.h>
#include <spdlog/spdlog.h>
#include <sys/ioctl.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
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
// A client slower than the recording skips messages once this much is waiting for it, so the
// answer to its next pause or seek is not queued behind seconds of data.
constexpr std::size_t kMaxDroppableBacklog = 1u << 20;
// ... or while this much is still unsent in its TCP socket (loopback buffers hold megabytes:
// without this a slow browser lagged the recording by seconds and saw its pause that late).
constexpr std::size_t kMaxSocketBacklog = 128u << 10;

std::size_t socket_backlog_bytes(lws* wsi) {
  int queued = 0;
  const int fd = lws_get_socket_fd(wsi);
  if (fd < 0 || ioctl(fd, SIOCOUTQ, &queued) != 0 || queued < 0) return 0;
  return static_cast<std::size_t>(queued);
}
constexpr std::size_t kMaxHandOver = 4096;  // messages between player and lws thread
constexpr std::size_t kMaxRequestId = 256;  // bytes of a playback request id kept
constexpr const char* kReplayInfoPath = "/api/v1/replay";

// Foxglove binary opcodes: server MessageData, Time, PlaybackState; client PlaybackControlRequest.
constexpr std::uint8_t kOpMessageData = 0x01;
constexpr std::uint8_t kOpTime = 0x02;
constexpr std::uint8_t kOpPlaybackState = 0x05;
constexpr std::uint8_t kOpPlaybackControl = 0x03;

enum class PlaybackStatus : std::uint8_t { Playing = 0, Paused = 1, Buffering = 2, Ended = 3 };

void put_u32(std::string* out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out->push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}
void put_u64(std::string* out, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out->push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}

std::string message_data(std::uint32_t sub, std::uint64_t ns, std::string_view payload) {
  std::string out;
  out.reserve(13 + payload.size());
  out.push_back(static_cast<char>(kOpMessageData));
  put_u32(&out, sub);
  put_u64(&out, ns);
  out.append(payload);
  return out;
}

std::string time_message(std::uint64_t ns) {
  std::string out(1, static_cast<char>(kOpTime));
  put_u64(&out, ns);
  return out;
}

// [0x05][status u8][current_time u64][speed f32][did_seek u8][request_id_len u32][request_id]
std::string playback_state(PlaybackStatus status, std::uint64_t now, float speed, bool did_seek,
                           const std::string& request_id) {
  std::string out(1, static_cast<char>(kOpPlaybackState));
  out.push_back(static_cast<char>(status));
  put_u64(&out, now);
  std::uint32_t bits = 0;
  std::memcpy(&bits, &speed, 4);
  put_u32(&out, bits);
  out.push_back(did_seek ? 1 : 0);
  put_u32(&out, static_cast<std::uint32_t>(request_id.size()));
  out.append(request_id);
  return out;
}

/// A client's PlaybackControlRequest (after its opcode):
/// [command u8: 0 play, 1 pause][speed f32][had_seek u8][seek_time u64][id_len u32][id].
struct PlaybackRequest {
  bool play{true};
  float speed{1.0f};
  std::optional<std::uint64_t> seek;
  std::string request_id;
};

/// Parses a request; "" and *out on success, else why it is refused.
std::string parse_playback_request(std::string_view b, PlaybackRequest* out) {
  if (b.size() < 1 + 4 + 1 + 8 + 4) return "playback request too short";
  auto u = [&](std::size_t at, int n) {
    std::uint64_t v = 0;
    for (int i = 0; i < n; ++i)
      v |= std::uint64_t{static_cast<unsigned char>(b[at + i])} << (8 * i);
    return v;
  };
  const auto command = static_cast<unsigned char>(b[0]);
  if (command > 1) return "playback command must be 0 (play) or 1 (pause)";
  out->play = command == 0;
  const auto bits = static_cast<std::uint32_t>(u(1, 4));
  std::memcpy(&out->speed, &bits, 4);
  if (!std::isfinite(out->speed) || out->speed < kMinReplaySpeed || out->speed > kMaxReplaySpeed) {
    return "playback speed must be in [" + std::to_string(kMinReplaySpeed) + ", " +
           std::to_string(kMaxReplaySpeed) + "]";
  }
  if (b[5] != 0) out->seek = u(6, 8);
  const std::uint64_t id_len = u(14, 4);
  if (id_len > b.size() - 18 || id_len > kMaxRequestId) return "playback request id too long";
  out->request_id.assign(b.substr(18, id_len));
  return "";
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
  bool rx_binary{false};
  /// Has sent a PlaybackControlRequest: it knows PlaybackState (opcode 0x05). Other clients
  /// never get one (@foxglove/ws-protocol 0.8 reports an unknown opcode as an error).
  bool playback_client{false};
  bool congested{false};  ///< this batch's droppable messages are skipped (see on_wake)
  std::vector<unsigned char> tx;
};

struct Pss {
  Session* session;
};

struct HttpPss {
  std::string* response;  ///< LWS_PRE bytes, then the body
};

/// What the player hands to the lws thread: a message, or a PlaybackState to broadcast.
struct Handed {
  recording::McapMessage message;
  std::string state;  ///< non-empty: a PlaybackState message
};

}  // namespace

struct ReplayServer::Impl {
  ReplayConfig config;
  lws_context* context{nullptr};
  int bound_port{0};
  std::atomic<bool> stop{false};
  std::vector<lws_protocols> protocols;
  std::vector<lws_http_mount> mounts;
  std::string web_root, uplot_root;
  std::vector<Session*> sessions;

  std::map<std::uint16_t, recording::McapSchema> schemas;
  std::map<std::uint16_t, recording::McapChannel> channels;
  std::map<std::uint16_t, recording::McapMessage> latched;  ///< newest /map and /clearance
  std::uint64_t data_start{0}, data_end{0};                 ///< [ns] first and last message

  // Player <-> lws thread, under `mutex`.
  std::mutex mutex;
  std::condition_variable_any changed;  ///< control changed, or room in `handed`
  std::deque<Handed> handed;
  struct Control {
    bool started{false};  ///< a client has subscribed
    bool playing{true};
    double speed{1.0};
    std::optional<std::uint64_t> seek;  ///< pending seek target [ns]
    std::string seek_request;           ///< request id to answer once the seek is done
    bool ended{false};
    std::uint64_t position{0};    ///< log time of the last message handed over [ns]
    std::uint64_t generation{0};  ///< bumped by every change: the player re-anchors its clock
  } control;
  std::jthread player;

  bool is_latched_topic(const std::string& topic) const {
    return topic == "/map" || topic == "/clearance";
  }

  void queue(Session* s, bool bin, std::string bytes, bool droppable) {
    if (droppable && (s->congested || s->outbox_bytes + bytes.size() > kMaxDroppableBacklog)) {
      ++s->skipped;
      return;
    }
    if (!droppable && s->outbox_bytes + bytes.size() > kMaxOutboxBytes) {
      spdlog::warn("replay: a client's outbox is over {} bytes: closing it", kMaxOutboxBytes);
      lws_set_timeout(s->wsi, PENDING_TIMEOUT_CLOSE_SEND, LWS_TO_KILL_ASYNC);
      return;
    }
    s->outbox_bytes += bytes.size();
    s->outbox.push_back({bin, std::move(bytes)});
    lws_callback_on_writable(s->wsi);
  }

  /// Answers to the client's own requests go before the data waiting for it.
  void queue_first(Session* s, bool bin, std::string bytes) {
    s->outbox_bytes += bytes.size();
    s->outbox.push_front({bin, std::move(bytes)});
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

  static json time_json(std::uint64_t ns) {
    return {{"sec", ns / 1000000000ull}, {"nsec", ns % 1000000000ull}};
  }

  json info() const {
    return {{"replay", config.file.filename().string()},
            {"start_ns", data_start},
            {"end_ns", data_end},
            {"duration_s", static_cast<double>(data_end - data_start) * 1e-9}};
  }

  // Player thread: hands one item over, waiting for room (the lws thread drains at once).
  void hand(std::stop_token st, Handed h) {
    std::unique_lock lock(mutex);
    changed.wait(lock, st, [&] { return handed.size() < kMaxHandOver; });
    handed.push_back(std::move(h));
    lock.unlock();
    lws_cancel_service(context);
  }

  void hand_state(std::stop_token st, std::string state) {
    Handed h;
    h.state = std::move(state);
    hand(st, std::move(h));
  }

  std::string state_now(PlaybackStatus status, bool did_seek, const std::string& id) const {
    return playback_state(status, control.position, static_cast<float>(control.speed), did_seek,
                          id);
  }

  // Player thread: reads the file from its start to `target`, keeping the newest message of
  // each channel, then hands those over (the run as it was at `target`). Returns the reader
  // positioned after them, and the first message at or after `target` in *next.
  std::unique_ptr<recording::McapReader> seek_to(std::stop_token st, std::uint64_t target,
                                                 std::optional<recording::McapMessage>* next) {
    auto reader = std::make_unique<recording::McapReader>(config.file);
    std::map<std::uint16_t, recording::McapMessage> newest;
    recording::McapMessage m;
    next->reset();
    while (!st.stop_requested() && reader->next(&m)) {
      if (m.log_time >= target) {
        *next = std::move(m);
        break;
      }
      newest[m.channel_id] = std::move(m);
    }
    for (auto& [id, msg] : newest) {
      Handed h;
      h.message = std::move(msg);
      hand(st, std::move(h));
    }
    return reader;
  }

  void play(std::stop_token st) {
    using Clock = std::chrono::steady_clock;
    {
      std::unique_lock lock(mutex);
      changed.wait(lock, st, [&] { return control.started; });
      if (st.stop_requested()) return;
    }
    auto reader = std::make_unique<recording::McapReader>(config.file);
    std::optional<recording::McapMessage> next;
    std::uint64_t anchored_generation = ~0ull;
    Clock::time_point wall_anchor{};
    std::uint64_t pos_anchor = 0;
    for (;;) {
      std::unique_lock lock(mutex);
      changed.wait(lock, st,
                   [&] { return control.seek.has_value() || (control.playing && !control.ended); });
      if (st.stop_requested()) return;
      if (control.seek) {
        const std::uint64_t target = *control.seek;
        const std::string request = control.seek_request;
        control.seek.reset();
        control.ended = false;
        lock.unlock();
        reader = seek_to(st, target, &next);
        lock.lock();
        if (!control.seek) {  // a newer seek waits: answer that one instead
          control.position = std::clamp(target, data_start, data_end);
          ++control.generation;
          const auto status = control.playing ? PlaybackStatus::Playing : PlaybackStatus::Paused;
          const std::string state = state_now(status, true, request);
          lock.unlock();
          hand_state(st, state);
        }
        continue;
      }
      if (control.generation != anchored_generation) {
        // Started, resumed, sought or the speed changed: the clock restarts from here.
        anchored_generation = control.generation;
        wall_anchor = Clock::now();
        pos_anchor = control.position;
      }
      if (!next) {
        lock.unlock();
        recording::McapMessage m;
        const bool got = reader->next(&m);
        lock.lock();
        if (got) {
          next = std::move(m);
        } else {
          if (!reader->error().empty())
            spdlog::warn("replay: {}: {}", config.file.string(), reader->error());
          spdlog::info("replay: end of {}", config.file.string());
          if (config.loop) {
            control.seek = data_start;
            continue;
          }
          control.ended = true;
          control.playing = false;
          const std::string state = state_now(PlaybackStatus::Ended, false, "");
          lock.unlock();
          hand_state(st, state);
          continue;
        }
      }
      if (control.position == 0 || next->log_time < pos_anchor) pos_anchor = next->log_time;
      const double dt = static_cast<double>(next->log_time - pos_anchor) * 1e-9 / control.speed;
      const auto due = wall_anchor + std::chrono::duration_cast<Clock::duration>(
                                         std::chrono::duration<double>(dt));
      const std::uint64_t generation = control.generation;
      // Woken early by a pause, seek or speed change: the message stays next, re-timed.
      if (changed.wait_until(lock, st, due, [&] { return control.generation != generation; })) {
        continue;
      }
      if (st.stop_requested()) return;
      control.position = next->log_time;
      Handed h;
      h.message = std::move(*next);
      next.reset();
      lock.unlock();
      hand(st, std::move(h));
    }
  }

  void on_wake() {
    std::deque<Handed> batch;
    {
      std::lock_guard lock(mutex);
      batch.swap(handed);
    }
    changed.notify_all();
    if (batch.empty()) return;
    // A whole batch is skipped for a client that is behind, so what it gets stays frame-whole.
    for (Session* s : sessions) s->congested = socket_backlog_bytes(s->wsi) > kMaxSocketBacklog;
    std::optional<std::uint64_t> now;
    for (auto& h : batch) {
      if (!h.state.empty()) {
        for (Session* s : sessions) {
          if (s->playback_client) queue(s, true, h.state, false);  // after the data before it
        }
        continue;
      }
      recording::McapMessage& m = h.message;
      const auto ch = channels.find(m.channel_id);
      if (ch == channels.end()) continue;
      const bool latch = is_latched_topic(ch->second.topic);
      for (Session* s : sessions) {
        for (const auto& [sub, cid] : s->subscriptions) {
          if (cid == m.channel_id) queue(s, true, message_data(sub, m.log_time, m.data), !latch);
        }
      }
      now = std::max(now.value_or(0), m.log_time);
      if (latch) latched[m.channel_id] = std::move(m);
    }
    // The client's clock follows the recording (capability "time").
    if (now) {
      for (Session* s : sessions) {
        s->congested = false;  // the clock always follows the recording
        queue(s, true, time_message(*now), true);
      }
    }
  }

  void on_playback_request(Session* s, std::string_view body) {
    s->playback_client = true;
    PlaybackRequest r;
    if (const std::string why = parse_playback_request(body, &r); !why.empty()) {
      queue(s, false, json{{"op", "status"}, {"level", 2}, {"message", "replay: " + why}}.dump(),
            false);
      return;
    }
    std::string reply;
    {
      std::lock_guard lock(mutex);
      control.started = true;
      if (r.play && control.ended && !r.seek) r.seek = data_start;  // play after the end: again
      control.playing = r.play;
      control.speed = r.speed;
      if (r.seek) {
        control.seek = std::clamp(*r.seek, data_start, data_end);
        control.seek_request = r.request_id;  // answered by the player once it has sought
      } else {
        const auto status = control.ended ? PlaybackStatus::Ended
                            : r.play      ? PlaybackStatus::Playing
                                          : PlaybackStatus::Paused;
        reply = state_now(status, false, r.request_id);
      }
      ++control.generation;
    }
    changed.notify_all();
    if (!reply.empty()) queue_first(s, true, std::move(reply));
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
          queue(s, true, message_data(id, l->second.log_time, l->second.data), false);
        }
      }
      {
        std::lock_guard lock(mutex);
        control.started = true;
      }
      changed.notify_all();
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

  void open_session(lws* wsi, Pss* pss) {
    auto* s = new Session;
    s->wsi = wsi;
    pss->session = s;
    sessions.push_back(s);
    queue(s, false,
          json{{"op", "serverInfo"},
               {"name", std::string(protocol::kServerName) + " (replay)"},
               {"capabilities", {"time", "rangedPlayback"}},
               {"supportedEncodings", {"json"}},
               {"metadata", {{"replay", config.file.filename().string()}}},
               {"dataStartTime", time_json(data_start)},
               {"dataEndTime", time_json(data_end)}}
              .dump(),
          false);
    queue(s, false, advertise().dump(), false);
  }
};

namespace {

int replay_callback(lws* wsi, lws_callback_reasons reason, void* user, void* in, std::size_t len) {
  auto* im = static_cast<ReplayServer::Impl*>(lws_context_user(lws_get_context(wsi)));
  auto* pss = static_cast<Pss*>(user);
  switch (reason) {
    case LWS_CALLBACK_ESTABLISHED:
      im->open_session(wsi, pss);
      return 0;
    case LWS_CALLBACK_RECEIVE: {
      Session* s = pss->session;
      if (s == nullptr) return -1;
      if (s->rx.empty()) s->rx_binary = lws_frame_is_binary(wsi) != 0;
      if (s->rx.size() + len <= protocol::kMaxClientMessageBytes) {
        s->rx.append(static_cast<const char*>(in), len);
      }
      if (!lws_is_final_fragment(wsi) || lws_remaining_packet_payload(wsi) != 0) return 0;
      if (!s->rx_binary) {
        im->on_text(s, s->rx);
      } else if (!s->rx.empty() && static_cast<std::uint8_t>(s->rx[0]) == kOpPlaybackControl) {
        im->on_playback_request(s, std::string_view(s->rx).substr(1));
      } else {
        im->queue(s, false,
                  json{{"op", "status"},
                       {"level", 1},
                       {"message", "replay: only playback control binary messages are accepted"}}
                      .dump(),
                  false);
      }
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

// GET /api/v1/replay (the recording's name and time range, for the web UI); anything else of
// the API is not offered by a replay.
int replay_http(lws* wsi, lws_callback_reasons reason, void* user, void* in, std::size_t len) {
  auto* im = static_cast<ReplayServer::Impl*>(lws_context_user(lws_get_context(wsi)));
  auto* pss = static_cast<HttpPss*>(user);
  switch (reason) {
    case LWS_CALLBACK_EVENT_WAIT_CANCELLED:
      if (im != nullptr) im->on_wake();
      return 0;
    case LWS_CALLBACK_HTTP: {
      // The mount strips its point: "" or "/" is /api/v1/replay itself.
      const std::string rest(static_cast<const char*>(in), len);
      const bool info = rest.empty() || rest == "/";
      const std::string body =
          info ? im->info().dump() : R"({"error":"replay: only the recording and its timeline"})";
      unsigned char head[LWS_PRE + 512];
      unsigned char* p = head + LWS_PRE;
      unsigned char* end = head + sizeof head - 1;
      if (lws_add_http_common_headers(wsi, info ? HTTP_STATUS_OK : HTTP_STATUS_NOT_FOUND,
                                      "application/json", body.size(), &p, end) ||
          lws_finalize_write_http_header(wsi, head + LWS_PRE, &p, end)) {
        return 1;
      }
      delete pss->response;
      pss->response = new std::string(LWS_PRE, '\0');
      *pss->response += body;
      lws_callback_on_writable(wsi);
      return 0;
    }
    case LWS_CALLBACK_HTTP_WRITEABLE: {
      if (pss == nullptr || pss->response == nullptr) return -1;
      const std::size_t n = pss->response->size() - LWS_PRE;
      auto* data = reinterpret_cast<unsigned char*>(pss->response->data() + LWS_PRE);
      const int written = lws_write(wsi, data, n, LWS_WRITE_HTTP_FINAL);
      delete pss->response;
      pss->response = nullptr;
      if (written < static_cast<int>(n) || lws_http_transaction_completed(wsi)) return -1;
      return 0;
    }
    case LWS_CALLBACK_CLOSED_HTTP:
      if (pss != nullptr) {
        delete pss->response;
        pss->response = nullptr;
      }
      return 0;
    default:
      return lws_callback_http_dummy(wsi, reason, user, in, len);
  }
}

}  // namespace

ReplayServer::ReplayServer(ReplayConfig config) : impl_(std::make_unique<Impl>()) {
  Impl& im = *impl_;
  im.config = std::move(config);
  if (!(im.config.speed >= kMinReplaySpeed && im.config.speed <= kMaxReplaySpeed)) {
    throw std::invalid_argument("replay speed must be in [0.01, 100]");
  }
  im.control.speed = im.config.speed;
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
  if (!recording::mcap_time_range(im.config.file, &im.data_start, &im.data_end)) {
    throw std::runtime_error(im.config.file.string() + ": no message to replay");
  }
  im.control.position = im.data_start;
  lws_set_log_level(LLL_ERR | LLL_WARN, nullptr);
  im.protocols.push_back({"http-replay", replay_http, sizeof(HttpPss), 0, 0, nullptr, 0});
  for (const char* name : {kFoxgloveSubprotocol, kFoxgloveLegacySubprotocol}) {
    im.protocols.push_back(
        {name, replay_callback, sizeof(Pss), protocol::kMaxClientMessageBytes, 0, nullptr, 0});
  }
  im.protocols.push_back({nullptr, nullptr, 0, 0, 0, nullptr, 0});
  im.web_root = im.config.web_root.string();
  im.uplot_root = im.config.uplot_root.string();
  im.mounts.reserve(3);
  {
    lws_http_mount api{};
    api.mountpoint = kReplayInfoPath;
    api.mountpoint_len = static_cast<unsigned char>(std::strlen(kReplayInfoPath));
    api.origin = "http-replay";
    api.origin_protocol = LWSMPRO_CALLBACK;
    im.mounts.push_back(api);
  }
  if (!im.uplot_root.empty()) im.mounts.push_back(file_mount("/vendor/uplot", im.uplot_root));
  if (!im.web_root.empty()) im.mounts.push_back(file_mount("/", im.web_root));
  for (std::size_t i = 0; i + 1 < im.mounts.size(); ++i)
    im.mounts[i].mount_next = &im.mounts[i + 1];
  lws_context_creation_info info{};
  info.port = im.config.port;
  info.iface = "127.0.0.1";
  info.protocols = im.protocols.data();
  info.mounts = im.mounts.data();
  info.user = &im;
  info.options = LWS_SERVER_OPTION_DISABLE_IPV6 | LWS_SERVER_OPTION_VALIDATE_UTF8 |
                 LWS_SERVER_OPTION_HTTP_HEADERS_SECURITY_BEST_PRACTICES_ENFORCE;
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
  impl_->changed.notify_all();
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
