#pragma once
// A streaming MCAP reader for replay (safenav --replay): walks the data section record by
// record (decompressing zstd chunks), and yields schemas, channels and messages in file order.
// It stops cleanly at the end of the data section or at a truncated record, so a file cut by a
// crash replays up to its last complete chunk. Written from the MCAP specification, like the
// writer; its tests read files of the writer and must agree with @mcap/core.

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace safenav::recording {

struct McapSchema {
  std::uint16_t id{0};
  std::string name, encoding, data;
};
struct McapChannel {
  std::uint16_t id{0}, schema_id{0};
  std::string topic, message_encoding;
};
struct McapMessage {
  std::uint16_t channel_id{0};
  std::uint32_t sequence{0};
  std::uint64_t log_time{0}, publish_time{0};
  std::string data;
};

class McapReader {
 public:
  /// Opens the file and checks the leading magic. Throws std::runtime_error naming the file.
  explicit McapReader(const std::filesystem::path& path);
  ~McapReader();
  McapReader(const McapReader&) = delete;
  McapReader& operator=(const McapReader&) = delete;

  /// The next message in file order (schemas and channels met on the way are collected);
  /// false at the end of the data, or where the file is cut or malformed (see error()).
  bool next(McapMessage* out);

  const std::map<std::uint16_t, McapSchema>& schemas() const { return schemas_; }
  const std::map<std::uint16_t, McapChannel>& channels() const { return channels_; }
  /// Why reading stopped early ("" = clean end of the data section or of a cut file).
  const std::string& error() const { return error_; }
  /// True if the reader met a complete record sequence up to Data End (an intact file).
  bool reached_data_end() const { return data_end_; }

 private:
  bool read_record(std::uint8_t* op, std::string* content);
  /// Handles one record of the data section or of a chunk; messages go to pending_.
  void handle(std::uint8_t op, const std::string& content);

  std::FILE* file_{nullptr};
  std::filesystem::path path_;
  std::map<std::uint16_t, McapSchema> schemas_;
  std::map<std::uint16_t, McapChannel> channels_;
  std::vector<McapMessage> pending_;  ///< messages of the current chunk not yet returned
  std::size_t pending_at_{0};
  std::string error_;
  bool done_{false};
  bool data_end_{false};
};

/// The log times of the first and last message of `path` [ns]: from the summary's Statistics
/// record when the file has one (an intact file: reads only the footer and summary), else by
/// reading every message (a file cut by a crash). False if the file has no message.
bool mcap_time_range(const std::filesystem::path& path, std::uint64_t* start, std::uint64_t* end);

}  // namespace safenav::recording
