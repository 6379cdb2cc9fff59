#pragma once
// An MCAP writer written from the format specification (mcap.dev/spec, major version 0): magic,
// Header, Schema, Channel, Message records inside Chunks (uncompressed or zstd), a Message Index
// per channel after each chunk, then Data End, a summary (Schema, Channel, Statistics, Chunk
// Index groups), Summary Offsets and the Footer. Every CRC is real (chunk, data section,
// summary).
//
// Crash behaviour: bytes reach the kernel only as whole chunks (each followed by its message
// indexes, then fflush), so a process killed at any point leaves a file whose every complete
// chunk a streaming reader recovers; only the open chunk is lost. Callers bound that loss by
// calling close_chunk() on a timer (Recorder: at least every second).
//
// Not thread safe: one thread (the Recorder's) owns a writer.

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace safenav::recording {

enum class Compression { None, Zstd };

struct McapWriterOptions {
  std::string profile;                    ///< Header.profile ("" = none of the well-known ones)
  std::string library{"safenav-mcap 1"};  ///< Header.library
  Compression compression{Compression::Zstd};
  int zstd_level{3};
  /// A chunk is closed when its uncompressed records reach this size [bytes] (and whenever the
  /// caller calls close_chunk()).
  std::size_t chunk_size{1u << 20};
};

struct McapWriterStats {
  std::uint64_t messages{0};
  std::uint64_t chunks{0};
  std::uint64_t bytes{0};         ///< file offset: bytes handed to the file so far
  std::uint64_t write_errors{0};  ///< failed writes; after the first the writer stops writing
};

class McapWriter {
 public:
  McapWriter() = default;
  ~McapWriter();  ///< close()s an open file
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  /// Creates (truncates) `path` and writes the magic and the Header. Throws std::runtime_error
  /// naming the file on failure.
  void open(const std::filesystem::path& path, McapWriterOptions options = {});
  bool is_open() const { return file_ != nullptr; }

  /// Registers a schema (id >= 1, in order of registration); its record goes into the open
  /// chunk, so it precedes the first channel that uses it.
  std::uint16_t add_schema(std::string_view name, std::string_view encoding, std::string_view data);
  /// Registers a channel; schema_id 0 = no schema.
  std::uint16_t add_channel(std::uint16_t schema_id, std::string_view topic,
                            std::string_view message_encoding,
                            const std::map<std::string, std::string>& metadata = {});

  /// Appends one message to the open chunk (closing it first when it is full).
  void write_message(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time,
                     std::uint64_t publish_time, std::string_view data);

  /// Writes the open chunk (if it holds any record) and its message indexes, then flushes the
  /// file to the kernel.
  void close_chunk();
  /// True if the open chunk holds any record (the caller's timer decides when to close it).
  bool chunk_open() const { return !chunk_.records.empty(); }

  /// Closes the open chunk, writes Data End, summary, summary offsets, Footer and magic, and
  /// closes the file. Idempotent.
  void close();

  const McapWriterStats& stats() const { return stats_; }

 private:
  struct SchemaRecord {
    std::uint16_t id;
    std::string name, encoding, data;
  };
  struct ChannelRecord {
    std::uint16_t id, schema_id;
    std::string topic, message_encoding;
    std::map<std::string, std::string> metadata;
  };
  struct ChunkIndex {
    std::uint64_t start_time, end_time, chunk_start, chunk_length;
    std::vector<std::pair<std::uint16_t, std::uint64_t>> index_offsets;
    std::uint64_t index_length;
    std::uint64_t compressed_size, uncompressed_size;
    bool zstd;
  };
  struct OpenChunk {
    std::string records;
    std::uint64_t start_time{0}, end_time{0};
    bool has_messages{false};
    /// channel -> (log_time, offset in records) of each message
    std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> index;
  };

  /// Writes bytes to the file (data-section CRC updated while `in_data_`).
  void emit(std::string_view bytes);
  void fail(const char* what);

  std::FILE* file_{nullptr};
  std::filesystem::path path_;
  McapWriterOptions options_;
  McapWriterStats stats_;
  std::uint32_t data_crc_{0};
  bool in_data_{true};
  std::vector<SchemaRecord> schemas_;
  std::vector<ChannelRecord> channels_;
  std::vector<ChunkIndex> chunk_indexes_;
  std::map<std::uint16_t, std::uint64_t> channel_counts_;
  std::uint64_t first_time_{0}, last_time_{0};
  OpenChunk chunk_;
  std::string scratch_;
  std::string compressed_;
};

}  // namespace safenav::recording
