// ScipDriver against ScipEmulator over real TCP sockets and real ptys, for every model, with
// every injected fault. Waits are bounded polls on observable state, never timing assertions.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <numbers>
#include <string>
#include <thread>

#include "hardware/scip/emulator.hpp"
#include "hardware/scip/scip_driver.hpp"

namespace safenav::hardware::scip {
namespace {

using ::testing::AnyOf;
using ::testing::Contains;
using ::testing::HasSubstr;

// Distances the test can predict: step s reads 1000 + s mm, except every step ≡ 7 (mod 100),
// which has no echo (the model's error code → +inf).
std::uint32_t expected_mm(int step) { return step % 100 == 7 ? 0 : 1000u + step; }

ScanSource test_source(const EmulatedModel& model) {
  return [code = model.no_echo_code](double, std::span<std::uint32_t> mm,
                                     std::span<std::uint32_t> intensity) {
    for (std::size_t s = 0; s < mm.size(); ++s) {
      mm[s] = expected_mm(static_cast<int>(s)) == 0 ? code : expected_mm(static_cast<int>(s));
      intensity[s] = 100 + static_cast<std::uint32_t>(s);
    }
  };
}

bool wait_until(const std::function<bool()>& done, double seconds = 15.0) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return done();
}

bool has_fault(const ScipDriver& d, const std::string& text) {
  for (const auto& f : d.status().faults) {
    if (f.find(text) != std::string::npos) return true;
  }
  return false;
}

std::string faults_of(const ScipDriver& d) {
  std::string all;
  for (const auto& f : d.status().faults) all += f + " | ";
  return all;
}

ScipDriverConfig fast_config(const std::string& endpoint) {
  ScipDriverConfig c;
  c.endpoint = endpoint;
  c.backoff_initial = 0.05;
  c.backoff_max = 0.2;
  c.reply_timeout = 2.0;
  return c;
}

void expect_scan_matches_model(const LaserScan& scan, const EmulatedModel& m) {
  const SensorParameters& p = m.pp;
  ASSERT_EQ(scan.ranges.size(), static_cast<std::size_t>(p.amax - p.amin + 1));
  EXPECT_NEAR(scan.angle_min, (p.amin - p.afrt) * 2.0 * std::numbers::pi / p.ares, 1e-12);
  EXPECT_NEAR(scan.angle_increment, 2.0 * std::numbers::pi / p.ares, 1e-12);
  EXPECT_NEAR(scan.scan_period, 60.0 / p.scan_rpm, 1e-12);
  EXPECT_NEAR(scan.range_min, p.dmin / 1000.0, 1e-12);
  EXPECT_NEAR(scan.range_max, p.dmax / 1000.0, 1e-12);
  for (std::size_t i = 0; i < scan.ranges.size(); ++i) {
    const int step = p.amin + static_cast<int>(i);
    if (expected_mm(step) == 0) {
      ASSERT_TRUE(std::isinf(scan.ranges[i])) << "step " << step;
    } else {
      ASSERT_FLOAT_EQ(scan.ranges[i], expected_mm(step) / 1000.0f) << "step " << step;
    }
  }
}

class ScipDriverModels : public ::testing::TestWithParam<std::string> {};

TEST_P(ScipDriverModels, StreamsOverTcp) {
  const EmulatedModel model = EmulatedModel::by_name(GetParam());
  ScipEmulator emu(model, test_source(model));
  emu.start();
  ScipDriver driver(fast_config(emu.endpoint()));
  ASSERT_TRUE(wait_until([&] {
    const auto s = driver.latest_scan();
    return s && s->sequence >= 4;
  })) << faults_of(driver);
  const LaserScan scan = *driver.latest_scan();
  expect_scan_matches_model(scan, model);
  // The control loop's copy: into a buffer it owns, reusing that buffer's storage.
  LaserScan copy;
  copy.ranges.reserve(4096);
  const float* storage = copy.ranges.data();
  ASSERT_TRUE(driver.copy_latest_scan(&copy));
  EXPECT_GE(copy.sequence, scan.sequence);
  EXPECT_EQ(copy.ranges.size(), scan.ranges.size());
  EXPECT_EQ(copy.ranges.data(), storage);
  expect_scan_matches_model(copy, model);
  // Streaming means link Ok. Under load one scan can come later than the watchdog allows and
  // degrade the link for a moment, so wait (bounded) rather than sample one instant.
  EXPECT_TRUE(wait_until([&] { return driver.status().link == LinkState::Ok; }))
      << faults_of(driver);
  EXPECT_EQ(driver.status().model, model.pp.model);
  ASSERT_TRUE(driver.parameters());
  EXPECT_EQ(driver.parameters()->ares, model.pp.ares);
  EXPECT_THAT(driver.identity(), Contains(HasSubstr("VEND:Hokuyo")));
  EXPECT_TRUE(driver.clock_offset());
  // What went over the wire: urg_library's opening, the clock sync, then MD over AMIN..AMAX.
  const auto sent = emu.received_commands();
  ASSERT_GE(sent.size(), 6u);
  EXPECT_EQ(sent[0], "");
  EXPECT_EQ(sent[1], "QT");
  char md[32];
  std::snprintf(md, sizeof md, "MD%04d%04d01000", model.pp.amin, model.pp.amax);
  EXPECT_THAT(sent, Contains(std::string(md)));
  EXPECT_THAT(sent, Contains("TM0"));
  EXPECT_THAT(sent, Contains("TM1"));
  EXPECT_THAT(sent, Contains("TM2"));
  if (model.boots_in_scip11) {
    EXPECT_EQ(sent[2], "SCIP2.0");
    EXPECT_TRUE(has_fault(driver, "SCIP 1.1")) << faults_of(driver);
  }
  // Consecutive scans: sequence +1 per scan, stamps one period apart (from sensor timestamps,
  // which are whole milliseconds).
  const auto first = driver.latest_scan();
  ASSERT_TRUE(wait_until([&] { return driver.latest_scan()->sequence >= first->sequence + 1; }));
  const auto second = driver.latest_scan();
  const double periods = (second->stamp - first->stamp) / scan.scan_period;
  EXPECT_NEAR(periods, std::round(periods), 0.1);
  EXPECT_GE(std::round(periods), 1.0);
}

TEST_P(ScipDriverModels, StreamsOverAPtyAndSurvivesItsReopening) {
  const EmulatedModel model = EmulatedModel::by_name(GetParam());
  EmulatorConfig ec;
  ec.transport = EmulatorConfig::Transport::Pty;
  ec.pty_link = (std::filesystem::temp_directory_path() /
                 ("safenav_scip_" + GetParam() + "_" + std::to_string(::getpid())))
                    .string();
  ScipEmulator emu(model, test_source(model), ec);
  emu.start();
  ScipDriver driver(fast_config(ec.pty_link));
  ASSERT_TRUE(wait_until([&] {
    const auto s = driver.latest_scan();
    return s && s->sequence >= 2;
  })) << faults_of(driver);
  expect_scan_matches_model(*driver.latest_scan(), model);
  if (model.serial_bit_rates) {
    // The URG-04LX listens at 19200 bit/s after power-on and hears nothing at the driver's
    // 115200: the driver finds its rate and moves it to 115200, as urg_library does.
    EXPECT_TRUE(has_fault(driver, "sensor answered at 19200 bit/s; switched it to 115200 bit/s"))
        << faults_of(driver);
    EXPECT_THAT(emu.received_commands(), Contains("SS115200"));
    EXPECT_GT(emu.counters().wrong_rate_bytes, 0u);
  }
  // The device vanishes and a new pty appears behind the same link. The new pty is recognised
  // by the emulator's connection count, not by its path: once the driver has closed the old
  // slave, the kernel may hand the new pty the same number (the cause of this test's former
  // flakiness on a loaded machine, where the driver sometimes closed first).
  const auto connections = emu.counters().connections;
  emu.disconnect();
  ASSERT_TRUE(wait_until([&] { return emu.counters().connections > connections; }));
  const auto before = driver.counters().scans;
  ASSERT_TRUE(wait_until([&] { return driver.counters().scans > before + 3; }))
      << faults_of(driver);
  EXPECT_TRUE(has_fault(driver, "link lost")) << faults_of(driver);
  EXPECT_GE(driver.counters().connects, 2u);
  expect_scan_matches_model(*driver.latest_scan(), model);
}

// A USB unplug and replug: the device node is gone for a while (the driver finds no device and
// backs off), then returns, typically under its old name (/dev/pts/N reused here, /dev/ttyACM0
// for a real sensor). The driver must come back by itself with exact scans.
TEST_P(ScipDriverModels, SurvivesAnUnplugAndReplugUnderTheSameName) {
  const EmulatedModel model = EmulatedModel::by_name(GetParam());
  EmulatorConfig ec;
  ec.transport = EmulatorConfig::Transport::Pty;
  ec.pty_link = (std::filesystem::temp_directory_path() /
                 ("safenav_scip_replug_" + GetParam() + "_" + std::to_string(::getpid())))
                    .string();
  ScipEmulator emu(model, test_source(model), ec);
  emu.start();
  ScipDriver driver(fast_config(ec.pty_link));
  ASSERT_TRUE(wait_until([&] { return driver.counters().scans >= 2; })) << faults_of(driver);
  const auto connections = emu.counters().connections;
  const auto failures = driver.counters().connect_failures;
  emu.disconnect(std::numeric_limits<double>::infinity());
  // While unplugged the driver cannot open the device: it reports it and keeps retrying.
  ASSERT_TRUE(wait_until([&] { return driver.counters().connect_failures > failures + 1; }))
      << faults_of(driver);
  EXPECT_TRUE(has_fault(driver, "cannot open")) << faults_of(driver);
  EXPECT_THAT(driver.status().link, AnyOf(LinkState::Lost, LinkState::Connecting));
  EXPECT_FALSE(std::filesystem::exists(ec.pty_link));
  emu.replug();
  ASSERT_TRUE(wait_until([&] { return emu.counters().connections > connections; }));
  const auto before = driver.counters().scans;
  ASSERT_TRUE(wait_until([&] { return driver.counters().scans > before + 3; }))
      << faults_of(driver);
  expect_scan_matches_model(*driver.latest_scan(), model);
}

INSTANTIATE_TEST_SUITE_P(Models, ScipDriverModels,
                         ::testing::Values("urg-04lx", "utm-30lx", "ust-10lx"));

struct FaultCase {
  const char* name;
  EmulatorFaults faults;
};

class ScipDriverFaults : public ::testing::TestWithParam<FaultCase> {};

TEST_P(ScipDriverFaults, CorruptionIsCountedReportedAndSurvived) {
  const EmulatedModel model = EmulatedModel::utm_30lx();
  ScipEmulator emu(model, test_source(model));
  emu.start();
  ScipDriver driver(fast_config(emu.endpoint()));
  ASSERT_TRUE(wait_until([&] { return driver.counters().scans >= 2; })) << faults_of(driver);
  emu.set_faults(GetParam().faults);
  ASSERT_TRUE(wait_until([&] { return driver.counters().bad_scans >= 3; })) << faults_of(driver);
  EXPECT_TRUE(has_fault(driver, "scan rejected")) << faults_of(driver);
  // Scans that do arrive intact are still exact.
  const auto n = driver.counters().scans;
  ASSERT_TRUE(wait_until([&] { return driver.counters().scans > n; })) << faults_of(driver);
  expect_scan_matches_model(*driver.latest_scan(), model);
  emu.set_faults({});
  ASSERT_TRUE(wait_until([&] { return driver.status().link == LinkState::Ok; }))
      << faults_of(driver);
}

INSTANTIATE_TEST_SUITE_P(
    Faults, ScipDriverFaults,
    ::testing::Values(FaultCase{"corrupt_sums", {.corrupt_sum_probability = 0.02}},
                      FaultCase{"dropped_lines", {.drop_line_probability = 0.02}},
                      FaultCase{"partial_lines", {.partial_line_probability = 0.02}}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(ScipDriver, StallDegradesThenLosesTheLinkAndRecovers) {
  const EmulatedModel model = EmulatedModel::ust_10lx();
  ScipEmulator emu(model, test_source(model));
  emu.start();
  ScipDriver driver(fast_config(emu.endpoint()));
  ASSERT_TRUE(wait_until([&] { return driver.counters().scans >= 2; })) << faults_of(driver);
  EmulatorFaults stall;
  stall.stall = true;
  emu.set_faults(stall);
  ASSERT_TRUE(wait_until([&] { return driver.status().link == LinkState::Lost; }))
      << faults_of(driver);
  EXPECT_TRUE(has_fault(driver, "no valid scan for")) << faults_of(driver);
  EXPECT_TRUE(has_fault(driver, "link lost")) << faults_of(driver);
  emu.set_faults({});
  const auto n = driver.counters().scans;
  ASSERT_TRUE(wait_until([&] {
    return driver.counters().scans > n + 2 && driver.status().link == LinkState::Ok;
  })) << faults_of(driver);
  EXPECT_GE(driver.counters().link_losses, 1u);
}

TEST(ScipDriver, TcpDisconnectReconnects) {
  const EmulatedModel model = EmulatedModel::utm_30lx();
  ScipEmulator emu(model, test_source(model));
  emu.start();
  ScipDriver driver(fast_config(emu.endpoint()));
  ASSERT_TRUE(wait_until([&] { return driver.counters().scans >= 2; })) << faults_of(driver);
  emu.disconnect();
  ASSERT_TRUE(wait_until([&] { return emu.counters().connections >= 2; })) << faults_of(driver);
  const auto n = driver.counters().scans;
  ASSERT_TRUE(wait_until([&] { return driver.counters().scans > n + 2; })) << faults_of(driver);
  EXPECT_TRUE(has_fault(driver, "link closed")) << faults_of(driver);
}

TEST(ScipDriver, NoSensorMeansLostWithTheReasonAndBackoff) {
  int port = 0;
  {
    ScipEmulator probe(EmulatedModel::utm_30lx(), {});  // find a free port, then release it
    port = probe.port();
  }
  ScipDriver driver(fast_config("tcp:127.0.0.1:" + std::to_string(port)));
  ASSERT_TRUE(wait_until([&] { return driver.counters().connect_failures >= 3; }));
  EXPECT_THAT(driver.status().link, AnyOf(LinkState::Lost, LinkState::Connecting));
  EXPECT_TRUE(has_fault(driver, "cannot open tcp:127.0.0.1")) << faults_of(driver);
  EXPECT_FALSE(driver.latest_scan());
}

TEST(ScipDriver, TimestampsStayMonotonicAcrossThe24BitWrap) {
  const EmulatedModel model = EmulatedModel::utm_30lx();
  EmulatorConfig ec;
  ec.timer_offset_ms = (1u << 24) - 400;  // wraps 0.4 s after start
  ScipEmulator emu(model, test_source(model), ec);
  emu.start();
  ScipDriver driver(fast_config(emu.endpoint()));
  double last = -1e300;
  std::uint64_t last_seq = 0;
  int seen = 0;
  ASSERT_TRUE(wait_until(
      [&] {
        const auto s = driver.latest_scan();
        if (s && (seen == 0 || s->sequence != last_seq)) {
          EXPECT_GT(s->stamp, last) << "sequence " << s->sequence;
          last = s->stamp;
          last_seq = s->sequence;
          ++seen;
        }
        return seen >= 40;  // 1 s of scans at 25 ms: well past the wrap
      },
      30.0))
      << faults_of(driver);
}

TEST(ScipDriver, SensorLeftInTimeAdjustModeIsRecovered) {
  const EmulatedModel model = EmulatedModel::utm_30lx();
  ScipEmulator emu(model, test_source(model));
  emu.start();
  {
    // A previous client entered TM0 and vanished.
    auto t = make_transport(emu.endpoint());
    std::string err;
    ASSERT_TRUE(t->open(&err)) << err;
    ASSERT_TRUE(t->write("TM0\n", 1.0, &err)) << err;
    char buf[64];
    ASSERT_GT(t->read(buf, sizeof buf, 2.0, &err), 0) << err;
  }
  ScipDriver driver(fast_config(emu.endpoint()));
  ASSERT_TRUE(wait_until([&] { return driver.counters().scans >= 2; })) << faults_of(driver);
  const auto sent = emu.received_commands();
  const auto qt = std::find(sent.begin() + 1, sent.end(), "QT");
  ASSERT_NE(qt, sent.end());
  ASSERT_NE(qt + 1, sent.end());
  EXPECT_EQ(*(qt + 1), "TM2");
}

TEST(ScipDriver, IntensityModeAndFallback) {
  const EmulatedModel utm = EmulatedModel::utm_30lx();
  ScipEmulator emu(utm, test_source(utm));
  emu.start();
  ScipDriverConfig c = fast_config(emu.endpoint());
  c.intensity = true;
  c.cluster = 3;
  ScipDriver driver(c);
  ASSERT_TRUE(wait_until([&] { return driver.counters().scans >= 2; })) << faults_of(driver);
  const auto sent = emu.received_commands();
  EXPECT_THAT(sent, Contains("ME0000108003000"));
  const LaserScan s = *driver.latest_scan();
  ASSERT_EQ(s.ranges.size(), 361u);  // ceil(1081 / 3)
  // Cluster = minimum valid distance of its 3 steps; angle = middle step.
  EXPECT_FLOAT_EQ(s.ranges[10], expected_mm(30) / 1000.0f);
  EXPECT_FLOAT_EQ(s.ranges[2], expected_mm(6) / 1000.0f);  // steps 6,7,8: 7 has no echo
  EXPECT_NEAR(s.angle_min, (1 - 540) * 2.0 * std::numbers::pi / 1440, 1e-12);
  EXPECT_NEAR(s.angle_increment, 3 * 2.0 * std::numbers::pi / 1440, 1e-12);

  const EmulatedModel urg = EmulatedModel::urg_04lx();  // no intensity: ME refused → MD
  ScipEmulator emu2(urg, test_source(urg));
  emu2.start();
  ScipDriverConfig c2 = fast_config(emu2.endpoint());
  c2.intensity = true;
  ScipDriver d2(c2);
  ASSERT_TRUE(wait_until([&] { return d2.counters().scans >= 1; })) << faults_of(d2);
  EXPECT_TRUE(has_fault(d2, "ME refused")) << faults_of(d2);
  expect_scan_matches_model(*d2.latest_scan(), urg);
}

TEST(ScipDriver, InvalidConfigurationIsRejected) {
  ScipDriverConfig c;
  c.cluster = 0;
  try {
    ScipDriver d(c);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("cluster = 0"));
  }
  c = {};
  c.endpoint = "nonsense";
  EXPECT_THROW(ScipDriver{c}, std::invalid_argument);
  c = {};
  c.lost_after_periods = 1.0;
  try {
    ScipDriver d(c);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("lost_after_periods"));
  }
}

}  // namespace
}  // namespace safenav::hardware::scip
