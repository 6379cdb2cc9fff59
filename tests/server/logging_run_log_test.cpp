// The run log: record format, flush within the 1 s bound (read from another file descriptor),
// a killed process keeps what was written more than a second before, rotation and retention,
// no overwrite on restart, the overflow policy, concurrent producers, config errors.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <thread>

#include "server/logging/run_log.hpp"

namespace safenav::logging {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;
namespace fs = std::filesystem;
using namespace std::chrono_literals;

class RunLogTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = fs::temp_directory_path() /
          ("safenav_runlog_" + std::to_string(::getpid()) + "_" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir);
  }
  void TearDown() override { fs::remove_all(dir); }

  RunLogConfig config() const {
    RunLogConfig c;
    c.directory = dir;
    c.sync_to_disk = false;  // page cache is enough for these tests; keeps them quick
    return c;
  }

  // Records of every file in order, without the per-file bookkeeping lines.
  std::vector<json> all_records(std::string_view type = "") const {
    std::vector<json> out;
    for (const auto& file : list_run_log_files(dir)) {
      for (auto& r : read_run_log_file(file)) {
        if (type.empty() || r.value("type", "") == type) out.push_back(std::move(r));
      }
    }
    return out;
  }

  fs::path dir;
};

TEST_F(RunLogTest, EveryLineIsAJsonObjectWithSeqTimesAndType) {
  const auto before = std::chrono::system_clock::now();
  {
    RunLog log(config());
    log.append("command", json{{"op", "goal"}, {"x", 1.5}});
    log.append("state", json{{"v", 0.2}}, RecordPriority::state);
    log.append("event", json("plain string"));
  }
  const auto files = list_run_log_files(dir);
  ASSERT_EQ(files.size(), 1u);
  EXPECT_THAT(files[0].filename().string(),
              ::testing::MatchesRegex("run-000001-[0-9]{8}T[0-9]{6}Z\\.jsonl"));
  const auto records = read_run_log_file(files[0]);
  ASSERT_EQ(records.size(), 5u);
  EXPECT_EQ(records[0]["type"], "log_start");
  EXPECT_EQ(records[0]["reason"], "start");
  EXPECT_EQ(records[4]["type"], "log_end");
  EXPECT_EQ(records[4]["written"], 3);
  const std::regex iso("\\d{4}-\\d{2}-\\d{2}T\\d{2}:\\d{2}:\\d{2}\\.\\d{3}Z");
  for (int i = 1; i <= 3; ++i) {
    EXPECT_EQ(records[i]["seq"], i - 1);
    EXPECT_TRUE(std::regex_match(records[i]["t"].get<std::string>(), iso)) << records[i];
    EXPECT_TRUE(std::isfinite(records[i]["mono"].get<double>()));
  }
  EXPECT_EQ(records[1]["type"], "command");
  EXPECT_EQ(records[1]["op"], "goal");
  EXPECT_DOUBLE_EQ(records[1]["x"].get<double>(), 1.5);
  EXPECT_EQ(records[2]["type"], "state");
  EXPECT_EQ(records[3]["value"], "plain string");
  // The wall-clock stamp is this run's (same minute; compares the ISO text prefix).
  const std::string t = records[1]["t"];
  const auto after = std::chrono::system_clock::now();
  EXPECT_GE(t.substr(0, 16), format_utc_iso8601(before).substr(0, 16));
  EXPECT_LE(t.substr(0, 16), format_utc_iso8601(after).substr(0, 16));
  EXPECT_LE(records[1]["mono"].get<double>(), records[2]["mono"].get<double>());
}

TEST_F(RunLogTest, IsoTimeFormatMatchesKnownInstants) {
  using std::chrono::system_clock;
  EXPECT_EQ(format_utc_iso8601(system_clock::time_point{}), "1970-01-01T00:00:00.000Z");
  // 2000-03-01T12:34:56.789Z = 951914096.789 s after the epoch (leap-year February included).
  EXPECT_EQ(format_utc_iso8601(system_clock::time_point{} + 951914096789ms),
            "2000-03-01T12:34:56.789Z");
  EXPECT_EQ(format_utc_iso8601(system_clock::time_point{} - 1ms), "1969-12-31T23:59:59.999Z");
}

// Behaviour bound, not a speed claim: a record appended now is readable by another reader
// within 1.2 s (the promise is 1 s; the margin absorbs a loaded CI machine).
TEST_F(RunLogTest, RecordIsVisibleToAnotherReaderWithinOneSecond) {
  RunLog log(config());
  const fs::path file = log.stats().current_file;
  ASSERT_TRUE(log.append("event", json{{"marker", "flush-probe"}}));
  const auto deadline = std::chrono::steady_clock::now() + 1200ms;
  bool seen = false;
  while (!seen && std::chrono::steady_clock::now() < deadline) {
    std::ifstream in(file);  // a separate open file description: sees only what was write(2)n
    std::stringstream text;
    text << in.rdbuf();
    seen = text.str().find("flush-probe") != std::string::npos;
    if (!seen) std::this_thread::sleep_for(20ms);
  }
  EXPECT_TRUE(seen) << "record not in " << file << " after 1.2 s";
}

// A killed process (no destructor, no flush) keeps every record appended more than a second
// before the kill.
TEST_F(RunLogTest, KilledProcessLosesAtMostTheLastSecond) {
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    RunLogConfig c = config();
    c.sync_to_disk = true;
    RunLog log(c);
    for (int i = 0; i < 100; ++i) log.append("command", json{{"i", i}});
    std::this_thread::sleep_for(1200ms);  // the 1 s promise plus the margin of the test above
    ::kill(::getpid(), SIGKILL);
    ::_exit(3);  // not reached
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status));
  const auto records = all_records("command");
  ASSERT_EQ(records.size(), 100u);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(records[i]["i"], i);
  EXPECT_TRUE(all_records("log_end").empty()) << "the child was killed, not closed";
}

// A full disk (here: a file-size limit, which fails write(2) with EFBIG) must not stop or block
// anything: appends keep succeeding, the failures are counted, the writer keeps running.
TEST_F(RunLogTest, WriteFailuresAreCountedAndDoNotStopTheLog) {
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::signal(SIGXFSZ, SIG_IGN);  // get EFBIG instead of being killed
    rlimit limit{2000, 2000};
    if (::setrlimit(RLIMIT_FSIZE, &limit) != 0) ::_exit(10);
    int code = 0;
    {
      RunLog log(config());
      for (int i = 0; i < 200; ++i) {
        if (!log.append("event", json{{"i", i}, {"pad", std::string(50, 'x')}})) code = 11;
      }
      log.flush();
      const RunLogStats s = log.stats();
      if (s.write_errors == 0) code = 12;
      if (s.appended != 200) code = 13;
      log.append("event", json{{"after", "errors"}});
      log.flush();
      if (log.stats().appended != 201) code = 14;
    }
    ::_exit(code);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status)) << "the logging process died";
  EXPECT_EQ(WEXITSTATUS(status), 0) << "10: setrlimit, 11: append refused, 12: no error "
                                       "counted, 13/14: appends lost";
  // What fitted under the limit is intact and parses.
  const auto records = all_records("event");
  ASSERT_FALSE(records.empty());
  EXPECT_EQ(records[0]["i"], 0);
}

TEST_F(RunLogTest, RotatesBySizeKeepsKFilesAndChainsThem) {
  RunLogConfig c = config();
  c.max_file_bytes = 4096;
  c.keep_files = 3;
  const std::string padding(80, 'p');
  {
    RunLog log(c);
    for (int i = 0; i < 600; ++i) log.append("event", json{{"i", i}, {"pad", padding}});
  }
  const auto files = list_run_log_files(dir);
  ASSERT_EQ(files.size(), 3u);
  std::string previous;
  std::int64_t last_seq = -1;
  for (const auto& file : files) {
    EXPECT_LE(fs::file_size(file), 4096u) << file;
    const auto records = read_run_log_file(file);
    ASSERT_FALSE(records.empty());
    EXPECT_EQ(records[0]["type"], "log_start");
    if (!previous.empty()) {
      EXPECT_EQ(records[0]["reason"], "rotate");
      EXPECT_EQ(records[0]["previous_file"], previous);
    }
    previous = file.filename().string();
    for (const auto& r : records) {
      if (!r.contains("seq")) continue;
      EXPECT_EQ(r["seq"].get<std::int64_t>(),
                last_seq < 0 ? r["seq"].get<std::int64_t>() : last_seq + 1)
          << "gap inside the kept files";
      last_seq = r["seq"];
    }
  }
  EXPECT_EQ(last_seq, 599) << "the newest records are the ones kept";
}

TEST_F(RunLogTest, RestartStartsANewFileAndNeverOverwritesAnOldOne) {
  { RunLog(config()).append("event", json{{"run", 1}}); }
  const auto first = list_run_log_files(dir);
  ASSERT_EQ(first.size(), 1u);
  std::stringstream before;
  before << std::ifstream(first[0]).rdbuf();
  { RunLog(config()).append("event", json{{"run", 2}}); }
  const auto files = list_run_log_files(dir);
  ASSERT_EQ(files.size(), 2u);
  EXPECT_EQ(files[0], first[0]);
  std::stringstream after;
  after << std::ifstream(files[0]).rdbuf();
  EXPECT_EQ(before.str(), after.str()) << "the old file changed";
  EXPECT_THAT(files[1].filename().string(), ::testing::StartsWith("run-000002-"));
  EXPECT_EQ(read_run_log_file(files[1])[1]["run"], 2);
}

TEST_F(RunLogTest, RetentionAcrossRestartsKeepsTheNewestFiles) {
  RunLogConfig c = config();
  c.keep_files = 2;
  c.keep_runs = 1;  // (the last earlier run is never deleted: see the flood test below)
  for (int run = 1; run <= 4; ++run) RunLog(c).append("event", json{{"run", run}});
  const auto files = list_run_log_files(dir);
  ASSERT_EQ(files.size(), 2u);
  EXPECT_EQ(read_run_log_file(files[0])[1]["run"], 3);
  EXPECT_EQ(read_run_log_file(files[1])[1]["run"], 4);
}

// Issue #16 (defect 4): a flood within one run rolled the whole retention over and deleted
// every earlier run. Now that run deletes its own older files; the last keep_runs runs stay.
TEST_F(RunLogTest, AFloodInThisRunNeverDeletesTheLastEarlierRuns) {
  RunLogConfig c = config();
  c.max_file_bytes = 4096;
  c.keep_files = 4;
  c.keep_runs = 2;
  for (int run = 1; run <= 3; ++run) RunLog(c).append("event", json{{"run", run}});
  const std::string padding(80, 'p');
  {
    RunLog log(c);
    for (int i = 0; i < 600; ++i) log.append("event", json{{"i", i}, {"pad", padding}});
  }
  std::vector<int> runs_left;
  for (const auto& file : list_run_log_files(dir)) {
    const auto records = read_run_log_file(file);
    if (records.size() > 1 && records[1].contains("run")) runs_left.push_back(records[1]["run"]);
  }
  EXPECT_THAT(runs_left, ::testing::ElementsAre(2, 3)) << "run 1 may go, runs 2 and 3 stay";
  EXPECT_EQ(all_records("event").back()["i"], 599) << "the flood's newest records are kept";
}

TEST_F(RunLogTest, ForeignFilesInTheDirectoryAreLeftAlone) {
  fs::create_directories(dir);
  std::ofstream(dir / "notes.txt") << "keep me";
  std::ofstream(dir / "run-xyz.jsonl") << "not ours";
  RunLogConfig c = config();
  c.keep_files = 1;
  c.keep_runs = 0;
  for (int run = 0; run < 3; ++run) RunLog{c};
  EXPECT_TRUE(fs::exists(dir / "notes.txt"));
  EXPECT_TRUE(fs::exists(dir / "run-xyz.jsonl"));
  EXPECT_EQ(list_run_log_files(dir).size(), 1u);
}

// The overflow policy, traced by hand from its statement (capacity 10, hard bound 12):
// state is dropped oldest-first to make room; critical records are refused only at the bound.
TEST_F(RunLogTest, OverflowDropsOldestStateFirstAndCriticalOnlyAtTheHardBound) {
  RunLogConfig c = config();
  c.queue_capacity = 10;
  c.critical_capacity = 12;
  c.start_writer = false;
  {
    RunLog log(c);
    for (int i = 0; i < 8; ++i)
      EXPECT_TRUE(log.append("state", json{{"s", i}}, RecordPriority::state));
    // c0, c1 fit (10 waiting); c2, c3 each push out the oldest state (s0, s1).
    for (int i = 0; i < 4; ++i) EXPECT_TRUE(log.append("command", json{{"c", i}}));
    // s8..s10: the queue is full, each pushes out the oldest state (s2, s3, s4).
    for (int i = 8; i < 11; ++i)
      EXPECT_TRUE(log.append("state", json{{"s", i}}, RecordPriority::state));
    // c4..c9 push out s5..s10; c10, c11 are held beyond the soft capacity.
    for (int i = 4; i < 12; ++i) EXPECT_TRUE(log.append("command", json{{"c", i}}));
    EXPECT_FALSE(log.append("command", json{{"c", 12}})) << "hard bound reached";
    EXPECT_FALSE(log.append("state", json{{"s", 11}}, RecordPriority::state))
        << "no state to evict";
    const RunLogStats s = log.stats();
    EXPECT_EQ(s.dropped_state, 12u);
    EXPECT_EQ(s.dropped_critical, 1u);
    log.start();
  }
  const auto commands = all_records("command");
  ASSERT_EQ(commands.size(), 12u);
  for (int i = 0; i < 12; ++i) EXPECT_EQ(commands[i]["c"], i);
  EXPECT_TRUE(all_records("state").empty());
  const auto drops = all_records("log_drops");
  ASSERT_EQ(drops.size(), 1u);
  EXPECT_EQ(drops[0]["dropped_state"], 12);
  EXPECT_EQ(drops[0]["dropped_critical"], 1);
}

TEST_F(RunLogTest, NewestStateSurvivesAStateFlood) {
  RunLogConfig c = config();
  c.queue_capacity = 5;
  c.start_writer = false;
  {
    RunLog log(c);
    for (int i = 0; i < 100; ++i) log.append("state", json{{"s", i}}, RecordPriority::state);
    log.start();
  }
  const auto states = all_records("state");
  ASSERT_EQ(states.size(), 5u);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(states[i]["s"], 95 + i);
}

TEST_F(RunLogTest, ConcurrentProducersLoseNothingAndSeqIsAStrictOrder) {
  constexpr int kThreads = 4, kEach = 2000;
  {
    RunLog log(config());
    std::vector<std::thread> producers;
    for (int t = 0; t < kThreads; ++t) {
      producers.emplace_back([&log, t] {
        for (int i = 0; i < kEach; ++i) log.append("event", json{{"thread", t}, {"i", i}});
      });
    }
    for (auto& p : producers) p.join();
    log.flush();
    EXPECT_EQ(log.stats().written, static_cast<std::uint64_t>(kThreads * kEach));
  }
  const auto events = all_records("event");
  ASSERT_EQ(events.size(), static_cast<std::size_t>(kThreads * kEach));
  std::vector<int> next(kThreads, 0);
  for (std::size_t k = 0; k < events.size(); ++k) {
    EXPECT_EQ(events[k]["seq"], k);
    const int t = events[k]["thread"];
    EXPECT_EQ(events[k]["i"], next[t]++) << "per-producer order broken";
  }
}

TEST_F(RunLogTest, InvalidUtf8AndNonFiniteNumbersDoNotBreakTheLine) {
  {
    RunLog log(config());
    log.append("command", json{{"text", std::string("bad \xff\xfe utf8")},
                               {"nan", std::numeric_limits<double>::quiet_NaN()}});
  }
  const auto records = all_records("command");
  ASSERT_EQ(records.size(), 1u);
  EXPECT_THAT(records[0]["text"].get<std::string>(), HasSubstr("bad "));
  EXPECT_TRUE(records[0]["nan"].is_null());
}

struct BadConfig {
  std::string label;
  std::function<void(RunLogConfig&)> change;
  std::string expected;
};

TEST_F(RunLogTest, InvalidConfigurationNamesFieldValueAndRule) {
  const std::vector<BadConfig> cases = {
      {"dir", [](RunLogConfig& c) { c.directory.clear(); }, "run_log.directory is empty"},
      {"base", [](RunLogConfig& c) { c.base_name = "a/b"; }, "run_log.base_name = 'a/b'"},
      {"size", [](RunLogConfig& c) { c.max_file_bytes = 100; },
       "run_log.max_file_bytes = 100 bytes is invalid: must be >= 4096"},
      {"keep", [](RunLogConfig& c) { c.keep_files = 0; }, "run_log.keep_files = 0"},
      {"queue", [](RunLogConfig& c) { c.queue_capacity = 0; }, "run_log.queue_capacity = 0"},
      {"crit", [](RunLogConfig& c) { c.critical_capacity = 1; }, "must be >= queue_capacity"},
      {"flush", [](RunLogConfig& c) { c.flush_interval = 1500ms; },
       "run_log.flush_interval = 1500 ms is invalid: must be in (0, 1000] ms"},
  };
  for (const auto& bad : cases) {
    RunLogConfig c = config();
    bad.change(c);
    try {
      RunLog log(c);
      ADD_FAILURE() << bad.label << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(), HasSubstr(bad.expected)) << bad.label;
    }
  }
}

TEST_F(RunLogTest, UnwritableDirectoryIsAConstructionError) {
  fs::create_directories(dir);
  std::ofstream(dir / "file") << "x";
  RunLogConfig c = config();
  c.directory = dir / "file" / "sub";  // a path through a regular file can never be created
  try {
    RunLog log(c);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("cannot be created"));
  }
}

}  // namespace
}  // namespace safenav::logging
