// The ideal() preset must be today's simulator, bit for bit: a recorded command sequence (people,
// laser and odometry noise, a command timeout, a non-finite command, uneven advance() steps)
// through SimulationConfig::ideal() must give exactly the trajectory, odometry and scans that
// the simulator gave before the realistic base and laser models existed (commit e6974a9). The
// expected hashes and poses were recorded from that commit's SimulatedWorld with this same code.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>

#include "hardware/sim/simulated_world.hpp"
#include "sim_test_map.hpp"

namespace safenav::hardware::sim {
namespace {

struct Fnv {
  std::uint64_t h{1469598103934665603ULL};
  void add(const void* p, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ULL;
  }
  void add(double v) { add(&v, sizeof v); }
};

struct Recording {
  std::uint64_t motion{0};  // true pose, velocity, odometry, every step
  std::uint64_t scans{0};   // every published scan: sequence, stamp, ranges
  std::uint64_t scan_count{0};
  Pose2 true_pose, odom_pose;
};

/// The recorded session. `cfg` is the base configuration (ideal() or the old default).
Recording record(SimulationConfig cfg) {
  const auto map = test::walled_room();
  cfg.seed = 11;
  cfg.laser_noise.range_stddev = 0.02;
  cfg.laser_noise.dropout_probability = 0.01;
  cfg.odometry_noise.linear_stddev = 0.02;
  cfg.odometry_noise.angular_stddev = 0.03;
  PersonConfig bouncer;
  bouncer.motion = PersonConfig::Motion::Bounce;
  bouncer.radius = 0.3;
  bouncer.start = {7.0, 7.0};
  bouncer.velocity = {0.7, -0.4};
  PersonConfig walker;
  walker.radius = 0.25;
  walker.start = {2.0, 8.0};
  walker.speed = 0.6;
  walker.waypoints = {{6.0, 8.0}, {2.0, 8.0}};
  cfg.people = {bouncer, walker};
  SimulatedWorld w(map, cfg);
  w.set_pose({3.0, 3.0, 0.4});
  Fnv motion, scans;
  Recording r;
  std::uint64_t last_sequence = ~0ULL;
  const double steps[] = {0.01, 0.025, 0.007, 0.013};
  for (int i = 0; i < 800; ++i) {
    if (i < 300 || (i >= 420 && i < 700)) {  // 300..419: silence, the base times out
      Twist2 cmd{0.6 * std::sin(i * 0.021) + 0.2, 0.9 * std::cos(i * 0.017)};
      if (i == 500) cmd.v = std::nan("");
      w.set_command(cmd);
    }
    w.advance(steps[i % 4]);
    for (const Pose2& p : {w.true_pose(), w.base_state().odom_pose}) {
      motion.add(p.x);
      motion.add(p.y);
      motion.add(p.yaw);
    }
    motion.add(w.true_velocity().v);
    motion.add(w.true_velocity().omega);
    const auto& s = w.latest_scan();
    if (s && s->sequence != last_sequence) {
      last_sequence = s->sequence;
      ++r.scan_count;
      scans.add(&s->sequence, sizeof s->sequence);
      scans.add(s->stamp);
      scans.add(s->ranges.data(), s->ranges.size() * sizeof(float));
    }
  }
  r.motion = motion.h;
  r.scans = scans.h;
  r.true_pose = w.true_pose();
  r.odom_pose = w.base_state().odom_pose;
  return r;
}

TEST(SimIdealPreset, IsBitIdenticalToTheSimulatorBeforeTheRealisticModels) {
  const Recording r = record(SimulationConfig::ideal());
  // Recorded at e6974a9 (Release, GCC, x86-64 without -march): a change in any step of the
  // motion, the odometry, a person, a noise draw or a scan changes these.
  EXPECT_EQ(r.motion, 0xf143c9b2affcd5cbULL);
  EXPECT_EQ(r.scans, 0x089d80a9369fbcd0ULL);
  EXPECT_EQ(r.scan_count, 441u);
  EXPECT_EQ(r.true_pose.x, 0x1.c4518f9287373p+1);
  EXPECT_EQ(r.true_pose.y, 0x1.61cd53d44a8a3p+1);
  EXPECT_EQ(r.true_pose.yaw, -0x1.e21c2d6d432e1p-1);
  EXPECT_EQ(r.odom_pose.x, 0x1.c33fd301aea87p+1);
  EXPECT_EQ(r.odom_pose.y, 0x1.6160a4fe0b16cp+1);
  EXPECT_EQ(r.odom_pose.yaw, -0x1.e5e12b8b8f1c5p-1);
}

}  // namespace
}  // namespace safenav::hardware::sim
