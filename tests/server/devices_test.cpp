// open_devices() and the --base / --laser spellings: what is accepted, what is refused and how
// the refusal reads, and that real drivers pointed at absent devices hold the robot stopped.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <stdexcept>

#include "maps/default_map.hpp"
#include "maps/occupancy_map.hpp"
#include "server/runtime/devices.hpp"
#include "server/runtime/runtime_config.hpp"

namespace safenav::server {
namespace {

using hardware::BaseState;
using hardware::LinkState;
using ::testing::HasSubstr;

template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no exception)";
}

TEST(DeviceSpecs, AcceptsTheDeviceEmulatorSpellingAndTheLongForms) {
  const BaseSpec emu = parse_base_spec("rmp:/tmp/rmp0");
  EXPECT_EQ(emu.kind, BaseSpec::Kind::RmpSerial);
  EXPECT_EQ(emu.device, "/tmp/rmp0");
  EXPECT_EQ(parse_base_spec("rmp-serial:/dev/ttyUSB0").device, "/dev/ttyUSB0");
  const BaseSpec can = parse_base_spec("rmp-can:can0");
  EXPECT_EQ(can.kind, BaseSpec::Kind::RmpCan);
  EXPECT_EQ(can.device, "can0");
  EXPECT_EQ(parse_base_spec("sim").kind, BaseSpec::Kind::Sim);

  const LaserSpec tcp = parse_laser_spec("scip-tcp:127.0.0.1:41041");
  EXPECT_EQ(tcp.kind, LaserSpec::Kind::ScipTcp);
  EXPECT_EQ(tcp.host, "127.0.0.1");
  EXPECT_EQ(tcp.port, 41041);
  const LaserSpec acm = parse_laser_spec("scip-serial:/dev/ttyACM0");
  EXPECT_EQ(acm.kind, LaserSpec::Kind::ScipSerial);
  EXPECT_EQ(acm.device, "/dev/ttyACM0");
  EXPECT_EQ(parse_laser_spec("scip:/tmp/laser0").device, "/tmp/laser0");
}

TEST(DeviceSpecs, RefusesMalformedSpecsNamingTheValueAndTheRule) {
  EXPECT_THAT(error_of([] { parse_base_spec("rmp:"); }), HasSubstr("base = 'rmp:' is invalid"));
  EXPECT_THAT(error_of([] { parse_base_spec("segway:/dev/ttyUSB0"); }),
              HasSubstr("must be sim, rmp-serial:DEVICE (or rmp:DEVICE) or rmp-can:IFACE"));
  EXPECT_THAT(error_of([] { parse_laser_spec("scip-tcp:127.0.0.1:99999"); }),
              HasSubstr("port '99999' is invalid: must be 1..65535"));
  EXPECT_THAT(error_of([] { parse_laser_spec("scip-tcp::10940"); }),
              HasSubstr("must be sim, scip-tcp:HOST:PORT or scip-serial:DEVICE"));
  EXPECT_THAT(error_of([] { parse_laser_spec("hokuyo"); }), HasSubstr("laser = 'hokuyo'"));
}

class OpenDevices : public ::testing::Test {
 protected:
  maps::OccupancyMap map = maps::OccupancyMap::load(maps::default_map_yaml());
  RuntimeConfig config;
};

TEST_F(OpenDevices, RefusesARealBaseWithASimulatedLaser) {
  config.base = parse_base_spec("rmp:/nonexistent/rmp0");
  EXPECT_THAT(error_of([&] { open_devices(config, map, most_open_pose(map)); }),
              HasSubstr("base and laser must both be sim or both be real devices"));
}

TEST_F(OpenDevices, RealDriversOnAbsentDevicesStartButReportNoLinkAndNoMotion) {
  const auto absent = std::filesystem::temp_directory_path() / "safenav_devices_test_absent";
  config.base = parse_base_spec("rmp:" + (absent / "rmp0").string());
  config.laser = parse_laser_spec("scip-serial:" + (absent / "acm0").string());
  const auto devices = open_devices(config, map, most_open_pose(map));
  ASSERT_NE(devices->base, nullptr);
  ASSERT_NE(devices->laser, nullptr);
  EXPECT_EQ(devices->world, nullptr);
  const BaseState state = devices->base->state();
  EXPECT_NE(state.link, LinkState::Ok);
  EXPECT_NE(state.mode, "simulated");
  EXPECT_EQ(state.velocity.v, 0.0);
  EXPECT_NE(devices->laser->status().link, LinkState::Ok);
  EXPECT_FALSE(devices->laser->latest_scan().has_value());
  EXPECT_DOUBLE_EQ(devices->laser_mount.x, config.laser_mount.x);
}

}  // namespace
}  // namespace safenav::server
