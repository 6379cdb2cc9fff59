#pragma once
// safenav --replay FILE: an MCAP recording played back through the Foxglove WebSocket protocol
// (foxglove.sdk.v1 / foxglove.websocket.v1), with no robot, devices or control loop. Every
// channel of the file is advertised with its schema; playback starts when the first client
// subscribes, and a `time` message (capability "time") keeps the client's clock on the
// recording's. The last message of each latched topic (/map, /clearance) goes to late
// subscribers.
//
// Time control (capability "rangedPlayback", the Foxglove SDK's playback messages): serverInfo
// carries dataStartTime / dataEndTime; a client's PlaybackControlRequest (binary opcode 0x03:
// play or pause, speed, optional seek time, request id) pauses, resumes, changes the speed or
// seeks; the server answers with PlaybackState (opcode 0x05: playing | paused | ended, current
// time, speed, did-seek, request id) and sends one when playback ends. A seek sends, per
// channel, the newest message before the target, so a paused client shows the run at that
// instant. Seeking reads the file from its start up to the target (no index lookup yet).
//
// The same port serves the web UI (web/, as the live server does) and GET /api/v1/replay
// (file name and time range), by which the UI knows it is a replay and shows its timeline.
// Local only: it listens on 127.0.0.1 and has no access control of its own.

#include <atomic>
#include <filesystem>
#include <memory>
#include <string>

namespace safenav::server {

struct ReplayConfig {
  std::filesystem::path file;
  int port{8080};                    ///< 0 = ephemeral (see port())
  double speed{1.0};                 ///< playback rate at start (1 = real time)
  bool loop{false};                  ///< start again at the end
  std::filesystem::path web_root;    ///< served at /; empty = no UI
  std::filesystem::path uplot_root;  ///< served at /vendor/uplot/; empty = none
};

/// Playback speeds a client may ask for (PlaybackControlRequest) [x real time].
inline constexpr double kMinReplaySpeed = 0.01;
inline constexpr double kMaxReplaySpeed = 100.0;

class ReplayServer {
 public:
  /// Opens the file (its channels and time range are read at once) and binds 127.0.0.1:port.
  /// Throws std::runtime_error on a bad file or port.
  explicit ReplayServer(ReplayConfig config);
  ~ReplayServer();
  ReplayServer(const ReplayServer&) = delete;
  ReplayServer& operator=(const ReplayServer&) = delete;

  int port() const;
  /// Serves until request_stop() (the lws thread).
  void run();
  /// Any thread.
  void request_stop();

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace safenav::server
