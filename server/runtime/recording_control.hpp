#pragma once
// Starting and stopping the MCAP recording of a live run (the record_start / record_stop ops
// and --record). The control loop hands every cycle's frame to the recorder through a
// FrameRing (no waiting, no allocation on the control thread); the recorder's own thread
// drains it, so the recording has one frame per control cycle, whatever the network thread is
// doing. Events, parameter changes, commands and the map still come from the lws thread
// (recording_tap.cpp, the Runtime's audit hook).
//
// Where files go: a remote operator must not choose where the server writes, so a recording is
// always created in the configured folder (--record DIR, else `recordings/` in the working
// directory), optionally in a sub-folder named by the request (plain names only, no "..").
//
// lws thread only (start, stop, status, recorder), except the ring, which is the control
// thread's producer side.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "server/nav/frame_ring.hpp"
#include "server/runtime/runtime.hpp"

namespace safenav::maps {
class OccupancyMap;
}
namespace safenav::recording {
class Recorder;
}

namespace safenav::server {

/// Checks a record_start "dir": "" (the folder itself) or 1..3 '/'-separated names of
/// [A-Za-z0-9._-] (not "." or ".."), at most 100 characters. Returns "" or why not.
std::string check_recording_subdir(const std::string& dir);

class RecordingControl {
 public:
  /// `root`: where recordings go; `ring`: the control loop's feed (outlives this).
  RecordingControl(std::filesystem::path root, FrameRing& ring);
  ~RecordingControl();
  RecordingControl(const RecordingControl&) = delete;
  RecordingControl& operator=(const RecordingControl&) = delete;

  /// Starts a new recording in root/dir (see check_recording_subdir); `map` is written first.
  /// `epoch_ns`: Unix time of frame time 0. Refused while one runs, on a bad dir, or when the
  /// file cannot be created. The answer names the file.
  Reply start(const std::string& dir, std::shared_ptr<const maps::OccupancyMap> map,
              std::uint64_t epoch_ns);
  /// Stops the running recording: its queue is written, then the summary and footer (the
  /// lws thread waits for that, typically milliseconds). The answer names the file and counts.
  Reply stop();

  /// {"active", "file", "bytes", "messages", "frames", "dropped"} of the running or last
  /// recording ("file": its name, without the folder).
  nlohmann::json status() const;
  /// The running recorder, or null.
  recording::Recorder* recorder() const { return recorder_.get(); }
  /// Bumped by every start(): taps that remember what they sent know when to resend the map.
  std::uint64_t generation() const { return generation_; }
  const std::filesystem::path& root() const { return root_; }

 private:
  nlohmann::json counts() const;

  std::filesystem::path root_;
  FrameRing& ring_;
  std::unique_ptr<recording::Recorder> recorder_;
  std::uint64_t generation_{0};
  nlohmann::json last_ = nullptr;  ///< counts of the last stopped recording
};

}  // namespace safenav::server
