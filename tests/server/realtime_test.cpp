// Real-time scheduling of the control thread (server/nav/realtime.hpp) and its config keys. Whether
// the OS grants SCHED_FIFO depends on the machine, so the oracle is the kernel itself:
// pthread_getschedparam on the thread must agree with what the outcome claims.

#include "server/nav/realtime.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <filesystem>
#include <fstream>
#include <thread>

#include "server/runtime/runtime_config.hpp"

namespace safenav::server {
namespace {

using ::testing::HasSubstr;

struct Observed {
  RealtimeOutcome outcome;
  int policy{-1};
  int priority{-1};
};

Observed apply_on_fresh_thread(const RealtimeConfig& config) {
  Observed o;
  std::thread t([&] {
    o.outcome = make_current_thread_realtime(config);
    sched_param p{};
    pthread_getschedparam(pthread_self(), &o.policy, &p);
    o.priority = p.sched_priority;
  });
  t.join();
  return o;
}

TEST(Realtime, DisabledLeavesNormalSchedulingAndSaysSo) {
  const Observed o = apply_on_fresh_thread(RealtimeConfig{});
  EXPECT_FALSE(o.outcome.scheduling);
  EXPECT_FALSE(o.outcome.memory_locked);
  EXPECT_EQ(o.policy, SCHED_OTHER);
  EXPECT_THAT(o.outcome.summary, HasSubstr("off"));
}

TEST(Realtime, OutcomeMatchesWhatTheKernelApplied) {
  RealtimeConfig config;
  config.enabled = true;
  config.priority = 7;
  config.lock_memory = false;
  const Observed o = apply_on_fresh_thread(config);
  if (o.outcome.scheduling) {
    EXPECT_EQ(o.policy, SCHED_FIFO);
    EXPECT_EQ(o.priority, 7);
    EXPECT_THAT(o.outcome.summary, HasSubstr("SCHED_FIFO priority 7"));
  } else {
    EXPECT_EQ(o.policy, SCHED_OTHER);
    EXPECT_THAT(o.outcome.summary, HasSubstr("SCHED_FIFO refused"));
    EXPECT_THAT(o.outcome.summary, HasSubstr("normal scheduling"));
  }
  EXPECT_THAT(o.outcome.summary, HasSubstr("memory not locked"));
}

TEST(Realtime, MemoryLockOutcomeIsReported) {
  RealtimeConfig config;
  config.enabled = true;
  config.priority = 1;
  const Observed o = apply_on_fresh_thread(config);
  if (o.outcome.memory_locked) {
    EXPECT_THAT(o.outcome.summary, HasSubstr("memory locked"));
    munlockall();  // leave the test process as it was
  } else {
    EXPECT_THAT(o.outcome.summary, HasSubstr("mlockall refused"));
  }
}

TEST(Realtime, PriorityOutsideFifoRangeIsRefusedWithItsName) {
  for (int bad : {0, -3, 100}) {
    RealtimeConfig config;
    config.priority = bad;
    try {
      validate(config);
      FAIL() << "priority " << bad << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(), HasSubstr("realtime.priority = " + std::to_string(bad)));
      EXPECT_THAT(e.what(), HasSubstr("1..99"));
    }
  }
  RealtimeConfig ok;
  ok.priority = 99;
  EXPECT_NO_THROW(validate(ok));
}

class RealtimeConfigFile : public ::testing::Test {
 protected:
  std::filesystem::path write(const std::string& text) {
    const auto path = std::filesystem::temp_directory_path() /
                      ("safenav_realtime_" + std::to_string(::getpid()) + ".yaml");
    std::ofstream(path) << text;
    files_.push_back(path);
    return path;
  }
  void TearDown() override {
    for (const auto& f : files_) std::filesystem::remove(f);
  }
  std::vector<std::filesystem::path> files_;
  RuntimeConfig rc;
  NetworkConfig nc;
};

TEST_F(RealtimeConfigFile, BooleanAndMapForms) {
  load_config_file(write("realtime: true\n"), &rc, &nc);
  EXPECT_TRUE(rc.realtime.enabled);
  EXPECT_EQ(rc.realtime.priority, 80);
  load_config_file(write("realtime: {priority: 60, lock_memory: false}\n"), &rc, &nc);
  EXPECT_TRUE(rc.realtime.enabled);
  EXPECT_EQ(rc.realtime.priority, 60);
  EXPECT_FALSE(rc.realtime.lock_memory);
  load_config_file(write("realtime: {enabled: false}\n"), &rc, &nc);
  EXPECT_FALSE(rc.realtime.enabled);
}

TEST_F(RealtimeConfigFile, BadValuesNameTheField) {
  auto message = [&](const std::string& text) {
    try {
      load_config_file(write(text), &rc, &nc);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_THAT(message("realtime: {priority: 120}\n"), HasSubstr("realtime.priority = 120"));
  EXPECT_THAT(message("realtime: {priority: 2.5}\n"), HasSubstr("must be an integer in 1..99"));
  EXPECT_THAT(message("realtime: {lock_memory: maybe}\n"),
              HasSubstr("realtime.lock_memory must be true or false"));
  EXPECT_THAT(message("realtime: {prio: 3}\n"), HasSubstr("unknown key 'realtime.prio'"));
  EXPECT_THAT(message("realtime: [1]\n"), HasSubstr("realtime must be true, false or a map"));
}

}  // namespace
}  // namespace safenav::server
