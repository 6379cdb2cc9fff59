#pragma once
// Segway RMP 200 ("RMP classic") protocol constants. Every number comes from the public
// drivers that quote Segway's interface guide: ORCA's rmpdefs.h (naderman/orca-robotics,
// hydrosegwayrmpacfr), libsegwayrmp (segwayrmp/libsegwayrmp) and Player's rmp driver
// (playerproject/player); docs/hardware.md lists the versions read and the choices made.

#include <cstdint>
#include <numbers>

namespace safenav::hardware::rmp {

/// CAN identifiers (11-bit, standard frames).
namespace can_id {
inline constexpr std::uint16_t kStatusFirst = 0x0400;  ///< first of the 100 Hz cycle
inline constexpr std::uint16_t kPitchRoll = 0x0401;
inline constexpr std::uint16_t kWheelSpeedYawRate = 0x0402;
inline constexpr std::uint16_t kWheelIntegrators = 0x0403;
inline constexpr std::uint16_t kForeAftYawIntegrators = 0x0404;
inline constexpr std::uint16_t kMotorTorque = 0x0405;
inline constexpr std::uint16_t kModeBattery = 0x0406;
inline constexpr std::uint16_t kCommandEcho = 0x0407;  ///< last of the cycle (LSR "complete")
inline constexpr std::uint16_t kCuStatus = 0x0680;
inline constexpr std::uint16_t kUiHeartbeat = 0x0688;  ///< UI -> CU; drivers ignore it
inline constexpr std::uint16_t kShutdown = 0x0412;     ///< host -> RMP power down
inline constexpr std::uint16_t kCommand = 0x0413;      ///< host -> RMP motion + configuration
}  // namespace can_id

/// RMP 200 / 400 scale factors (RMP 50/100 differ; not supported here).
namespace rmp200 {
inline constexpr double kCountsPerMps = 332.0;            ///< wheel speed and velocity command
inline constexpr double kCountsPerMetre = 33215.0;        ///< integrated distances
inline constexpr double kCountsPerRevolution = 112644.0;  ///< integrated yaw
inline constexpr double kCountsPerNm = 1094.0;            ///< motor torque
inline constexpr double kCountsPerDeg = 7.8;              ///< pitch, roll, rates (also per deg/s)
inline constexpr double kCountsPerRad = kCountsPerDeg * 180.0 / std::numbers::pi;
/// Project decision (devices.md §5.3): turn command counts = deg/s x 7.8, as LSR and Player.
inline constexpr double kTurnCountsPerRadPerSec = kCountsPerRad;
inline constexpr std::int16_t kMaxVelocityCounts = 1176;  ///< = 8 mph = 3.54 m/s
inline constexpr std::int16_t kMaxTurnCounts = 1024;      ///< standard firmware
inline constexpr double kServoFramePeriod = 0.01;         ///< [s] per status cycle (100 Hz)
inline constexpr double kWheelSeparation = 0.54;          ///< [m] (Player/ORCA odometry)
inline constexpr double kMinBaseBatteryVoltage = 66.0;    ///< [V] ORCA RMP_BASE_MIN_VOLTAGE
inline constexpr double kMinUiBatteryVoltage = 6.0;       ///< [V] ORCA RMP_UI_MIN_VOLTAGE
inline constexpr double kCommandTimeout = 0.4;            ///< [s] base zeroes motion after this
inline constexpr double kMinCommandInterval = 0.010;      ///< [s] SEGFORUM window
inline constexpr double kMaxCommandInterval = 0.300;      ///< [s]
inline constexpr int kUsbBaud = 460800;                   ///< [bit/s] FTDI link
inline constexpr int kCanBitrate = 500000;                ///< [bit/s] set with `ip link`
}  // namespace rmp200

}  // namespace safenav::hardware::rmp
