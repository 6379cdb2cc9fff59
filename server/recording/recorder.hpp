#pragma once
// MCAP recording of a run, off the control thread. Producers (the lws thread of safenav, the
// offline mission loop) hand over a copy of each telemetry frame and each event, command and
// parameter change; the recorder's own thread encodes them into the Foxglove topics
// (foxglove_encode.hpp) and writes them with the McapWriter.
//
// Never blocks a producer for longer than a queue push: the queue is bounded (a full queue
// drops the item and counts it) and its mutex is held by the writer thread only to swap the
// queue out. Chunks are closed at least every `chunk_period` (default 0.5 s), so a crash loses
// at most that plus the queue's last few milliseconds; stop() or the destructor writes the
// summary and footer.

#include <array>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "server/protocol/telemetry.hpp"
#include "server/recording/foxglove_schemas.hpp"
#include "server/recording/mcap_writer.hpp"

namespace safenav::maps {
class OccupancyMap;
}

namespace safenav::recording {

struct RecorderConfig {
  std::filesystem::path file;  ///< the .mcap file to create
  Compression compression{Compression::Zstd};
  std::chrono::milliseconds chunk_period{500};  ///< a chunk is closed at least this often
  std::size_t queue_capacity{512};              ///< items waiting for the writer thread
  /// true (live): a full queue drops the item. false (offline missions, which run faster than
  /// real time and have no loop to protect): the producer waits for room, so nothing is lost.
  bool drop_when_full{true};
  /// Optional: polled by the writer thread (at least every 20 ms) for every control cycle's
  /// frame, e.g. a FrameRing's pop. Frames from here need no record_frame() call: the control
  /// loop hands them over itself, one per cycle, without the network thread in between.
  std::function<bool(server::TelemetryFrame*)> frame_source;
  /// Unix time [ns] of frame time 0 for frame_source frames; 0 = fixed at the first frame.
  std::uint64_t frame_epoch_ns{0};
};

struct RecorderStats {
  std::uint64_t accepted{0};  ///< items queued
  std::uint64_t frames{0};    ///< telemetry frames written (each: /tf, /robot_pose, ...)
  std::uint64_t dropped{0};   ///< items refused: the queue was full
  std::uint64_t messages{0};  ///< MCAP messages written
  std::uint64_t chunks{0};
  std::uint64_t bytes{0};
  std::uint64_t write_errors{0};
};

/// A name for a new recording in `dir`: "safenav-YYYYmmdd-HHMMSS.mcap" (UTC).
std::filesystem::path recording_file_in(const std::filesystem::path& dir);

class Recorder {
 public:
  /// Creates the file (and its folder) and starts the writer thread. Throws std::runtime_error.
  explicit Recorder(RecorderConfig config);
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  // Any thread (one producer at a time per call site is enough; pushes are serialised).
  /// A control-loop frame: /scan (new scans only), /tf, /robot_pose, /goal, /scene, /controller.
  bool record_frame(const server::TelemetryFrame& frame, std::uint64_t stamp_ns);
  /// The map (at start and whenever it changes): /map and its clearance field /clearance.
  bool record_map(std::shared_ptr<const maps::OccupancyMap> map, std::uint64_t stamp_ns);
  /// An already encoded message of a JSON topic (/events, /commands, /params).
  bool record_message(Topic topic, nlohmann::json message, std::uint64_t stamp_ns);

  /// Writes what is queued, the summary and the footer; joins the thread. Idempotent.
  void stop();

  RecorderStats stats() const;
  const std::filesystem::path& file() const { return config_.file; }

 private:
  struct Item {
    Topic topic{Topic::Events};
    std::uint64_t stamp_ns{0};
    std::unique_ptr<server::TelemetryFrame> frame;
    std::shared_ptr<const maps::OccupancyMap> map;
    nlohmann::json message;
  };
  bool push(Item item);
  void run(std::stop_token stop);
  void write(const Item& item);
  void write_frame(const server::TelemetryFrame& f, std::uint64_t ns);
  void drain_frame_source();
  void write_json(Topic topic, const nlohmann::json& message, std::uint64_t stamp_ns);

  RecorderConfig config_;
  McapWriter writer_;  // the writer thread's, after the constructor
  std::array<std::uint16_t, kTopicCount> channel_{};
  std::array<std::uint32_t, kTopicCount> sequence_{};
  std::uint64_t last_scan_seq_{0};
  std::uint64_t frames_written_{0};
  std::unique_ptr<server::TelemetryFrame> source_frame_;  ///< frame_source's scratch frame

  mutable std::mutex mutex_;
  std::condition_variable_any wake_;
  std::condition_variable room_;  ///< drop_when_full = false: the queue has room again
  std::deque<Item> queue_;
  RecorderStats stats_;  // under mutex_
  bool stopped_{false};
  std::jthread thread_;
};

}  // namespace safenav::recording
