// What the lws thread hands to the running MCAP recorder on every wake: the map when its
// version changes, events and parameter changes (commands are recorded by the Runtime's audit
// hook, see main.cpp). Each is one bounded, non-waiting push. The telemetry frames do not pass
// here: the control loop hands every cycle's frame to the recorder itself (FrameRing,
// server/runtime/recording_control.hpp), so none is lost when this thread is busy.

#include <nlohmann/json.hpp>

#include "server/api/ws_internal.hpp"
#include "server/protocol/protocol.hpp"
#include "server/recording/foxglove_encode.hpp"
#include "server/recording/recorder.hpp"
#include "server/runtime/recording_control.hpp"
#include "server/runtime/runtime.hpp"

namespace safenav::server {

void record_on_wake(WsServer::Impl& im, const std::vector<std::string>& notices) {
  RecordingControl& control = im.runtime.recording();
  if (control.recorder() == nullptr) return;
  recording::Recorder& rec = *control.recorder();
  const std::uint64_t now = recording::unix_now_ns();
  if (control.generation() != im.recorded_generation) {
    // A new recording: RecordingControl::start wrote the map already.
    im.recorded_generation = control.generation();
    im.recorded_map_version = im.runtime.map_version();
  }
  if (im.runtime.map_version() != im.recorded_map_version) {
    if (rec.record_map(im.runtime.map(), now)) im.recorded_map_version = im.runtime.map_version();
  }
  for (const auto& n : notices) {
    const auto m = nlohmann::json::parse(n, nullptr, false);
    if (m.is_discarded() || !m.is_object()) continue;
    const std::string type = m.value("type", "");
    if (type == protocol::type::kEvent) {
      const std::uint64_t ns = im.epoch_ns != 0 && m.contains("t") && m["t"].is_number()
                                   ? recording::frame_time_ns(im.epoch_ns, m["t"].get<double>())
                                   : now;
      rec.record_message(
          recording::Topic::Events,
          recording::log_message(m.value("level", "info"), m.value("message", ""), ns), ns);
    } else if (type == protocol::type::kParams && m.contains("values")) {
      rec.record_message(recording::Topic::Params, recording::params_message(m["values"], now),
                         now);
    }
  }
}

}  // namespace safenav::server
