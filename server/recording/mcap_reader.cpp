#include "server/recording/mcap_reader.hpp"

#include <zstd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string_view>

#include "server/recording/crc32.hpp"

namespace safenav::recording {
namespace {

constexpr std::string_view kMagic{"\x89MCAP0\r\n", 8};
// Records larger than this are refused rather than allocated (a corrupt length field).
constexpr std::uint64_t kMaxRecordBytes = 1ull << 31;

// A bounds-checked little-endian cursor over one record's content.
struct Cursor {
  std::string_view s;
  std::size_t at{0};
  bool ok{true};
  template <class T>
  T uint() {
    T v = 0;
    if (at + sizeof(T) > s.size()) {
      ok = false;
      return 0;
    }
    for (std::size_t i = 0; i < sizeof(T); ++i) {
      v |= static_cast<T>(static_cast<unsigned char>(s[at + i])) << (8 * i);
    }
    at += sizeof(T);
    return v;
  }
  std::string bytes(std::uint64_t n) {
    if (at + n > s.size()) {
      ok = false;
      return {};
    }
    std::string out(s.substr(at, n));
    at += n;
    return out;
  }
  std::string string() { return bytes(uint<std::uint32_t>()); }
};

}  // namespace

McapReader::McapReader(const std::filesystem::path& path) : path_(path) {
  file_ = std::fopen(path.c_str(), "rb");
  if (file_ == nullptr) {
    throw std::runtime_error("cannot open " + path.string() + ": " + std::strerror(errno));
  }
  char magic[8];
  if (std::fread(magic, 1, 8, file_) != 8 || std::string_view(magic, 8) != kMagic) {
    std::fclose(file_);
    file_ = nullptr;
    throw std::runtime_error(path.string() + " is not an MCAP file (no magic)");
  }
}

McapReader::~McapReader() {
  if (file_ != nullptr) std::fclose(file_);
}

bool McapReader::read_record(std::uint8_t* op, std::string* content) {
  unsigned char head[9];
  if (std::fread(head, 1, 9, file_) != 9) return false;  // end of a cut file
  *op = head[0];
  std::uint64_t len = 0;
  for (int i = 0; i < 8; ++i) len |= static_cast<std::uint64_t>(head[1 + i]) << (8 * i);
  if (len > kMaxRecordBytes) {
    error_ = "record of " + std::to_string(len) + " bytes";
    return false;
  }
  content->resize(len);
  return std::fread(content->data(), 1, len, file_) == len;  // short: cut mid-record
}

void McapReader::handle(std::uint8_t op, const std::string& content) {
  Cursor c{content};
  switch (op) {
    case 0x03: {  // Schema
      McapSchema s;
      s.id = c.uint<std::uint16_t>();
      s.name = c.string();
      s.encoding = c.string();
      s.data = c.string();
      if (c.ok && s.id != 0) schemas_[s.id] = std::move(s);
      break;
    }
    case 0x04: {  // Channel
      McapChannel ch;
      ch.id = c.uint<std::uint16_t>();
      ch.schema_id = c.uint<std::uint16_t>();
      ch.topic = c.string();
      ch.message_encoding = c.string();
      if (c.ok) channels_[ch.id] = std::move(ch);
      break;
    }
    case 0x05: {  // Message
      McapMessage m;
      m.channel_id = c.uint<std::uint16_t>();
      m.sequence = c.uint<std::uint32_t>();
      m.log_time = c.uint<std::uint64_t>();
      m.publish_time = c.uint<std::uint64_t>();
      if (c.ok) {
        m.data = content.substr(c.at);
        pending_.push_back(std::move(m));
      }
      break;
    }
    case 0x06: {                // Chunk
      c.uint<std::uint64_t>();  // message start time
      c.uint<std::uint64_t>();  // message end time
      const auto size = c.uint<std::uint64_t>();
      const auto crc = c.uint<std::uint32_t>();
      const std::string compression = c.string();
      const std::string records = c.bytes(c.uint<std::uint64_t>());
      if (!c.ok || size > kMaxRecordBytes) {
        error_ = "malformed chunk";
        done_ = true;
        return;
      }
      std::string plain;
      if (compression.empty()) {
        plain = records;
      } else if (compression == "zstd") {
        plain.resize(size);
        const std::size_t n =
            ZSTD_decompress(plain.data(), plain.size(), records.data(), records.size());
        if (ZSTD_isError(n) != 0 || n != size) {
          error_ = "chunk does not decompress";
          done_ = true;
          return;
        }
      } else {
        error_ = "unsupported chunk compression '" + compression + "'";
        done_ = true;
        return;
      }
      if (crc != 0 && crc32(plain.data(), plain.size()) != crc) {
        error_ = "chunk CRC mismatch";
        done_ = true;
        return;
      }
      Cursor r{plain};
      while (r.at < plain.size()) {
        const auto inner_op = r.uint<std::uint8_t>();
        const std::string inner = r.bytes(r.uint<std::uint64_t>());
        if (!r.ok) {
          error_ = "malformed record inside a chunk";
          done_ = true;
          return;
        }
        handle(inner_op, inner);
      }
      break;
    }
    case 0x0F:  // Data End: the summary follows, nothing more to replay
      data_end_ = true;
      done_ = true;
      break;
    default:  // Header, Message Index, Attachment, Metadata, private records: not replayed
      break;
  }
}

bool McapReader::next(McapMessage* out) {
  while (pending_at_ >= pending_.size()) {
    pending_.clear();
    pending_at_ = 0;
    if (done_ || file_ == nullptr) return false;
    std::uint8_t op = 0;
    std::string content;
    if (!read_record(&op, &content)) {
      done_ = true;
      return false;
    }
    handle(op, content);
  }
  *out = std::move(pending_[pending_at_++]);
  return true;
}

namespace {

// Footer: opcode 0x02, length 20, summary_start u64, summary_offset_start u64, summary_crc u32;
// then the closing magic. Returns false (no summary) for a cut file.
bool statistics_time_range(const std::filesystem::path& path, std::uint64_t* start,
                           std::uint64_t* end) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) return false;
  constexpr long kTail = 9 + 20 + 8;
  std::string tail(kTail, '\0');
  bool found = false;
  if (std::fseek(f, -kTail, SEEK_END) == 0 && std::fread(tail.data(), 1, kTail, f) == kTail &&
      tail.compare(kTail - 8, 8, kMagic) == 0 && static_cast<unsigned char>(tail[0]) == 0x02) {
    Cursor footer{std::string_view(tail).substr(9, 20)};
    const auto summary_start = footer.uint<std::uint64_t>();
    const long file_end = std::ftell(f);
    if (footer.ok && summary_start != 0 && summary_start < static_cast<std::uint64_t>(file_end) &&
        std::fseek(f, static_cast<long>(summary_start), SEEK_SET) == 0) {
      const std::uint64_t summary_bytes = static_cast<std::uint64_t>(file_end) - summary_start;
      std::string summary(summary_bytes, '\0');
      if (summary_bytes < kMaxRecordBytes &&
          std::fread(summary.data(), 1, summary_bytes, f) == summary_bytes) {
        Cursor c{summary};
        while (c.ok && c.at + 9 <= summary.size() && !found) {
          const auto op = c.uint<std::uint8_t>();
          const auto len = c.uint<std::uint64_t>();
          if (!c.ok || c.at + len > summary.size()) break;
          if (op == 0x0B) {  // Statistics
            Cursor st{std::string_view(summary).substr(c.at, len)};
            const auto messages = st.uint<std::uint64_t>();
            st.uint<std::uint16_t>();  // schema_count
            st.uint<std::uint32_t>();  // channel_count
            st.uint<std::uint32_t>();  // attachment_count
            st.uint<std::uint32_t>();  // metadata_count
            st.uint<std::uint32_t>();  // chunk_count
            *start = st.uint<std::uint64_t>();
            *end = st.uint<std::uint64_t>();
            found = st.ok && messages > 0;
          }
          c.at += len;
        }
      }
    }
  }
  std::fclose(f);
  return found;
}

}  // namespace

bool mcap_time_range(const std::filesystem::path& path, std::uint64_t* start, std::uint64_t* end) {
  if (statistics_time_range(path, start, end)) return true;
  McapReader reader(path);
  McapMessage m;
  bool any = false;
  while (reader.next(&m)) {
    if (!any || m.log_time < *start) *start = m.log_time;
    if (!any || m.log_time > *end) *end = m.log_time;
    any = true;
  }
  return any;
}

}  // namespace safenav::recording
