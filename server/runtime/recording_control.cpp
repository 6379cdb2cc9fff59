#include "server/runtime/recording_control.hpp"

#include <spdlog/spdlog.h>

#include <system_error>

#include "server/recording/foxglove_encode.hpp"
#include "server/recording/recorder.hpp"

namespace safenav::server {

using nlohmann::json;
using protocol::ErrorCode;

std::string check_recording_subdir(const std::string& dir) {
  if (dir.empty()) return "";
  if (dir.size() > 100) return "dir is too long: at most 100 characters";
  int parts = 0;
  std::size_t begin = 0;
  while (begin <= dir.size()) {
    const std::size_t end = std::min(dir.find('/', begin), dir.size());
    const std::string part = dir.substr(begin, end - begin);
    if (part.empty() || part == "." || part == "..") {
      return "dir '" + dir +
             "' is invalid: give a folder name relative to the recording folder (no '..', no "
             "leading or doubled '/')";
    }
    for (const char c : part) {
      const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                      c == '.' || c == '_' || c == '-';
      if (!ok) return "dir '" + dir + "' is invalid: use only letters, digits, '.', '_', '-', '/'";
    }
    if (++parts > 3) return "dir '" + dir + "' is invalid: at most 3 levels";
    begin = end + 1;
  }
  return "";
}

RecordingControl::RecordingControl(std::filesystem::path root, FrameRing& ring)
    : root_(std::move(root)), ring_(ring) {}

RecordingControl::~RecordingControl() { (void)stop(); }

json RecordingControl::counts() const {
  const auto st = recorder_->stats();
  return {{"file", recorder_->file().filename().string()},
          {"bytes", st.bytes},
          {"messages", st.messages},
          {"frames", st.frames},
          // Lost on the way: the control loop's ring was full, or the recorder's queue.
          {"dropped", st.dropped + ring_.dropped()}};
}

Reply RecordingControl::start(const std::string& dir, std::shared_ptr<const maps::OccupancyMap> map,
                              std::uint64_t epoch_ns) {
  if (recorder_) {
    return Reply::refused(ErrorCode::Busy, "already recording to " +
                                               recorder_->file().filename().string() +
                                               ": stop that recording first (record_stop)");
  }
  if (const std::string why = check_recording_subdir(dir); !why.empty()) {
    return Reply::refused(ErrorCode::InvalidField, why);
  }
  const std::filesystem::path folder = dir.empty() ? root_ : root_ / dir;
  std::error_code ec;
  std::filesystem::create_directories(folder, ec);
  if (ec) {
    return Reply::refused(ErrorCode::Unavailable, "cannot create the recording folder " +
                                                      folder.string() + ": " + ec.message());
  }
  recording::RecorderConfig config;
  config.file = recording::recording_file_in(folder);
  config.frame_source = [ring = &ring_](TelemetryFrame* out) { return ring->pop(out); };
  config.frame_epoch_ns = epoch_ns;
  try {
    recorder_ = std::make_unique<recording::Recorder>(config);
  } catch (const std::exception& e) {
    return Reply::refused(ErrorCode::Unavailable, std::string("cannot record: ") + e.what());
  }
  ++generation_;
  if (map) recorder_->record_map(std::move(map), recording::unix_now_ns());
  ring_.enable();  // after the recorder exists: its thread is the ring's one consumer
  spdlog::info("recording to {}", recorder_->file().string());
  return Reply::accepted({{"recording", true},
                          {"file", recorder_->file().filename().string()},
                          {"path", recorder_->file().string()}});
}

Reply RecordingControl::stop() {
  if (!recorder_) return Reply::refused(ErrorCode::InvalidField, "not recording");
  ring_.disable();
  recorder_->stop();  // drains the ring and the queue, writes summary and footer
  json result = counts();
  result["path"] = recorder_->file().string();
  result["recording"] = false;
  const auto st = recorder_->stats();
  spdlog::info(
      "recorded {} messages in {} chunks ({} bytes) to {}; {} dropped, {} write errors ({} "
      "frames)",
      st.messages, st.chunks, st.bytes, recorder_->file().string(),
      result["dropped"].get<std::uint64_t>(), st.write_errors, st.frames);
  last_ = counts();
  recorder_.reset();
  return Reply::accepted(std::move(result));
}

json RecordingControl::status() const {
  json s = recorder_ ? counts() : (last_.is_null() ? json::object() : last_);
  s["active"] = recorder_ != nullptr;
  return s;
}

}  // namespace safenav::server
