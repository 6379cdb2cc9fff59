// Replays urg_library's exact byte sequences (UrgNetwork/urg_library current/src/urg_sensor.c and
// current/samples/c/*.c) against ScipEmulator over TCP and over a pty, and judges every reply by
// urg_library's own rules (urg_library_rules.hpp). If these pass, the vendor's sample programs
// work against the emulator unchanged.
//
// Reply deadlines: urg_library waits MAX_TIMEOUT = 140 ms per line while opening and
// scan_usec >> 6 ms afterwards. The emulator answers in well under a millisecond (see
// bench_hardware_scip), but a 2-core CI machine under load may deschedule it for longer, so the
// awaited replies here get 2 s; only the "silence" drains use urg_library's 140 ms.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>

#include "hardware/scip/emulator.hpp"
#include "urg_library_rules.hpp"

namespace safenav::hardware::scip {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::StartsWith;

constexpr int kReplyMs = 2000;

// Step s reads 2000 + 3 s mm with intensity 500 + s, except every 50th step, which has no echo.
long expected_mm(int step, const EmulatedModel& m) {
  return step % 50 == 0 ? static_cast<long>(m.no_echo_code) : 2000 + 3 * step;
}

ScanSource source_for(const EmulatedModel& model) {
  return [model](double, std::span<std::uint32_t> mm, std::span<std::uint32_t> intensity) {
    for (std::size_t s = 0; s < mm.size(); ++s) {
      mm[s] = static_cast<std::uint32_t>(expected_mm(static_cast<int>(s), model));
      intensity[s] = 500 + static_cast<std::uint32_t>(s);
    }
  };
}

struct Case {
  const char* model;
  bool pty;
};
void PrintTo(const Case& c, std::ostream* os) {
  *os << c.model << (c.pty ? " on a pty" : " on TCP");
}

class UrgLibrary : public ::testing::TestWithParam<Case> {
 protected:
  void SetUp() override {
    model_ = EmulatedModel::by_name(GetParam().model);
    EmulatorConfig ec;
    if (GetParam().pty) {
      ec.transport = EmulatorConfig::Transport::Pty;
      ec.pty_link =
          (std::filesystem::temp_directory_path() /
           ("safenav_urgl_" + std::string(GetParam().model) + "_" + std::to_string(::getpid())))
              .string();
    }
    emu_ = std::make_unique<ScipEmulator>(model_, source_for(model_), ec);
    // Multi-echo: every 7th step sees one more surface, every 21st two more (e.g. glass, rain).
    emu_->set_echo_source([](double, int step, std::span<std::uint32_t, 2> mm,
                             std::span<std::uint32_t, 2> intensity) {
      const int n = step % 21 == 0 ? 2 : step % 7 == 0 ? 1 : 0;
      for (int k = 0; k < n; ++k) {
        mm[static_cast<std::size_t>(k)] = static_cast<std::uint32_t>(5000 + 1000 * k + step);
        intensity[static_cast<std::size_t>(k)] = static_cast<std::uint32_t>(50 + k);
      }
      return n;
    });
    emu_->start();
    auto link = GetParam().pty ? urgl::Link::tty(ec.pty_link) : urgl::Link::tcp(emu_->port());
    ASSERT_TRUE(link) << "cannot reach the emulator";
    link_.emplace(std::move(*link));
  }

  // urg_open → connect_urg_device (urg_sensor.c): for each rate, requested one first, "\n" +
  // drain, QT; SCIP 1.1 ("E"): drain, SCIP2.0, drain; then change_sensor_baudrate (SS) if the
  // sensor answered at another rate than requested. On TCP the "rate" is a fake 115200.
  // urg_library waits 140 ms for the QT reply at each rate; if no rate answers within that, the
  // loop is run once more with 2 s per reply (a loaded CI machine), which changes nothing for
  // the wrong rates: the emulator ignores bytes sent at a rate it is not at.
  bool connect_urg_device(int requested, int timeout_ms) {
    urgl::Link& l = *link_;
    std::vector<int> rates = {19200, 57600, 115200, 250000, 500000, 750000};
    std::iter_swap(rates.begin(), std::find(rates.begin(), rates.end(), requested));
    for (const int rate : rates) {
      if (GetParam().pty && !l.set_baud(rate)) continue;  // 250000, 750000: not termios rates
      l.write("\n");                                      // clear_urg_communication_buffer
      EXPECT_THAT(l.drain(urgl::kMaxTimeoutMs), ::testing::IsEmpty())
          << "the emulator answers nothing to an empty line";
      urgl::Response qt = urgl::scip_response(l, "QT\n", {0}, timeout_ms);
      if (qt.ret <= 0) {  // no reply at this rate: QT, drain, next rate
        l.write("QT\n");
        l.drain(urgl::kMaxTimeoutMs);
        continue;
      }
      answered_at_ = rate;
      if (qt.lines.front() == "E") {
        scip11_seen_ = true;
        l.drain(urgl::kMaxTimeoutMs);
        const urgl::Response sw = urgl::scip_response(l, "SCIP2.0\n", {0}, kReplyMs);
        EXPECT_GT(sw.ret, 0) << sw.error;
        l.drain(urgl::kMaxTimeoutMs);
      } else {
        EXPECT_THAT(qt.lines, ElementsAre("00P", "")) << "receive_buffer must read \"00P\"";
      }
      if (rate != requested) {  // change_sensor_baudrate
        char ss[16];
        std::snprintf(ss, sizeof ss, "SS%06d\n", requested);
        const urgl::Response r = urgl::scip_response(l, ss, {0, 3, 4}, kReplyMs);
        EXPECT_GT(r.ret, 0) << r.error;
        EXPECT_TRUE(l.set_baud(requested));
        l.drain(urgl::kMaxTimeoutMs);
        usleep(150000);
      }
      return true;
    }
    return false;
  }

  std::map<std::string, long> urg_open() {
    urgl::Link& l = *link_;
    const int requested = 115200;  // open_urg_sensor.c's default
    if (!connect_urg_device(requested, urgl::kMaxTimeoutMs)) {
      EXPECT_TRUE(connect_urg_device(requested, kReplyMs)) << "URG_NOT_DETECT_BAUDRATE_ERROR";
    }
    EXPECT_EQ(scip11_seen_, model_.boots_in_scip11);
    const urgl::Response pp = urgl::scip_response(l, "PP\n", {0}, kReplyMs);
    EXPECT_GE(pp.ret, 10) << pp.error << " (receive_parameter needs PP_RESPONSE_LINES = 10)";
    std::map<std::string, long> params;
    for (const std::string& line : pp.lines) {
      for (const char* key : {"DMIN:", "DMAX:", "ARES:", "AMIN:", "AMAX:", "AFRT:", "SCAN:"}) {
        if (line.rfind(key, 0) == 0) params[key] = std::strtol(line.c_str() + 5, nullptr, 10);
      }
    }
    EXPECT_EQ(params.size(), 7u) << "receive_parameter needs all 7 keys (received_bits 0x7f)";
    return params;
  }

  void expect_scan(const urgl::Data& d, long first, long last, bool intensity) {
    ASSERT_TRUE(d.error.empty()) << d.error;
    ASSERT_EQ(static_cast<long>(d.values.size()), (last - first + 1) * (intensity ? 2 : 1));
    for (long s = first; s <= last; ++s) {
      const std::size_t i = static_cast<std::size_t>(s - first) * (intensity ? 2 : 1);
      ASSERT_EQ(d.values[i], expected_mm(static_cast<int>(s), model_)) << "step " << s;
      if (intensity && s % 50 != 0) {  // no echo: the emulator reports intensity 0
        ASSERT_EQ(d.values[i + 1], 500 + s) << "intensity of step " << s;
      }
    }
    EXPECT_GE(d.timestamp, 0);
  }

  int urg_timeout(const std::map<std::string, long>& p) const {
    const long scan_usec = 1000L * 1000L * 60L / p.at("SCAN:");
    return std::max<int>(static_cast<int>(scan_usec >> 6), kReplyMs);  // receive_parameter
  }

  EmulatedModel model_;
  int answered_at_{0};  // [bit/s] the rate at which QT was answered
  bool scip11_seen_{false};
  std::unique_ptr<ScipEmulator> emu_;
  std::optional<urgl::Link> link_;
};

// samples/c/get_distance.c: urg_open, urg_start_measurement(URG_DISTANCE, URG_SCAN_INFINITY, 0)
// = "MD<AMIN><AMAX>01000", 10 × urg_get_distance, urg_close (QT, then drain).
TEST_P(UrgLibrary, GetDistanceSample) {
  auto p = urg_open();
  ASSERT_EQ(p.size(), 7u);
  EXPECT_EQ(p["AMIN:"], model_.pp.amin);
  EXPECT_EQ(p["AMAX:"], model_.pp.amax);
  EXPECT_EQ(p["AFRT:"], model_.pp.afrt);
  char md[32];
  std::snprintf(md, sizeof md, "MD%04ld%04ld%02d%01d%02d\n", p["AMIN:"], p["AMAX:"], 1, 0, 0);
  ASSERT_TRUE(link_->write(md));
  long last_ts = -1;
  for (int i = 0; i < 10; ++i) {
    const urgl::Data d = urgl::receive_data(*link_, false, urg_timeout(p));
    expect_scan(d, p["AMIN:"], p["AMAX:"], false);
    EXPECT_EQ(d.echo, std::string(md, 15)) << "remaining-scans digits stay 00 when unlimited";
    EXPECT_GT(d.timestamp, last_ts);
    last_ts = d.timestamp;
  }
  // urg_close → ignore_receive_data_with_qt: QT, then everything until silence. The QT reply
  // must be in there and nothing may follow it (the emulator stopped streaming).
  link_->write("QT\n");
  const auto tail = link_->drain(urgl::kMaxTimeoutMs);
  const auto qt = std::find(tail.begin(), tail.end(), "QT");
  ASSERT_NE(qt, tail.end());
  EXPECT_THAT(std::vector<std::string>(qt, tail.end()), ElementsAre("QT", "00P", ""));
  EXPECT_EQ(link_->overlong, 0) << "a line longer than urg_library's 71-character buffer";
  // What the emulator heard at its own rate (bytes at a wrong rate are ignored, not heard):
  // the open sequence ends with QT [SCIP2.0] [SS115200], then PP, MD, QT. (Before it, a QT
  // answered later than urg_library's 140 ms makes it try the next rate: a timing matter.)
  std::vector<std::string> tail_expected = {"QT"};
  if (model_.boots_in_scip11) tail_expected.push_back("SCIP2.0");
  if (GetParam().pty && model_.serial_bit_rates) {
    EXPECT_EQ(answered_at_, 19200) << "a URG-04LX boots at 19200 bit/s and hears nothing else";
    EXPECT_GT(emu_->counters().wrong_rate_bytes, 0u);
  }
  if (answered_at_ != 115200) tail_expected.push_back("SS115200");
  tail_expected.insert(tail_expected.end(), {"PP", std::string(md, 15), "QT"});
  const auto heard = emu_->received_commands();
  ASSERT_GE(heard.size(), tail_expected.size() + 1);
  EXPECT_EQ(heard.front(), "") << "urg_library starts with an empty line";
  EXPECT_EQ(
      std::vector<std::string>(heard.end() - static_cast<long>(tail_expected.size()), heard.end()),
      tail_expected);
}

// urg_stop_measurement: QT while scans stream, then receive_data until the QT reply (URG_STOP),
// which must end with its empty line; every message before it must be a complete scan.
TEST_P(UrgLibrary, StopMeasurementWhileStreaming) {
  auto p = urg_open();
  ASSERT_TRUE(link_->write("MD0100020002001\n"));  // 101 steps, cluster 2, interval 0, 1 scan
  const urgl::Data one = urgl::receive_data(*link_, false, urg_timeout(p));
  ASSERT_TRUE(one.error.empty()) << one.error;
  EXPECT_EQ(one.echo, "MD0100020002000") << "the last scan says 00 remaining";
  EXPECT_EQ(one.values.size(), 51u) << "ceil(101 / 2) clusters";
  ASSERT_TRUE(link_->write("MD0000002001000\n"));
  ASSERT_TRUE(urgl::receive_data(*link_, false, urg_timeout(p)).error.empty());
  ASSERT_TRUE(link_->write("QT\n"));
  bool stopped = false;
  for (int i = 0; i < 50 && !stopped; ++i) {
    const urgl::Data d = urgl::receive_data(*link_, false, urg_timeout(p));
    ASSERT_TRUE(d.error.empty()) << d.error;
    stopped = d.stop;
  }
  EXPECT_TRUE(stopped);
  EXPECT_THAT(link_->drain(urgl::kMaxTimeoutMs), ::testing::IsEmpty());
}

// samples/c/get_distance_handshake.c: urg_laser_on ("BM", accepts 00 and 02), then single
// scans "GD<first><last>01" read with receive_data's single-scan rule ("00" + data).
TEST_P(UrgLibrary, GetDistanceHandshakeSample) {
  auto p = urg_open();
  const urgl::Response bm = urgl::scip_response(*link_, "BM\n", {0, 2}, kReplyMs);
  EXPECT_GT(bm.ret, 0) << bm.error;
  char gd[32];
  std::snprintf(gd, sizeof gd, "GD%04ld%04ld%02d\n", p["AMIN:"], p["AMAX:"], 1);
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(link_->write(gd));
    expect_scan(urgl::receive_data(*link_, true, urg_timeout(p)), p["AMIN:"], p["AMAX:"], false);
  }
  // A second BM while the laser is on answers 02, which urg_laser_on also accepts.
  const urgl::Response again = urgl::scip_response(*link_, "BM\n", {0, 2}, kReplyMs);
  EXPECT_THAT(again.lines, ElementsAre(StartsWith("02"), "")) << again.error;
}

// samples/c/get_distance_intensity.c: "ME<AMIN><AMAX>01000"; each step is 3 + 3 characters.
// Models without intensity refuse it, which urg_library reports as URG_INVALID_RESPONSE.
TEST_P(UrgLibrary, GetDistanceIntensitySample) {
  auto p = urg_open();
  char me[32];
  std::snprintf(me, sizeof me, "ME%04ld%04ld01000\n", p["AMIN:"], p["AMAX:"]);
  ASSERT_TRUE(link_->write(me));
  const urgl::Data d = urgl::receive_data(*link_, false, urg_timeout(p));
  if (!model_.has_intensity) {
    EXPECT_THAT(d.error, HasSubstr("URG_INVALID_RESPONSE"));
    return;
  }
  expect_scan(d, p["AMIN:"], p["AMAX:"], true);
  expect_scan(urgl::receive_data(*link_, false, urg_timeout(p)), p["AMIN:"], p["AMAX:"], true);
}

// samples/c/get_multiecho.c / get_multiecho_intensity.c: "ND…01000" / "NE…01000"; a step's
// further echoes follow it, each behind '&' (receive_length_data), at most URG_MAX_ECHO = 3.
// urg_node's probe (isMultiEchoSupported) is one "HD" scan after BM. Models without multi-echo
// answer 0E, which urg_library reports as URG_INVALID_RESPONSE and urg_node as "not supported".
TEST_P(UrgLibrary, GetMultiEchoSamples) {
  auto p = urg_open();
  for (const char* cmd : {"ND", "NE"}) {
    const bool intensity = cmd[1] == 'E';
    char nd[32];
    std::snprintf(nd, sizeof nd, "%s%04ld%04ld01000\n", cmd, p["AMIN:"], p["AMAX:"]);
    ASSERT_TRUE(link_->write(nd));
    const urgl::Data d = urgl::receive_data(*link_, false, urg_timeout(p));
    if (!model_.has_multi_echo || (intensity && !model_.has_intensity)) {
      EXPECT_THAT(d.error, HasSubstr("URG_INVALID_RESPONSE")) << cmd;
      link_->write("QT\n");  // ignore_receive_data_with_qt, as urg_library does on an error
      link_->drain(urgl::kMaxTimeoutMs);
      continue;
    }
    ASSERT_TRUE(d.error.empty()) << cmd << ": " << d.error;
    ASSERT_EQ(static_cast<long>(d.echoes.size()), p["AMAX:"] - p["AMIN:"] + 1) << cmd;
    for (long s = p["AMIN:"]; s <= p["AMAX:"]; ++s) {
      const auto& e = d.echoes[static_cast<std::size_t>(s - p["AMIN:"])];
      const std::size_t extra = s % 21 == 0 ? 2 : s % 7 == 0 ? 1 : 0;
      ASSERT_EQ(e.size(), 1 + extra) << cmd << " step " << s;
      EXPECT_EQ(e[0], expected_mm(static_cast<int>(s), model_));
      for (std::size_t k = 0; k < extra; ++k) {
        EXPECT_EQ(e[1 + k], 5000 + 1000 * static_cast<long>(k) + s);
        if (intensity) {
          EXPECT_EQ(d.echo_intensities[static_cast<std::size_t>(s - p["AMIN:"])][1 + k],
                    50 + static_cast<long>(k));
        }
      }
    }
    link_->write("QT\n");
    link_->drain(urgl::kMaxTimeoutMs);
  }
  EXPECT_GT(urgl::scip_response(*link_, "BM\n", {0, 2}, kReplyMs).ret, 0);
  char hd[32];
  std::snprintf(hd, sizeof hd, "HD%04ld%04ld01\n", p["AMIN:"], p["AMAX:"]);
  ASSERT_TRUE(link_->write(hd));
  const urgl::Data one = urgl::receive_data(*link_, true, urg_timeout(p));
  if (model_.has_multi_echo) {
    ASSERT_TRUE(one.error.empty()) << one.error;
    EXPECT_EQ(static_cast<long>(one.echoes.size()), p["AMAX:"] - p["AMIN:"] + 1);
  } else {
    EXPECT_THAT(one.error, HasSubstr("URG_INVALID_RESPONSE"));
  }
  EXPECT_EQ(link_->overlong, 0);
}

// samples/c/sensor_parameter.c: VV (urg_sensor_product_type/serial_id/firmware_version need
// ≥ VV_RESPONSE_LINES = 7 and the PROD:/SERI:/FIRM: tokens), II (urg_sensor_status/state need
// exactly II_RESPONSE_LINES = 9 and STAT:/MESM:; urg_is_stable wants "Sensor works well").
// The firmware version is what copy_token cuts at the first ' ' or else '(' (urg_sensor.c): a
// space anywhere in the FIRM line would cut it there ("1.1.3(safenav"), so it must read as a
// bare version number.
TEST_P(UrgLibrary, SensorParameterSample) {
  urg_open();
  const urgl::Response vv = urgl::scip_response(*link_, "VV\n", {0}, kReplyMs);
  EXPECT_GE(vv.ret, 7) << vv.error;
  for (const char* key : {"VEND:", "PROD:", "FIRM:", "PROT:", "SERI:"}) {
    EXPECT_TRUE(std::any_of(vv.lines.begin(), vv.lines.end(), [&](const std::string& l) {
      return l.rfind(key, 0) == 0 && l.find(';') != std::string::npos;
    })) << key;
  }
  const std::string firmware = urgl::copy_token(vv.lines, "FIRM:", " (");
  EXPECT_THAT(firmware, ::testing::MatchesRegex("[0-9]+(\\.[0-9]+)+"))
      << "urg_sensor_firmware_version";
  EXPECT_THAT(urgl::copy_token(vv.lines, "PROD:", ";"), HasSubstr(model_.name))
      << "urg_sensor_product_type";
  EXPECT_THAT(urgl::copy_token(vv.lines, "SERI:", ";"), StartsWith("H")) << "urg_sensor_serial_id";
  const urgl::Response ii = urgl::scip_response(*link_, "II\n", {0}, kReplyMs);
  EXPECT_EQ(ii.ret, 9) << ii.error;
  EXPECT_TRUE(std::any_of(ii.lines.begin(), ii.lines.end(), [](const std::string& l) {
    return l.rfind("STAT:Sensor works well", 0) == 0;
  }));
  EXPECT_TRUE(std::any_of(ii.lines.begin(), ii.lines.end(),
                          [](const std::string& l) { return l.rfind("MESM:", 0) == 0; }));
  EXPECT_EQ(link_->overlong, 0);
}

// samples/c/sync_time_stamp.c: urg_start_time_stamp_mode (TM0), urg_time_stamp (TM1: status
// "00P" then a 5-character line), urg_stop_time_stamp_mode (TM2). The sensor clock advances.
TEST_P(UrgLibrary, SyncTimeStampSample) {
  urg_open();
  EXPECT_GT(urgl::scip_response(*link_, "TM0\n", {0}, kReplyMs).ret, 0);
  long previous = -1;
  for (int i = 0; i < 3; ++i) {
    const urgl::Response tm1 = urgl::scip_response(*link_, "TM1\n", {0}, kReplyMs);
    ASSERT_GE(tm1.lines.size(), 2u) << tm1.error;
    EXPECT_EQ(tm1.lines[0], "00P");
    ASSERT_EQ(tm1.lines[1].size(), 5u);
    const long t = urgl::decode(std::string_view(tm1.lines[1]).substr(0, 4));
    EXPECT_GE(t, previous);
    previous = t;
    usleep(20000);
  }
  EXPECT_GT(urgl::scip_response(*link_, "TM2\n", {0}, kReplyMs).ret, 0);
}

// change_sensor_baudrate's SS: accepts 00, 03 (already at that rate) and 04 (not this model).
TEST_P(UrgLibrary, BaudRateChange) {
  urg_open();
  auto status = [](const char* code) { return std::string(code) + urgl::checksum(code); };
  const urgl::Response ss = urgl::scip_response(*link_, "SS057600\n", {0, 3, 4}, kReplyMs);
  ASSERT_GT(ss.ret, 0) << ss.error;
  if (model_.serial_bit_rates) {
    EXPECT_EQ(ss.lines[0], status("00"));
    ASSERT_TRUE(link_->set_baud(57600)) << "the host follows after the reply";
  } else {
    EXPECT_EQ(ss.lines[0], status("04")) << "no RS-232C on this model";
  }
  const urgl::Response same = urgl::scip_response(*link_, "SS057600\n", {0, 3, 4}, kReplyMs);
  ASSERT_GT(same.ret, 0) << same.error;
  EXPECT_EQ(same.lines[0], status(model_.serial_bit_rates ? "03" : "04"));
  // Still talking after the change: PP at the new rate.
  EXPECT_GE(urgl::scip_response(*link_, "PP\n", {0}, kReplyMs).ret, 10);
}

INSTANTIATE_TEST_SUITE_P(Models, UrgLibrary,
                         ::testing::Values(Case{"urg-04lx", true}, Case{"utm-30lx", true},
                                           Case{"utm-30lx", false}, Case{"ust-10lx", false}),
                         [](const auto& info) {
                           std::string n =
                               std::string(info.param.model) + (info.param.pty ? "_pty" : "_tcp");
                           std::replace(n.begin(), n.end(), '-', '_');
                           return n;
                         });

}  // namespace
}  // namespace safenav::hardware::scip
