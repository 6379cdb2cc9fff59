// Replays libsegwayrmp's exact frames (segwayrmp/libsegwayrmp src/segwayrmp.cc: connect,
// resetAllIntegrators, move, set*, shutdown; src/impl/rmp_io.cc: sendPacket) to RmpEmulator over
// its pty, and reads the status stream by libsegwayrmp's rules (rmp_io.cc RMPIO::getPacket,
// segwayrmp.cc ParsePacket_/ProcessPacket_), re-implemented here from those facts. If these pass,
// libsegwayrmp (and the segway_rmp ROS node on top of it) works against the emulator unchanged.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstring>
#include <numbers>
#include <set>
#include <vector>

#include "rmp_link_fixture.hpp"

namespace safenav::hardware::rmp {
namespace {

using test::eventually;

/// RMPIO::computeChecksum: 16-bit sum of bytes 0..16, high byte folded in twice, negated.
std::uint8_t lsr_checksum(const std::uint8_t* b) {
  unsigned short sum = 0;
  for (int i = 0; i < 17; ++i) sum = static_cast<unsigned short>(sum + b[i]);
  for (int k = 0; k < 2; ++k) sum = static_cast<unsigned short>((sum & 0xFF) + (sum >> 8));
  return static_cast<std::uint8_t>((~sum + 1) & 0xFF);
}

/// What libsegwayrmp keeps per cycle (SegwayStatus), in its units: deg, deg/s, m, m/s, V.
struct LsrStatus {
  float pitch{0}, yaw_rate{0}, left_wheel_speed{0}, right_wheel_speed{0}, servo_frames{0};
  float integrated_forward_position{0}, integrated_turn_position{0};
  float ui_battery_voltage{0}, powerbase_battery_voltage{0};
  float commanded_velocity{0}, commanded_yaw_rate{0};
  int operational_mode{0}, controller_gain_schedule{0}, motor_status{0};
  std::set<int> ids;  // which messages of 0x0400..0x0407, 0x0680 this cycle carried
};

/// libsegwayrmp on a serial port (SerialRMPIO over /dev/ttyUSBn): raw 460800 8N1.
class LsrClient {
 public:
  explicit LsrClient(const std::string& path) {
    fd_ = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (fd_ < 0) return;
    termios t{};
    ::tcgetattr(fd_, &t);
    ::cfmakeraw(&t);
    ::cfsetspeed(&t, B460800);
    ::tcsetattr(fd_, TCSANOW, &t);
  }
  ~LsrClient() {
    if (fd_ >= 0) ::close(fd_);
  }
  bool ok() const { return fd_ >= 0; }

  /// RMPIO::sendPacket: F0 55 <channel = 0> 00 00 00 <id hi> <id lo> 00 <data 0..7> <sum>.
  void send(std::uint16_t id, std::array<std::uint8_t, 8> data) {
    std::uint8_t f[18] = {0xF0,
                          0x55,
                          0x00,
                          0,
                          0,
                          0,
                          static_cast<std::uint8_t>(id >> 8),
                          static_cast<std::uint8_t>(id & 0xFF),
                          0};
    std::memcpy(f + 9, data.data(), 8);
    f[17] = lsr_checksum(f);
    ASSERT_EQ(::write(fd_, f, 18), 18);
  }
  /// SegwayRMP::moveCounts/move: velocity and turn counts truncated to short, rest zero.
  void move(float linear_mps, float angular_dps) {
    const auto lv = static_cast<short>(linear_mps * 332.0f);  // mps_to_counts_ (rmp200)
    const auto av = static_cast<short>(angular_dps * 7.8f);   // dps_to_counts_
    send(0x0413,
         {static_cast<std::uint8_t>((lv & 0xFF00) >> 8), static_cast<std::uint8_t>(lv & 0xFF),
          static_cast<std::uint8_t>((av & 0xFF00) >> 8), static_cast<std::uint8_t>(av & 0xFF), 0, 0,
          0, 0});
  }
  /// The set* configuration packets: zero motion, data[5] = command, data[6] = 0, data[7] = value.
  void configure(std::uint8_t command, std::uint8_t value) {
    send(0x0413, {0, 0, 0, 0, 0, command, 0, value});
  }
  /// set*ScaleFactor: clamp to [0, 1], × 16 (× 256 for the current limit), floor, low byte only.
  static std::uint8_t scale(double s, double full) {
    return static_cast<std::uint8_t>(
        static_cast<short>(std::floor(std::clamp(s, 0.0, 1.0) * full)) & 0xFF);
  }
  void reset_all_integrators() {  // four packets, one bit each
    for (std::uint8_t bit : {0x01, 0x02, 0x04, 0x08}) configure(0x32, bit);
  }

  /// Reads for up to `seconds`, returning the cycles completed (ProcessPacket_: one per 0x0407).
  std::vector<LsrStatus> read_cycles(double seconds) {
    std::vector<LsrStatus> cycles;
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < end) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 20) <= 0) continue;
      std::uint8_t buf[512];
      const ssize_t n = ::read(fd_, buf, sizeof buf);
      for (ssize_t i = 0; i < n; ++i) push(buf[i], &cycles);
    }
    return cycles;
  }
  int checksum_mismatches{0};  // getPacket's "Checksum mismatch" (error 2)

 private:
  // RMPIO::getPacket: hunt for F0, then 55, then AA or BB (else restart), then take 15 bytes.
  void push(std::uint8_t b, std::vector<LsrStatus>* cycles) {
    if (index_ == 0 && b != 0xF0) return;
    if (index_ == 1 && b != 0x55) {
      index_ = 0;
      return push(b, cycles);
    }
    if (index_ == 2 && b != 0xAA && b != 0xBB) {
      index_ = 0;
      return push(b, cycles);
    }
    packet_[index_++] = b;
    if (index_ < 18) return;
    index_ = 0;
    if (packet_[17] != lsr_checksum(packet_)) {
      ++checksum_mismatches;
      return;
    }
    const int id = ((packet_[4] << 3) | ((packet_[5] >> 5) & 7)) & 0x0FFF;
    if (parse(packet_[2], id, packet_ + 9)) {
      cycles->push_back(current_);
      current_ = {};
    }
  }
  static short s16(const std::uint8_t* d) { return static_cast<short>((d[0] << 8) | d[1]); }
  static unsigned u16(const std::uint8_t* d) { return static_cast<unsigned>((d[0] << 8) | d[1]); }
  static int i32(const std::uint8_t* d) {  // getInt: low word first, each word big-endian
    return static_cast<int>(static_cast<std::uint32_t>(u16(d + 2)) << 16 | u16(d));
  }
  // ParsePacket_: channel B ignored; true when 0x0407 completed the cycle.
  bool parse(std::uint8_t channel, int id, const std::uint8_t* d) {
    if (channel == 0xBB) return false;
    current_.ids.insert(id);
    switch (id) {
      case 0x0401:
        current_.pitch = s16(d) / 7.8f;
        break;
      case 0x0402:
        current_.left_wheel_speed = s16(d) / 332.0f;
        current_.right_wheel_speed = s16(d + 2) / 332.0f;
        current_.yaw_rate = s16(d + 4) / 7.8f;
        current_.servo_frames = static_cast<float>(u16(d + 6) * 0.01);
        break;
      case 0x0404:
        current_.integrated_forward_position = i32(d) / 33215.0f;
        current_.integrated_turn_position = i32(d + 4) / 112644.0f * 360.0f;
        break;
      case 0x0406:
        current_.operational_mode = s16(d);
        current_.controller_gain_schedule = s16(d + 2);
        current_.ui_battery_voltage = static_cast<float>(u16(d + 4) * 0.0125 + 1.4);
        current_.powerbase_battery_voltage = static_cast<float>(u16(d + 6) / 4.0);
        break;
      case 0x0407:
        current_.commanded_velocity = static_cast<float>(s16(d)) / 332.0f;
        current_.commanded_yaw_rate = static_cast<float>(s16(d + 2)) / 1024.0f;
        return true;
      case 0x0680:
        current_.motor_status = d[3] == 0x80 ? 1 : 0;
        break;
      default:
        break;
    }
    return false;
  }

  int fd_{-1};
  std::uint8_t packet_[18]{};
  int index_{0};
  LsrStatus current_;
};

struct LsrLink {
  LsrLink() {
    RmpEmulatorConfig ec;
    ec.model = RmpModelParams::ideal();  // LSR's readings are compared with the ground truth
    ec.pty_link = test::unique_link("lsr");
    emulator = std::make_unique<RmpEmulator>(ec);
    client = std::make_unique<LsrClient>(ec.pty_link);
  }
  std::unique_ptr<RmpEmulator> emulator;
  std::unique_ptr<LsrClient> client;
};

// connect(true) + segwayrmp_example.cc: reset integrators, operational mode, move(0.1, 0)
// every 100 ms. Every cycle must parse (no checksum mismatch), carry 0x0400..0x0407 and 0x0680,
// say "Motors Enabled", and the decoded motion must match the emulator's ground truth.
TEST(LibSegwayRmp, ExampleProgramDrivesTheBase) {
  LsrLink l;
  ASSERT_TRUE(l.client->ok());
  l.client->reset_all_integrators();
  l.client->configure(0x10, 1);  // setOperationalMode(tractor)
  ASSERT_TRUE(eventually([&] { return l.emulator->snapshot().model.configs_applied >= 5; }));
  std::vector<LsrStatus> cycles;
  for (int i = 0; i < 15; ++i) {
    l.client->move(0.1f, 0.0f);
    const auto c = l.client->read_cycles(0.1);
    cycles.insert(cycles.end(), c.begin(), c.end());
  }
  ASSERT_GE(cycles.size(), 20u);
  EXPECT_EQ(l.client->checksum_mismatches, 0);
  for (std::size_t i = 1; i < cycles.size(); ++i) {  // the first may have started mid-cycle
    const LsrStatus& c = cycles[i];
    for (int id = 0x0400; id <= 0x0407; ++id) ASSERT_TRUE(c.ids.count(id)) << std::hex << id;
    ASSERT_TRUE(c.ids.count(0x0680));
    EXPECT_EQ(c.motor_status, 1) << "LSR shows \"E-Stopped\" unless 0x0680 data[3] == 0x80";
    EXPECT_EQ(c.operational_mode, 1);
    EXPECT_NEAR(c.powerbase_battery_voltage, 76.0, 0.5);
    if (i > 1) {  // +0.01 s per cycle (more if the emulator skipped a late cycle)
      EXPECT_GE(c.servo_frames - cycles[i - 1].servo_frames, 0.0099f);
    }
  }
  const LsrStatus& moving = cycles.back();
  EXPECT_FLOAT_EQ(moving.commanded_velocity, 33.0f / 332.0f) << "(short)(0.1 × 332) = 33 counts";
  EXPECT_NEAR(moving.left_wheel_speed, 33.0 / 332.0, 1.0 / 332.0);
  EXPECT_NEAR(moving.right_wheel_speed, 33.0 / 332.0, 1.0 / 332.0);
  // No more commands: the base stops on its 0.4 s timeout; then LSR's integrated position is
  // the emulator's true displacement (to the 1/33215 m count).
  ASSERT_TRUE(eventually([&] { return l.emulator->snapshot().velocity.v == 0.0; }));
  cycles = l.client->read_cycles(0.2);
  ASSERT_FALSE(cycles.empty());
  const auto truth = l.emulator->snapshot();
  EXPECT_NEAR(cycles.back().integrated_forward_position, truth.pose.x, 2.0 / 33215.0);
  EXPECT_GT(cycles.back().integrated_forward_position, 0.05);
  EXPECT_EQ(cycles.back().left_wheel_speed, 0.0f);
}

// The turn sign: move(0, +30) is "positive to the left" (segwayrmp.h). The emulated base turns
// counter-clockwise, and what libsegwayrmp and the segway_rmp node read back (yaw rate and
// integrated turn position, used by the node unchanged as REP-103 yaw) is positive too.
TEST(LibSegwayRmp, PositiveTurnIsLeftAndReadsBackPositive) {
  LsrLink l;
  ASSERT_TRUE(l.client->ok());
  l.client->reset_all_integrators();
  std::vector<LsrStatus> cycles;
  for (int i = 0; i < 20; ++i) {
    l.client->move(0.0f, 30.0f);  // (short)(30 × 7.8) = 234 counts
    const auto c = l.client->read_cycles(0.1);
    cycles.insert(cycles.end(), c.begin(), c.end());
  }
  ASSERT_FALSE(cycles.empty());
  const LsrStatus& turning = cycles.back();
  EXPECT_NEAR(turning.yaw_rate, 30.0, 0.2) << "234 counts / 7.8 = 30 deg/s";
  EXPECT_NEAR(l.emulator->snapshot().velocity.omega, 234.0 / 7.8 * std::numbers::pi / 180.0, 1e-3)
      << "the base turns left (CCW) at the commanded rate";
  EXPECT_NEAR(turning.commanded_yaw_rate, 234.0 / 1024.0, 1e-6) << "LSR's /1024 reading of 0x0407";
  ASSERT_TRUE(eventually([&] { return l.emulator->snapshot().velocity.omega == 0.0; }));
  cycles = l.client->read_cycles(0.2);
  ASSERT_FALSE(cycles.empty());
  const auto truth = l.emulator->snapshot();
  EXPECT_GT(truth.pose.yaw, 0.3) << "the base turned left (CCW)";
  EXPECT_GT(cycles.back().integrated_turn_position, 10.0);
  EXPECT_NEAR(cycles.back().integrated_turn_position * std::numbers::pi / 180.0, truth.pose.yaw,
              2.0 * 2.0 * std::numbers::pi / 112644.0);
}

// Every set* call of libsegwayrmp, byte for byte, and what the base makes of it.
TEST(LibSegwayRmp, ConfigurationCommandsAreObeyed) {
  LsrLink l;
  ASSERT_TRUE(l.client->ok());
  auto snap = [&] { return l.emulator->snapshot(); };
  auto applied = [&](std::uint64_t n) {
    return eventually([&] { return snap().model.configs_applied >= n; });
  };
  l.client->configure(0x0A, LsrClient::scale(0.5, 16));  // setMaxVelocityScaleFactor(0.5)
  l.client->configure(0x0B, LsrClient::scale(0.25, 16));
  l.client->configure(0x0C, LsrClient::scale(0.75, 16));
  l.client->configure(0x0E, LsrClient::scale(0.5, 256));
  l.client->configure(0x0D, 2);  // setControllerGainSchedule(heavy)
  ASSERT_TRUE(applied(5));
  EXPECT_EQ(snap().velocity_scale, 0.5);
  EXPECT_EQ(snap().acceleration_scale, 0.25);
  EXPECT_EQ(snap().turn_scale, 0.75);
  EXPECT_EQ(snap().current_limit_scale, 0.5);
  EXPECT_EQ(snap().gain, GainSchedule::Heavy);
  auto cycles = l.client->read_cycles(0.2);
  ASSERT_FALSE(cycles.empty());
  EXPECT_EQ(cycles.back().controller_gain_schedule, 2);
  // setCurrentLimitScaleFactor(1.0): 256 does not fit LSR's single byte and goes out as 0.
  EXPECT_EQ(LsrClient::scale(1.0, 256), 0);
  l.client->configure(0x0E, LsrClient::scale(1.0, 256));
  ASSERT_TRUE(applied(6));
  EXPECT_EQ(snap().current_limit_scale, 0.0);
  // setBalanceModeLocking(true), then setOperationalMode(balanced) is refused.
  l.client->configure(0x0F, 1);
  ASSERT_TRUE(applied(7));
  EXPECT_TRUE(snap().balance_lockout);
  const auto rejected = snap().model.configs_rejected;
  l.client->configure(0x10, 2);
  ASSERT_TRUE(eventually([&] { return snap().model.configs_rejected > rejected; }));
  cycles = l.client->read_cycles(0.2);
  ASSERT_FALSE(cycles.empty());
  EXPECT_EQ(cycles.back().operational_mode, 1);
  // setOperationalMode(power_down): the base is disabled, LSR reads mode 0 and "E-Stopped".
  l.client->configure(0x10, 3);
  ASSERT_TRUE(eventually([&] { return snap().mode == OperationalMode::Disabled; }));
  cycles = l.client->read_cycles(0.2);
  ASSERT_FALSE(cycles.empty());
  EXPECT_EQ(cycles.back().operational_mode, 0);
  EXPECT_EQ(cycles.back().motor_status, 0);
}

// shutdown(): 0x0412 with all-zero data powers the base down.
TEST(LibSegwayRmp, ShutdownPacketDisablesTheBase) {
  LsrLink l;
  ASSERT_TRUE(l.client->ok());
  ASSERT_NE(l.emulator->snapshot().mode, OperationalMode::Disabled);
  l.client->send(0x0412, {});
  ASSERT_TRUE(eventually([&] { return l.emulator->snapshot().model.shutdowns == 1; }));
  EXPECT_EQ(l.emulator->snapshot().mode, OperationalMode::Disabled);
  EXPECT_EQ(l.emulator->snapshot().host_frames_bad, 0u);
}

}  // namespace
}  // namespace safenav::hardware::rmp
