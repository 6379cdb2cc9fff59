#pragma once
// safenav --replay FILE: an MCAP recording played back through the Foxglove WebSocket protocol
// (foxglove.sdk.v1 / foxglove.websocket.v1) at real time, with no robot, devices or control
// loop. Every channel of the file is advertised with its schema; playback starts when the
// first client subscribes, and a `time` message (capability "time") keeps the client's clock on
// the recording's. The last message of each latched topic (/map) goes to late subscribers.
// Local only: it listens on 127.0.0.1 and has no access control of its own.

#include <atomic>
#include <filesystem>
#include <memory>
#include <string>

namespace safenav::server {

struct ReplayConfig {
  std::filesystem::path file;
  int port{8080};     ///< 0 = ephemeral (see port())
  double speed{1.0};  ///< playback rate (1 = real time)
  bool loop{false};   ///< start again at the end
};

class ReplayServer {
 public:
  /// Opens the file (its channels are read at once) and binds 127.0.0.1:port. Throws
  /// std::runtime_error on a bad file or port.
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
