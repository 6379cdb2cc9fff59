#pragma once
// The run log: one JSON object per line (commands, events, audit records, sampled state), written
// by its own thread so no producer ever waits for the disk.
//
// Guarantees (see docs/safety.md for the assumptions):
//  - append() takes a mutex only for O(1) queue operations (the writer holds it only to swap
//    queues), never during I/O; it does allocate, so call it from the network/worker threads,
//    not from inside the control step;
//  - the queue is bounded; when full, the oldest *state* records are dropped first; commands,
//    events and audit records are dropped only beyond a much larger hard bound (a disk stalled
//    for minutes), and every drop is counted and reported in the log itself ("log_drops");
//  - everything appended is written to the file (write(2), so it survives a crash of this
//    process) within flush_interval (<= 1 s) and synced to the disk (fdatasync) at least once a
//    second, so a crash loses at most the last second;
//  - files rotate by size, the newest keep_files are kept, except that the last keep_runs earlier
//    runs are never deleted (a flood in this run deletes this run's older files); every start
//    opens a new file with the next index (O_EXCL), so nothing old is ever overwritten.
//
// Line format: {"seq":N,"t":"<UTC ISO-8601>","mono":<steady s>,"type":"<type>", ...fields}.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "server/logging/iso_time.hpp"

namespace safenav::logging {

/// How precious a record is when the queue is full.
enum class RecordPriority {
  state,     ///< periodic samples: dropped first
  critical,  ///< commands, events, audit: never dropped below the hard bound
};

/// Where and how the run log writes.
struct RunLogConfig {
  std::filesystem::path directory;        ///< created if missing
  std::string base_name{"run"};           ///< files are <base>-<index>-<UTC>.jsonl
  std::size_t max_file_bytes{64u << 20};  ///< rotate before a file exceeds this [bytes]
  std::size_t keep_files{20};             ///< newest files kept (this run's and older runs')
  /// Earlier runs retention never deletes: the last keep_runs runs before this one are kept
  /// whole (and this run's current file). To stay within keep_files the runs before those go
  /// first, then this run's own older files; so one client flooding this run can never wipe
  /// the runs before it (issue #16). The files of the kept runs may exceed keep_files.
  std::size_t keep_runs{3};
  std::size_t queue_capacity{8192};      ///< records waiting; beyond it state is dropped
  std::size_t critical_capacity{65536};  ///< hard bound for critical records waiting
  std::chrono::milliseconds flush_interval{std::chrono::milliseconds(200)};  ///< <= 1 s
  bool sync_to_disk{true};  ///< fdatasync once a second (power-loss bound)
  bool start_writer{true};  ///< false: queue only until start() (tests)
};

/// Counters, for health reports and tests.
struct RunLogStats {
  std::uint64_t appended{0};          ///< records accepted into the queue
  std::uint64_t written{0};           ///< records written to a file
  std::uint64_t dropped_state{0};     ///< state records dropped on overflow
  std::uint64_t dropped_critical{0};  ///< critical records dropped beyond the hard bound
  std::uint64_t write_errors{0};      ///< failed writes (disk full, I/O error)
  std::uint64_t files_opened{0};
  std::filesystem::path current_file;
};

/// The JSON-lines run log. Thread-safe: any number of producers may append concurrently.
class RunLog {
 public:
  /// Creates the directory if needed, opens a new file and starts the writer thread. Throws
  /// std::invalid_argument for a bad config, std::runtime_error if the file cannot be created.
  explicit RunLog(RunLogConfig config);
  /// Drains the queue, writes a "log_end" record, closes the file.
  ~RunLog();
  RunLog(const RunLog&) = delete;
  RunLog& operator=(const RunLog&) = delete;

  /// Queues a record; `fields` should be an object (anything else is stored under "value").
  /// Returns false if the record was dropped (queue full). Never waits for I/O.
  bool append(std::string_view type, nlohmann::json fields,
              RecordPriority priority = RecordPriority::critical);
  /// As append(), with time stamps taken by the caller (e.g. when a command arrived).
  bool append(std::string_view type, nlohmann::json fields, RecordPriority priority,
              RecordTime time);

  /// Starts the writer if the config deferred it; no-op otherwise.
  void start();
  /// Blocks until everything appended before the call is written (tests, shutdown).
  void flush();

  RunLogStats stats() const;
  const RunLogConfig& config() const { return config_; }

 private:
  struct Record {
    std::uint64_t seq;
    RecordTime time;
    std::string type;
    nlohmann::json fields;
  };

  void writer_loop();
  void write_batch(std::vector<Record>& batch);
  void write_line(const std::string& line);
  void open_next_file(std::string_view reason);
  void close_file();
  void apply_retention();
  void write_raw(const std::string& data);
  std::string format(const Record& record) const;

  const RunLogConfig config_;

  mutable std::mutex mutex_;  // guards the queues, counters, flush generation and stop_
  std::condition_variable wake_;
  std::condition_variable flushed_;
  std::deque<Record> state_queue_;
  std::deque<Record> critical_queue_;
  std::uint64_t next_seq_{0};
  std::uint64_t flush_requested_{0};
  std::uint64_t flush_completed_{0};
  bool stop_{false};
  bool started_{false};
  RunLogStats stats_;

  // Owned by the writer thread (and the constructor/destructor before/after it runs).
  int fd_{-1};
  std::uint64_t file_index_{0};
  std::uint64_t run_first_index_{0};  // index of this run's first file (retention)
  std::size_t file_bytes_{0};
  std::string pending_;  // bytes of the current batch not yet written
  std::chrono::steady_clock::time_point last_sync_{};
  std::uint64_t reported_drops_{0};

  std::thread writer_;
};

/// Every record of a run-log file, parsed (lines that do not parse are skipped: a crash may cut
/// the last line short).
std::vector<nlohmann::json> read_run_log_file(const std::filesystem::path& file);

/// The run-log files of `base_name` in `directory`, oldest first (by index).
std::vector<std::filesystem::path> list_run_log_files(const std::filesystem::path& directory,
                                                      std::string_view base_name = "run");

}  // namespace safenav::logging
