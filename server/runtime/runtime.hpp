#pragma once
// The running robot: devices, the control loop thread, the planner worker, parameters and the
// map, behind the few calls the network front ends make. Construction validates everything
// (config, map, devices) and throws before any thread starts; the destructor stops the robot
// and joins every thread.

#include <cstdint>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "server/protocol/command.hpp"
#include "server/protocol/session.hpp"
#include "server/protocol/telemetry.hpp"
#include "server/runtime/runtime_config.hpp"

namespace safenav::maps {
class OccupancyMap;
}

namespace safenav::server {

class RecordingControl;

/// The answer to one command: an ack (result) or an error.
struct Reply {
  bool ok{false};
  nlohmann::json result = nlohmann::json::object();
  protocol::ErrorCode code{protocol::ErrorCode::InvalidField};
  std::string message;

  static Reply accepted(nlohmann::json result = nlohmann::json::object()) {
    Reply r;
    r.ok = true;
    r.result = result.is_null() ? nlohmann::json::object() : std::move(result);
    return r;
  }
  static Reply refused(protocol::ErrorCode code, std::string message) {
    Reply r;
    r.code = code;
    r.message = std::move(message);
    return r;
  }
};

/// API v1 ack / error message for `cmd` (id and op echoed).
nlohmann::json reply_message(const Command& cmd, const Reply& reply);
/// API v1 error message for a message that did not parse.
nlohmann::json error_message(const CommandError& error);

/// Called for every command a session sends, after validation, with the outcome: the audit
/// hook of the security/logging modules.
using AuditHook = std::function<void(const SessionInfo&, const Command&, const Reply&)>;
/// Decides whether a session may run a command (role / lease check); return a Reply with
/// ok = false and code not_allowed to refuse. Default: everything allowed.
using CommandGate = std::function<Reply(const SessionInfo&, const Command&)>;

class Runtime {
 public:
  explicit Runtime(RuntimeConfig config);
  ~Runtime();
  Runtime(const Runtime&) = delete;
  Runtime& operator=(const Runtime&) = delete;

  /// Starts the control loop and planner threads.
  void start();
  /// Stops the robot and joins the threads (idempotent).
  void stop();

  // --- lws thread ---
  /// Applies one validated command (non-blocking: hands it to the control loop).
  Reply execute(const Command& cmd, const SessionInfo& session);
  /// The hello message for a new session.
  nlohmann::json hello(const SessionInfo& session) const;
  nlohmann::json params_message() const;
  nlohmann::json map_message() const;
  /// The zones in use: {"type":"zones","version","source","filters":[{type, kind, base,
  /// multiplier, width, height, resolution, origin, image}]} (docs/api.md).
  nlohmann::json zones_message() const;
  /// Zone mask `index` as a PNG in Nav2's raw mode (grey = mask value, 255 = unknown); null
  /// if there is no such mask.
  std::shared_ptr<const std::vector<std::uint8_t>> zone_png(std::size_t index) const;
  nlohmann::json health() const;
  /// The "devices" object of the state message (base and laser link, mode, faults).
  nlohmann::json devices() const;
  /// Copies the newest telemetry frame into `*out` if newer than `*seen`.
  bool read_telemetry(std::uint64_t* seen, TelemetryFrame* out) const;
  /// Appends serialised notices (events, params and map broadcasts) produced since last call.
  void drain_notices(std::vector<std::string>* out);
  /// The current map (immutable, shared) and its version (bumped by every load).
  std::shared_ptr<const maps::OccupancyMap> map() const;
  std::uint64_t map_version() const;
  /// The clearance overlay of the roadmap in use (null before the first roadmap): its PNG and
  /// the JSON the UI reads first ({"version", "bands", grid, "image"}).
  std::shared_ptr<const std::vector<std::uint8_t>> clearance_png() const;
  nlohmann::json clearance_message() const;
  /// PNG of the current map (grey: free 254, occupied 0, unknown 205).
  std::shared_ptr<const std::vector<std::uint8_t>> map_png() const;

  /// lws thread: the live MCAP recording (record_start / record_stop, --record).
  RecordingControl& recording();
  /// "recording" object of the state message: active, file, bytes, messages, dropped.
  nlohmann::json recording_status() const;
  /// Unix time [ns] of frame time 0 (set by start(); 0 before): stamps of Foxglove messages.
  std::uint64_t frame_epoch_ns() const;

  /// Any thread: wakes the network thread (set once, before start()).
  void set_wake(std::function<void()> wake);
  void set_audit_hook(AuditHook hook);
  void set_command_gate(CommandGate gate);

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace safenav::server
