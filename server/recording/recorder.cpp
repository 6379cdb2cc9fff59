#include "server/recording/recorder.hpp"

#include <ctime>
#include <map>
#include <stdexcept>
#include <system_error>

#include "maps/clearance_map.hpp"
#include "server/recording/foxglove_encode.hpp"

namespace safenav::recording {

std::filesystem::path recording_file_in(const std::filesystem::path& dir) {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char name[64];
  std::strftime(name, sizeof name, "safenav-%Y%m%d-%H%M%S.mcap", &utc);
  std::filesystem::path p = dir / name;
  // Two recordings started within the same second (a quick restart) must not overwrite.
  for (int i = 2; std::filesystem::exists(p); ++i) {
    std::strftime(name, sizeof name, "safenav-%Y%m%d-%H%M%S", &utc);
    p = dir / (std::string(name) + "-" + std::to_string(i) + ".mcap");
  }
  return p;
}

Recorder::Recorder(RecorderConfig config) : config_(std::move(config)) {
  std::error_code ec;
  if (config_.file.has_parent_path())
    std::filesystem::create_directories(config_.file.parent_path(), ec);
  McapWriterOptions options;
  options.compression = config_.compression;
  writer_.open(config_.file, options);
  std::map<std::string, std::uint16_t> schema_ids;
  for (const auto& t : topics()) {
    auto [it, fresh] = schema_ids.emplace(t.schema_name, 0);
    if (fresh) it->second = writer_.add_schema(t.schema_name, "jsonschema", schema_of(t.topic));
    channel_[static_cast<std::size_t>(t.topic)] = writer_.add_channel(it->second, t.name, "json");
  }
  writer_.close_chunk();  // schemas and channels reach the file before the first message
  if (config_.frame_source) source_frame_ = std::make_unique<server::TelemetryFrame>();
  thread_ = std::jthread([this](std::stop_token st) { run(st); });
}

Recorder::~Recorder() { stop(); }

bool Recorder::push(Item item) {
  {
    std::unique_lock lock(mutex_);
    if (!config_.drop_when_full) {
      room_.wait(lock, [&] { return stopped_ || queue_.size() < config_.queue_capacity; });
    }
    if (stopped_) return false;
    if (queue_.size() >= config_.queue_capacity) {
      ++stats_.dropped;
      return false;
    }
    queue_.push_back(std::move(item));
    ++stats_.accepted;
  }
  wake_.notify_one();
  return true;
}

bool Recorder::record_frame(const server::TelemetryFrame& frame, std::uint64_t stamp_ns) {
  Item item;
  item.stamp_ns = stamp_ns;
  item.frame = std::make_unique<server::TelemetryFrame>(frame);
  return push(std::move(item));
}

bool Recorder::record_map(std::shared_ptr<const maps::OccupancyMap> map, std::uint64_t stamp_ns) {
  if (!map) return false;
  Item item;
  item.topic = Topic::Map;
  item.stamp_ns = stamp_ns;
  item.map = std::move(map);
  return push(std::move(item));
}

bool Recorder::record_message(Topic topic, nlohmann::json message, std::uint64_t stamp_ns) {
  Item item;
  item.topic = topic;
  item.stamp_ns = stamp_ns;
  item.message = std::move(message);
  return push(std::move(item));
}

void Recorder::write_json(Topic topic, const nlohmann::json& message, std::uint64_t stamp_ns) {
  const auto i = static_cast<std::size_t>(topic);
  // Non-finite numbers become null rather than aborting the dump; bad UTF-8 is replaced.
  const std::string data = message.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  writer_.write_message(channel_[i], sequence_[i]++, stamp_ns, stamp_ns, data);
}

void Recorder::write_frame(const server::TelemetryFrame& f, std::uint64_t ns) {
  if (f.scan_seq != 0 && f.scan_seq != last_scan_seq_) {
    write_json(Topic::Scan, scan_message(f, ns), ns);
    last_scan_seq_ = f.scan_seq;
  }
  write_json(Topic::Tf, tf_message(f, ns), ns);
  write_json(Topic::RobotPose, robot_pose_message(f, ns), ns);
  if (f.has_goal) write_json(Topic::Goal, goal_message(f, ns), ns);
  write_json(Topic::Scene, scene_message(f, ns), ns);
  write_json(Topic::Controller, controller_message(f, ns), ns);
  ++frames_written_;
}

void Recorder::drain_frame_source() {
  if (!source_frame_) return;
  while (config_.frame_source(source_frame_.get())) {
    const server::TelemetryFrame& f = *source_frame_;
    if (config_.frame_epoch_ns == 0) config_.frame_epoch_ns = unix_now_ns() - frame_time_ns(0, f.t);
    write_frame(f, frame_time_ns(config_.frame_epoch_ns, f.t));
  }
}

void Recorder::write(const Item& item) {
  if (item.frame) {
    write_frame(*item.frame, item.stamp_ns);
  } else if (item.map) {
    write_json(Topic::Map, grid_message(*item.map, item.stamp_ns), item.stamp_ns);
    // The clearance field depends on the map only: computed here, on the writer's thread.
    write_json(Topic::Clearance,
               clearance_grid_message(maps::ClearanceMap(*item.map), item.stamp_ns), item.stamp_ns);
  } else {
    write_json(item.topic, item.message, item.stamp_ns);
  }
}

void Recorder::run(std::stop_token stop) {
  using Clock = std::chrono::steady_clock;
  auto last_close = Clock::now();
  std::deque<Item> batch;
  // A frame source is polled: at 40 Hz a 20 ms poll keeps its ring nearly empty.
  const auto poll = config_.frame_source
                        ? std::min<std::chrono::milliseconds>(config_.chunk_period / 5,
                                                              std::chrono::milliseconds(20))
                        : config_.chunk_period / 5;
  for (;;) {
    bool stopping = false;
    {
      std::unique_lock lock(mutex_);
      wake_.wait_for(lock, stop, poll, [&] { return !queue_.empty(); });
      batch.swap(queue_);
      stopping = stop.stop_requested();
    }
    room_.notify_all();
    for (const Item& item : batch) write(item);
    batch.clear();
    drain_frame_source();
    const auto now = Clock::now();
    if (now - last_close >= config_.chunk_period) {
      writer_.close_chunk();
      last_close = now;
    }
    {
      std::lock_guard lock(mutex_);
      stats_.messages = writer_.stats().messages;
      stats_.frames = frames_written_;
      stats_.chunks = writer_.stats().chunks;
      stats_.bytes = writer_.stats().bytes;
      stats_.write_errors = writer_.stats().write_errors;
      if (stopping && queue_.empty()) break;
    }
  }
  writer_.close();
  std::lock_guard lock(mutex_);
  stats_.messages = writer_.stats().messages;
  stats_.frames = frames_written_;
  stats_.chunks = writer_.stats().chunks;
  stats_.bytes = writer_.stats().bytes;
  stats_.write_errors = writer_.stats().write_errors;
}

void Recorder::stop() {
  {
    std::lock_guard lock(mutex_);
    if (stopped_) return;
    stopped_ = true;
  }
  room_.notify_all();
  if (thread_.joinable()) {
    thread_.request_stop();
    thread_.join();
  }
}

RecorderStats Recorder::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

}  // namespace safenav::recording
