#include "server/logging/run_log.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <optional>
#include <stdexcept>
#include <system_error>

namespace safenav::logging {

namespace {

using nlohmann::json;

bool valid_base_name(const std::string& name) {
  return !name.empty() && name.size() <= 64 &&
         std::all_of(name.begin(), name.end(), [](unsigned char c) {
           return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                  c == '_' || c == '.' || c == '-';
         });
}

void validate(const RunLogConfig& c) {
  if (c.directory.empty()) {
    throw std::invalid_argument("run_log.directory is empty: must name a directory");
  }
  if (!valid_base_name(c.base_name)) {
    throw std::invalid_argument("run_log.base_name = '" + c.base_name +
                                "' is invalid: must be 1..64 characters of A-Z a-z 0-9 _ . -");
  }
  if (c.max_file_bytes < 4096) {
    throw std::invalid_argument("run_log.max_file_bytes = " + std::to_string(c.max_file_bytes) +
                                " bytes is invalid: must be >= 4096");
  }
  if (c.keep_files < 1) {
    throw std::invalid_argument("run_log.keep_files = 0 is invalid: must be >= 1");
  }
  if (c.queue_capacity < 1) {
    throw std::invalid_argument("run_log.queue_capacity = 0 records is invalid: must be >= 1");
  }
  if (c.critical_capacity < c.queue_capacity) {
    throw std::invalid_argument(
        "run_log.critical_capacity = " + std::to_string(c.critical_capacity) +
        " records is invalid: must be >= queue_capacity (" + std::to_string(c.queue_capacity) +
        ")");
  }
  if (c.flush_interval.count() <= 0 || c.flush_interval > std::chrono::seconds(1)) {
    throw std::invalid_argument(
        "run_log.flush_interval = " + std::to_string(c.flush_interval.count()) +
        " ms is invalid: must be in (0, 1000] ms (a crash may lose at "
        "most one second)");
  }
}

// The index in "<base>-<index>-<stamp>.jsonl", or nullopt if `name` is not one of our files.
std::optional<std::uint64_t> file_index(const std::string& name, std::string_view base) {
  const std::string prefix = std::string(base) + "-";
  const std::string suffix = ".jsonl";
  if (name.size() <= prefix.size() + suffix.size() || name.compare(0, prefix.size(), prefix) != 0 ||
      name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0) {
    return std::nullopt;
  }
  std::size_t i = prefix.size();
  std::uint64_t index = 0;
  std::size_t digits = 0;
  while (i < name.size() && name[i] >= '0' && name[i] <= '9' && digits < 18) {
    index = index * 10 + static_cast<std::uint64_t>(name[i] - '0');
    ++i;
    ++digits;
  }
  if (digits == 0 || i >= name.size() || name[i] != '-') return std::nullopt;
  return index;
}

std::string compact_utc_stamp(std::chrono::system_clock::time_point t) {
  // 2026-12-14T05:41:50.123Z -> 20261214T054150Z (no ':' so the name is portable).
  const std::string iso = format_utc_iso8601(t);
  std::string out;
  for (std::size_t i = 0; i < 19; ++i) {
    if (iso[i] != '-' && iso[i] != ':') out.push_back(iso[i]);
  }
  return out + "Z";
}

// True if `file` begins a run (its log_start record's reason is not "rotate"). Reads the
// first line only; a file that cannot be read counts as a run of its own.
bool starts_a_run(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::string line;
  if (!std::getline(in, line)) return true;
  const json first = json::parse(line, nullptr, false);
  return first.is_discarded() || !first.is_object() || first.value("reason", "") != "rotate";
}

}  // namespace

std::vector<std::filesystem::path> list_run_log_files(const std::filesystem::path& directory,
                                                      std::string_view base_name) {
  std::vector<std::pair<std::uint64_t, std::filesystem::path>> found;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(directory, ec)) {
    if (!entry.is_regular_file(ec)) continue;
    if (auto index = file_index(entry.path().filename().string(), base_name)) {
      found.emplace_back(*index, entry.path());
    }
  }
  std::sort(found.begin(), found.end());
  std::vector<std::filesystem::path> out;
  for (auto& f : found) out.push_back(std::move(f.second));
  return out;
}

std::vector<json> read_run_log_file(const std::filesystem::path& file) {
  std::vector<json> records;
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) {
    json record = json::parse(line, nullptr, /*allow_exceptions=*/false);
    if (!record.is_discarded()) records.push_back(std::move(record));
  }
  return records;
}

RunLog::RunLog(RunLogConfig config) : config_(std::move(config)) {
  validate(config_);
  std::error_code ec;
  std::filesystem::create_directories(config_.directory, ec);
  if (ec) {
    throw std::runtime_error("run log directory '" + config_.directory.string() +
                             "' cannot be created: " + ec.message());
  }
  open_next_file("start");
  if (config_.start_writer) start();
}

RunLog::~RunLog() {
  start();  // a deferred writer still drains what was queued
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  if (writer_.joinable()) writer_.join();
  const RunLogStats s = stats();
  pending_ = format(Record{0, RecordTime::now(), "log_end",
                           json{{"written", s.written},
                                {"dropped_state", s.dropped_state},
                                {"dropped_critical", s.dropped_critical},
                                {"write_errors", s.write_errors}}});
  write_raw(pending_);
  close_file();
}

void RunLog::start() {
  std::lock_guard lock(mutex_);
  if (started_) return;
  started_ = true;
  writer_ = std::thread([this] { writer_loop(); });
}

bool RunLog::append(std::string_view type, json fields, RecordPriority priority) {
  return append(type, std::move(fields), priority, RecordTime::now());
}

bool RunLog::append(std::string_view type, json fields, RecordPriority priority, RecordTime time) {
  Record record{0, time, std::string(type), std::move(fields)};
  std::lock_guard lock(mutex_);
  const std::size_t waiting = state_queue_.size() + critical_queue_.size();
  if (priority == RecordPriority::state) {
    if (waiting >= config_.queue_capacity) {
      ++stats_.dropped_state;
      if (state_queue_.empty()) return false;  // full of critical records: this one goes
      state_queue_.pop_front();                // otherwise the oldest sample makes room
    }
    record.seq = next_seq_++;
    state_queue_.push_back(std::move(record));
  } else {
    if (critical_queue_.size() >= config_.critical_capacity) {
      ++stats_.dropped_critical;
      return false;
    }
    if (waiting >= config_.queue_capacity && !state_queue_.empty()) {
      state_queue_.pop_front();
      ++stats_.dropped_state;
    }
    record.seq = next_seq_++;
    critical_queue_.push_back(std::move(record));
  }
  ++stats_.appended;
  return true;
}

void RunLog::flush() {
  std::unique_lock lock(mutex_);
  if (!started_) return;
  const std::uint64_t target = ++flush_requested_;
  wake_.notify_all();
  flushed_.wait(lock, [&] { return flush_completed_ >= target || stop_; });
}

RunLogStats RunLog::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

void RunLog::writer_loop() {
  std::unique_lock lock(mutex_);
  for (;;) {
    wake_.wait_for(lock, config_.flush_interval,
                   [&] { return stop_ || flush_requested_ > flush_completed_; });
    std::vector<Record> batch;
    batch.reserve(state_queue_.size() + critical_queue_.size());
    // Both queues are in sequence order; merging them keeps the file in arrival order.
    std::merge(std::make_move_iterator(state_queue_.begin()),
               std::make_move_iterator(state_queue_.end()),
               std::make_move_iterator(critical_queue_.begin()),
               std::make_move_iterator(critical_queue_.end()), std::back_inserter(batch),
               [](const Record& a, const Record& b) { return a.seq < b.seq; });
    state_queue_.clear();
    critical_queue_.clear();
    const std::uint64_t generation = flush_requested_;
    const bool stopping = stop_;
    const std::uint64_t drops = stats_.dropped_state + stats_.dropped_critical;
    const std::uint64_t dropped_state = stats_.dropped_state;
    const std::uint64_t dropped_critical = stats_.dropped_critical;
    lock.unlock();

    if (drops != reported_drops_) {
      // The log says itself where it has gaps.
      batch.push_back(
          Record{0, RecordTime::now(), "log_drops",
                 json{{"dropped_state", dropped_state}, {"dropped_critical", dropped_critical}}});
      reported_drops_ = drops;
    }
    const std::size_t count = batch.size();
    write_batch(batch);
    const auto now = std::chrono::steady_clock::now();
    if (config_.sync_to_disk && fd_ >= 0 && count > 0 &&
        (stopping || now - last_sync_ >= std::chrono::seconds(1))) {
      ::fdatasync(fd_);
      last_sync_ = now;
    }

    lock.lock();
    stats_.written += count;
    flush_completed_ = generation;
    flushed_.notify_all();
    if (stopping && state_queue_.empty() && critical_queue_.empty()) return;
  }
}

void RunLog::write_batch(std::vector<Record>& batch) {
  for (Record& record : batch) write_line(format(record));
  write_raw(pending_);
  pending_.clear();
}

void RunLog::write_line(const std::string& line) {
  if (file_bytes_ + pending_.size() + line.size() > config_.max_file_bytes &&
      file_bytes_ + pending_.size() > 0) {
    write_raw(pending_);
    pending_.clear();
    open_next_file("rotate");
  }
  pending_ += line;
}

void RunLog::write_raw(const std::string& data) {
  if (fd_ < 0 && !data.empty()) {
    std::lock_guard lock(mutex_);
    ++stats_.write_errors;  // no file open (a rotation failed): this chunk is lost, and counted
    return;
  }
  std::size_t done = 0;
  while (done < data.size() && fd_ >= 0) {
    const ssize_t n = ::write(fd_, data.data() + done, data.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      std::lock_guard lock(mutex_);
      ++stats_.write_errors;
      return;  // disk full or I/O error: drop this chunk, keep running, count it
    }
    done += static_cast<std::size_t>(n);
  }
  file_bytes_ += done;
}

std::string RunLog::format(const Record& record) const {
  json line = record.fields.is_object() ? record.fields
              : record.fields.is_null() ? json::object()
                                        : json{{"value", record.fields}};
  if (record.type != "log_start" && record.type != "log_drops" && record.type != "log_end") {
    line["seq"] = record.seq;
  }
  line["t"] = format_utc_iso8601(record.time.utc);
  line["mono"] = monotonic_seconds(record.time.mono);
  line["type"] = record.type;
  // Invalid UTF-8 from a client must not throw here: replace it.
  return line.dump(-1, ' ', false, json::error_handler_t::replace) + "\n";
}

void RunLog::open_next_file(std::string_view reason) {
  std::string previous;
  {
    std::lock_guard lock(mutex_);
    previous = stats_.current_file.filename().string();
  }
  close_file();
  const auto existing = list_run_log_files(config_.directory, config_.base_name);
  std::uint64_t index = file_index_ + 1;
  if (!existing.empty()) {
    index =
        std::max(index, *file_index(existing.back().filename().string(), config_.base_name) + 1);
  }
  const auto now = RecordTime::now();
  std::filesystem::path path;
  for (int attempt = 0; attempt < 1000; ++attempt, ++index) {
    char number[24];
    std::snprintf(number, sizeof number, "%06llu", static_cast<unsigned long long>(index));
    path = config_.directory /
           (config_.base_name + "-" + number + "-" + compact_utc_stamp(now.utc) + ".jsonl");
    // O_EXCL: never open (let alone truncate) a file that already exists.
    fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_APPEND | O_CLOEXEC, 0640);
    if (fd_ >= 0 || errno != EEXIST) break;
  }
  if (fd_ < 0) {
    const std::string why = std::strerror(errno);
    if (reason == "start") {
      throw std::runtime_error("run log file '" + path.string() + "' cannot be created: " + why);
    }
    std::lock_guard lock(mutex_);
    ++stats_.write_errors;
    return;
  }
  file_index_ = index;
  if (reason == "start") run_first_index_ = index;
  file_bytes_ = 0;
  {
    std::lock_guard lock(mutex_);
    stats_.current_file = path;
    ++stats_.files_opened;
  }
  json header{{"file_index", index}, {"reason", reason}, {"pid", ::getpid()}};
  if (!previous.empty()) header["previous_file"] = previous;
  write_raw(format(Record{0, now, "log_start", std::move(header)}));
  apply_retention();
}

void RunLog::close_file() {
  if (fd_ < 0) return;
  if (config_.sync_to_disk) ::fdatasync(fd_);
  ::close(fd_);
  fd_ = -1;
}

void RunLog::apply_retention() {
  const auto files = list_run_log_files(config_.directory, config_.base_name);
  std::filesystem::path current;
  {
    std::lock_guard lock(mutex_);
    current = stats_.current_file;
  }
  // The run in progress: every file from this run's first index on (known by index, not by
  // its first file, which retention may have deleted). Earlier files are split into runs: a
  // run starts with a file whose log_start says "start".
  std::vector<std::vector<std::filesystem::path>> runs;
  std::vector<std::filesystem::path> now_running;
  for (const auto& file : files) {
    const auto index = file_index(file.filename().string(), config_.base_name);
    if (index && *index >= run_first_index_) {
      now_running.push_back(file);
      continue;
    }
    if (runs.empty() || starts_a_run(file)) runs.emplace_back();
    runs.back().push_back(file);
  }
  // Candidates, in deletion order: runs older than the kept ones (oldest file first), then
  // the older files of the run in progress (never the file being written). The last
  // keep_runs earlier runs are not candidates at all.
  std::vector<std::filesystem::path> candidates;
  const std::size_t kept_from =
      runs.size() > config_.keep_runs ? runs.size() - config_.keep_runs : 0;
  for (std::size_t r = 0; r < kept_from; ++r) {
    candidates.insert(candidates.end(), runs[r].begin(), runs[r].end());
  }
  for (const auto& file : now_running) {
    if (file != current) candidates.push_back(file);
  }
  std::size_t count = files.size();
  for (const auto& file : candidates) {
    if (count <= config_.keep_files) break;
    if (file == current) continue;
    std::error_code ec;
    if (std::filesystem::remove(file, ec)) --count;
  }
}

}  // namespace safenav::logging
