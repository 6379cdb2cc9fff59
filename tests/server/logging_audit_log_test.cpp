// The audit log: every field of accepted and refused decisions reaches the run-log file as a
// record of type "audit", reads back, and is queryable in memory.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <regex>

#include "server/logging/audit_log.hpp"

namespace safenav::logging {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

class AuditLogTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = fs::temp_directory_path() /
          ("safenav_audit_" + std::to_string(::getpid()) + "_" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir);
  }
  void TearDown() override { fs::remove_all(dir); }
  RunLogConfig config() const {
    RunLogConfig c;
    c.directory = dir;
    c.sync_to_disk = false;
    return c;
  }
  fs::path dir;
};

AuditEntry param_change() {
  AuditEntry e;
  e.principal = "alice";
  e.session = "s17";
  e.peer = "192.168.1.20:51514";
  e.op = "set_params";
  e.old_value = json{{"z_safe", 0.3}};
  e.new_value = json{{"z_safe", 0.4}};
  e.accepted = true;
  return e;
}

AuditEntry refused_goal() {
  AuditEntry e;
  e.principal = "";
  e.session = "s18";
  e.peer = "10.0.0.9:40000";
  e.op = "goal";
  e.new_value = json{{"x", 1.0}, {"y", 2.0}, {"yaw", 0.5}};
  e.accepted = false;
  e.reason = "goal needs authentication";
  return e;
}

TEST_F(AuditLogTest, RecordsReachTheRunLogWithEveryField) {
  const auto mono_before = std::chrono::steady_clock::now();
  {
    RunLog run_log(config());
    AuditLog audit(&run_log);
    audit.record(param_change());
    audit.record(refused_goal());
  }
  const auto mono_after = std::chrono::steady_clock::now();
  // Raw lines: type, who, when (UTC ISO-8601 and monotonic), what, outcome.
  std::vector<json> raw;
  for (const auto& f : list_run_log_files(dir)) {
    for (auto& r : read_run_log_file(f)) {
      if (r["type"] == "audit") raw.push_back(r);
    }
  }
  ASSERT_EQ(raw.size(), 2u);
  EXPECT_EQ(raw[0]["who"],
            (json{{"principal", "alice"}, {"session", "s17"}, {"peer", "192.168.1.20:51514"}}));
  EXPECT_EQ(raw[0]["op"], "set_params");
  EXPECT_EQ(raw[0]["old"], (json{{"z_safe", 0.3}}));
  EXPECT_EQ(raw[0]["new"], (json{{"z_safe", 0.4}}));
  EXPECT_EQ(raw[0]["accepted"], true);
  EXPECT_TRUE(std::regex_match(raw[0]["t"].get<std::string>(),
                               std::regex("\\d{4}-\\d{2}-\\d{2}T\\d{2}:\\d{2}:\\d{2}\\.\\d{3}Z")));
  const double mono = raw[0]["mono"];
  EXPECT_GE(mono, monotonic_seconds(mono_before) - 1e-6);
  EXPECT_LE(mono, monotonic_seconds(mono_after) + 1e-6);
  EXPECT_EQ(raw[1]["accepted"], false);
  EXPECT_EQ(raw[1]["reason"], "goal needs authentication");
  EXPECT_EQ(raw[1]["who"]["principal"], "");
  EXPECT_TRUE(raw[1]["old"].is_null());

  const auto entries = read_audit_entries(dir);
  ASSERT_EQ(entries.size(), 2u);
  EXPECT_EQ(entries[0].principal, "alice");
  EXPECT_EQ(entries[0].peer, "192.168.1.20:51514");
  EXPECT_EQ(entries[0].old_value, (json{{"z_safe", 0.3}}));
  EXPECT_EQ(entries[1].op, "goal");
  EXPECT_FALSE(entries[1].accepted);
  EXPECT_EQ(entries[1].new_value["yaw"], 0.5);
}

TEST_F(AuditLogTest, AuditRecordsAreCriticalAndSurviveAStateFlood) {
  RunLogConfig c = config();
  c.queue_capacity = 4;
  c.start_writer = false;
  {
    RunLog run_log(c);
    AuditLog audit(&run_log);
    for (int i = 0; i < 50; ++i) {
      run_log.append("state", json{{"i", i}}, RecordPriority::state);
      if (i % 10 == 0) audit.record(param_change());
    }
    run_log.start();
  }
  EXPECT_EQ(read_audit_entries(dir).size(), 5u);
}

TEST_F(AuditLogTest, QueryFiltersTheRecentWindowWhichIsBounded) {
  AuditLog audit(nullptr, 3);
  audit.record(param_change());
  audit.record(refused_goal());
  audit.record(param_change());
  audit.record(refused_goal());
  const auto all = audit.query();
  ASSERT_EQ(all.size(), 3u);
  EXPECT_EQ(all[0].op, "goal");  // the oldest fell out of the window
  const auto refused = audit.query([](const AuditEntry& e) { return !e.accepted; });
  ASSERT_EQ(refused.size(), 2u);
  EXPECT_EQ(refused[0].reason, "goal needs authentication");
  EXPECT_NE(all[0].time.mono, std::chrono::steady_clock::time_point{}) << "time not stamped";
}

// Issue #16 (defect 4): a refused 64 KB set_params was written in full, once per message.
TEST_F(AuditLogTest, ValuesAndReasonsAreBoundedInSize) {
  AuditLog audit(nullptr);
  AuditEntry e = refused_goal();
  e.new_value = json{{"z_safe", std::string(64 * 1024, 'x')}};
  e.old_value = json::array({1, 2, 3});
  e.reason = std::string(10000, 'r');
  audit.record(e);
  const AuditEntry got = audit.query().back();
  EXPECT_TRUE(got.new_value.value("truncated", false));
  EXPECT_GT(got.new_value.value("bytes", std::size_t{0}), 64u * 1024);
  EXPECT_LE(got.new_value.dump().size(), kMaxAuditValueBytes);
  EXPECT_EQ(got.old_value, json::array({1, 2, 3})) << "small values are written as they are";
  EXPECT_LE(got.reason.size(), kMaxAuditReasonBytes);
  EXPECT_LE(audit_to_json(got).dump().size(), 3 * kMaxAuditValueBytes);
}

TEST_F(AuditLogTest, CallerTimeStampIsKept) {
  AuditLog audit(nullptr);
  AuditEntry e = param_change();
  e.time.mono = std::chrono::steady_clock::time_point{} + std::chrono::seconds(42);
  e.time.utc = std::chrono::system_clock::time_point{} + std::chrono::seconds(42);
  audit.record(e);
  EXPECT_EQ(audit.query()[0].time.mono, e.time.mono);
}

TEST(AuditFromJson, RejectsRecordsOfOtherTypesAndMalformedOnes) {
  EXPECT_THROW(audit_from_json(json{{"type", "state"}}), std::invalid_argument);
  try {
    audit_from_json(json{{"type", "audit"}, {"op", "goal"}});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("audit record is malformed"));
  }
}

}  // namespace
}  // namespace safenav::logging
