#include "server/recording/mcap_writer.hpp"

#include <zstd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "server/recording/crc32.hpp"

namespace safenav::recording {
namespace {

// Opcodes of the specification's records.
enum Op : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kStatistics = 0x0B,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};
constexpr std::string_view kMagic{"\x89MCAP0\r\n", 8};

// Little-endian serialisation into a byte string, as the specification's "Serialization".
void put_u8(std::string* out, std::uint8_t v) { out->push_back(static_cast<char>(v)); }
void put_u16(std::string* out, std::uint16_t v) {
  for (int i = 0; i < 2; ++i) out->push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}
void put_u32(std::string* out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out->push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}
void put_u64(std::string* out, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out->push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}
void put_string(std::string* out, std::string_view s) {
  put_u32(out, static_cast<std::uint32_t>(s.size()));
  out->append(s);
}
// <opcode><u64 content length><content>
void put_record(std::string* out, std::uint8_t op, std::string_view content) {
  put_u8(out, op);
  put_u64(out, content.size());
  out->append(content);
}

std::string schema_content(std::uint16_t id, std::string_view name, std::string_view encoding,
                           std::string_view data) {
  std::string c;
  put_u16(&c, id);
  put_string(&c, name);
  put_string(&c, encoding);
  put_string(&c, data);  // uint32 length-prefixed bytes: the same layout as a string
  return c;
}

std::string channel_content(std::uint16_t id, std::uint16_t schema_id, std::string_view topic,
                            std::string_view encoding,
                            const std::map<std::string, std::string>& metadata) {
  std::string c;
  put_u16(&c, id);
  put_u16(&c, schema_id);
  put_string(&c, topic);
  put_string(&c, encoding);
  std::string map;
  for (const auto& [k, v] : metadata) {
    put_string(&map, k);
    put_string(&map, v);
  }
  put_string(&c, map);  // Map<string, string>: u32 byte length, then the pairs
  return c;
}

}  // namespace

McapWriter::~McapWriter() { close(); }

void McapWriter::open(const std::filesystem::path& path, McapWriterOptions options) {
  close();
  file_ = std::fopen(path.c_str(), "wb");
  if (file_ == nullptr) {
    throw std::runtime_error("cannot create " + path.string() + ": " + std::strerror(errno));
  }
  path_ = path;
  options_ = std::move(options);
  stats_ = {};
  data_crc_ = kCrc32Init;
  in_data_ = true;
  schemas_.clear();
  channels_.clear();
  chunk_indexes_.clear();
  channel_counts_.clear();
  first_time_ = last_time_ = 0;
  chunk_ = {};
  std::string head(kMagic);
  std::string header;
  put_string(&header, options_.profile);
  put_string(&header, options_.library);
  put_record(&head, kHeader, header);
  emit(head);
  std::fflush(file_);
}

void McapWriter::emit(std::string_view bytes) {
  if (file_ == nullptr || stats_.write_errors != 0) return;
  if (std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size()) {
    fail("write");
    return;
  }
  if (in_data_) data_crc_ = crc32_update(data_crc_, bytes.data(), bytes.size());
  stats_.bytes += bytes.size();
}

void McapWriter::fail(const char* what) {
  // A full disk must not take the process down: count it and stop writing (the part already
  // written stays readable up to its last complete chunk).
  ++stats_.write_errors;
  (void)what;
}

std::uint16_t McapWriter::add_schema(std::string_view name, std::string_view encoding,
                                     std::string_view data) {
  const auto id = static_cast<std::uint16_t>(schemas_.size() + 1);
  schemas_.push_back({id, std::string(name), std::string(encoding), std::string(data)});
  put_record(&chunk_.records, kSchema, schema_content(id, name, encoding, data));
  return id;
}

std::uint16_t McapWriter::add_channel(std::uint16_t schema_id, std::string_view topic,
                                      std::string_view message_encoding,
                                      const std::map<std::string, std::string>& metadata) {
  const auto id = static_cast<std::uint16_t>(channels_.size() + 1);
  channels_.push_back({id, schema_id, std::string(topic), std::string(message_encoding), metadata});
  put_record(&chunk_.records, kChannel,
             channel_content(id, schema_id, topic, message_encoding, metadata));
  return id;
}

void McapWriter::write_message(std::uint16_t channel_id, std::uint32_t sequence,
                               std::uint64_t log_time, std::uint64_t publish_time,
                               std::string_view data) {
  if (file_ == nullptr) return;
  if (chunk_.records.size() + data.size() > options_.chunk_size && chunk_.has_messages) {
    close_chunk();
  }
  OpenChunk& c = chunk_;
  c.index[channel_id].emplace_back(log_time, c.records.size());
  put_u8(&c.records, kMessage);
  put_u64(&c.records, 2 + 4 + 8 + 8 + data.size());
  put_u16(&c.records, channel_id);
  put_u32(&c.records, sequence);
  put_u64(&c.records, log_time);
  put_u64(&c.records, publish_time);
  c.records.append(data);
  if (!c.has_messages || log_time < c.start_time) c.start_time = log_time;
  if (!c.has_messages || log_time > c.end_time) c.end_time = log_time;
  if (stats_.messages == 0 || log_time < first_time_) first_time_ = log_time;
  if (stats_.messages == 0 || log_time > last_time_) last_time_ = log_time;
  c.has_messages = true;
  ++channel_counts_[channel_id];
  ++stats_.messages;
}

void McapWriter::close_chunk() {
  if (file_ == nullptr || chunk_.records.empty()) return;
  OpenChunk& c = chunk_;
  std::string_view payload = c.records;
  std::string_view compression;
  if (options_.compression == Compression::Zstd) {
    compressed_.resize(ZSTD_compressBound(c.records.size()));
    const std::size_t n = ZSTD_compress(compressed_.data(), compressed_.size(), c.records.data(),
                                        c.records.size(), options_.zstd_level);
    if (ZSTD_isError(n) == 0) {
      compressed_.resize(n);
      payload = compressed_;
      compression = "zstd";
    }
  }
  ChunkIndex ci{};
  ci.zstd = !compression.empty();
  ci.start_time = c.has_messages ? c.start_time : 0;
  ci.end_time = c.has_messages ? c.end_time : 0;
  ci.chunk_start = stats_.bytes;
  ci.compressed_size = payload.size();
  ci.uncompressed_size = c.records.size();

  scratch_.clear();
  std::string content;
  put_u64(&content, ci.start_time);
  put_u64(&content, ci.end_time);
  put_u64(&content, c.records.size());
  put_u32(&content, crc32(c.records.data(), c.records.size()));
  put_string(&content, compression);
  put_u64(&content, payload.size());  // records: uint64 length-prefixed bytes
  content.append(payload);
  put_record(&scratch_, kChunk, content);
  ci.chunk_length = scratch_.size();

  // One Message Index per channel with messages in this chunk, right after it.
  std::uint64_t offset = ci.chunk_start + scratch_.size();
  const std::size_t indexes_begin = scratch_.size();
  for (const auto& [channel, entries] : c.index) {
    std::string idx;
    put_u16(&idx, channel);
    put_u32(&idx, static_cast<std::uint32_t>(entries.size() * 16));
    for (const auto& [time, at] : entries) {
      put_u64(&idx, time);
      put_u64(&idx, at);
    }
    ci.index_offsets.emplace_back(channel, offset);
    const std::size_t before = scratch_.size();
    put_record(&scratch_, kMessageIndex, idx);
    offset += scratch_.size() - before;
  }
  ci.index_length = scratch_.size() - indexes_begin;

  const std::uint64_t errors_before = stats_.write_errors;
  emit(scratch_);
  if (std::fflush(file_) != 0) fail("flush");
  if (stats_.write_errors == errors_before) {
    chunk_indexes_.push_back(std::move(ci));
    ++stats_.chunks;
  }
  chunk_ = {};
}

void McapWriter::close() {
  if (file_ == nullptr) return;
  close_chunk();
  {
    std::string end;
    std::string content;
    put_u32(&content, crc32_final(data_crc_));
    put_record(&end, kDataEnd, content);
    emit(end);
  }
  in_data_ = false;

  // Summary: grouped by opcode, each group located by a Summary Offset record.
  const std::uint64_t summary_start = stats_.bytes;
  std::string summary;
  struct Group {
    std::uint8_t op;
    std::uint64_t start, length;
  };
  std::vector<Group> groups;
  auto group = [&](std::uint8_t op, const auto& fill) {
    const std::size_t before = summary.size();
    fill();
    if (summary.size() != before) {
      groups.push_back({op, summary_start + before, summary.size() - before});
    }
  };
  group(kSchema, [&] {
    for (const auto& s : schemas_)
      put_record(&summary, kSchema, schema_content(s.id, s.name, s.encoding, s.data));
  });
  group(kChannel, [&] {
    for (const auto& ch : channels_)
      put_record(&summary, kChannel,
                 channel_content(ch.id, ch.schema_id, ch.topic, ch.message_encoding, ch.metadata));
  });
  group(kStatistics, [&] {
    std::string st;
    put_u64(&st, stats_.messages);
    put_u16(&st, static_cast<std::uint16_t>(schemas_.size()));
    put_u32(&st, static_cast<std::uint32_t>(channels_.size()));
    put_u32(&st, 0);  // attachments
    put_u32(&st, 0);  // metadata
    put_u32(&st, static_cast<std::uint32_t>(chunk_indexes_.size()));
    put_u64(&st, stats_.messages != 0 ? first_time_ : 0);
    put_u64(&st, stats_.messages != 0 ? last_time_ : 0);
    std::string counts;
    for (const auto& [channel, n] : channel_counts_) {
      put_u16(&counts, channel);
      put_u64(&counts, n);
    }
    put_string(&st, counts);
    put_record(&summary, kStatistics, st);
  });
  group(kChunkIndex, [&] {
    for (const auto& ci : chunk_indexes_) {
      std::string r;
      put_u64(&r, ci.start_time);
      put_u64(&r, ci.end_time);
      put_u64(&r, ci.chunk_start);
      put_u64(&r, ci.chunk_length);
      std::string offsets;
      for (const auto& [channel, at] : ci.index_offsets) {
        put_u16(&offsets, channel);
        put_u64(&offsets, at);
      }
      put_string(&r, offsets);
      put_u64(&r, ci.index_length);
      put_string(&r, ci.zstd ? "zstd" : "");
      put_u64(&r, ci.compressed_size);
      put_u64(&r, ci.uncompressed_size);
      put_record(&summary, kChunkIndex, r);
    }
  });
  const std::uint64_t summary_offset_start = summary_start + summary.size();
  for (const auto& g : groups) {
    std::string r;
    put_u8(&r, g.op);
    put_u64(&r, g.start);
    put_u64(&r, g.length);
    put_record(&summary, kSummaryOffset, r);
  }
  // Footer: its CRC covers the summary, the summary offsets and the footer up to this field.
  put_u8(&summary, kFooter);
  put_u64(&summary, 8 + 8 + 4);
  put_u64(&summary, summary_start);
  put_u64(&summary, summary_offset_start);
  put_u32(&summary, crc32(summary.data(), summary.size()));
  summary.append(kMagic);
  emit(summary);
  if (std::fclose(file_) != 0) fail("close");
  file_ = nullptr;
}

}  // namespace safenav::recording
