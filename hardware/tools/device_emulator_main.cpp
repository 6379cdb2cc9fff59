// safenav_device_emulator: ONE simulated world (a ROS map, people, collisions) behind BOTH real
// protocols - a Segway RMP 200 on a pty and a Hokuyo SCIP 2.0 sensor on TCP or a pty - so the
// whole stack runs against the wire formats it will meet on the robot:
//
//   safenav_device_emulator --rmp-link /tmp/rmp0 --laser-port 10940
//   safenav --base rmp:/tmp/rmp0 --laser scip-tcp:127.0.0.1:10940
//
// The RMP emulator's 100 Hz servo tick advances the world; the SCIP emulator casts each scan
// in the same world at the robot's current pose. Faults are typed on stdin while it runs
// ("help" lists them: a frozen laser stream, a vanished base link; device_emulator_control).

#include <poll.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>

#include "hardware/rmp/rmp_emulator.hpp"
#include "hardware/rmp/world_plant.hpp"
#include "hardware/scip/emulator.hpp"
#include "hardware/sim/simulated_devices.hpp"
#include "hardware/tools/device_emulator_control.hpp"
#include "maps/clearance_map.hpp"
#include "maps/default_map.hpp"
#include "maps/occupancy_map.hpp"

namespace {

using namespace safenav::hardware;

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

safenav::maps::LaserGeometry geometry_for(const scip::EmulatedModel& model) {
  if (model.name == "URG-04LX") return safenav::maps::LaserGeometry::urg_04lx();
  if (model.name == "UST-10LX") return safenav::maps::LaserGeometry::ust_10lx();
  return safenav::maps::LaserGeometry::utm_30lx();
}

/// Scans cast in the shared world at the moment the sensor emulator asks for one.
scip::ScanSource world_scans(std::shared_ptr<sim::SharedWorld> world, std::uint32_t no_echo) {
  return [world = std::move(world), no_echo, buffer = LaserScan{}](
             double, std::span<std::uint32_t> mm, std::span<std::uint32_t>) mutable {
    world->with([&](sim::SimulatedWorld& w) {
      w.scan_now(buffer);
      const auto& g = w.config().laser;
      for (int s = g.first_step; s <= g.last_step && s < static_cast<int>(mm.size()); ++s) {
        const float r = buffer.ranges[static_cast<std::size_t>(s - g.first_step)];
        mm[static_cast<std::size_t>(s)] =
            std::isfinite(r) ? static_cast<std::uint32_t>(std::lround(r * 1000.0)) : no_echo;
      }
    });
  };
}

/// The centre of the most open cell: a start pose that is free on any map.
safenav::Pose2 most_open_pose(const safenav::maps::OccupancyMap& map) {
  const safenav::maps::ClearanceMap clearance(map);
  const auto& cells = clearance.cells();
  const auto best = static_cast<int>(std::max_element(cells.begin(), cells.end()) - cells.begin());
  const auto& f = clearance.frame();
  const auto p = f.grid_to_world((best % f.width) + 0.5, (best / f.width) + 0.5);
  return {p.x, p.y, 0.0};
}

/// Reads whole lines from stdin without blocking longer than `wait_ms`; EOF (stdin closed or
/// /dev/null, as under CI) ends the reading, never the emulator.
class StdinLines {
 public:
  template <typename OnLine>
  void poll_for(int wait_ms, OnLine on_line) {
    pollfd p{STDIN_FILENO, POLLIN, 0};
    if (!open_ || ::poll(&p, 1, wait_ms) <= 0) {
      if (!open_) std::this_thread::sleep_for(std::chrono::milliseconds(wait_ms));
      return;
    }
    char buf[512];
    const ssize_t n = ::read(STDIN_FILENO, buf, sizeof buf);
    if (n <= 0) {
      open_ = false;
      return;
    }
    pending_.append(buf, static_cast<std::size_t>(n));
    for (std::size_t eol; (eol = pending_.find('\n')) != std::string::npos;) {
      on_line(pending_.substr(0, eol));
      pending_.erase(0, eol + 1);
    }
    if (pending_.size() > 4096) pending_.clear();  // not a command line: ignore it
  }

 private:
  bool open_{true};
  std::string pending_;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"One simulated world behind a Segway RMP 200 (pty) and a Hokuyo SCIP 2.0 sensor"};
  std::string map_path = safenav::maps::default_map_yaml().string();
  std::string pose_text, laser_model = "utm-30lx", laser_host = "127.0.0.1";
  std::string laser_pty;
  int laser_port = 10940;
  double duration = 0.0, status_period = 0.0;
  rmp::RmpEmulatorConfig rmp_config;
  rmp_config.pty_link = "/tmp/rmp0";
  rmp::RmpFaultConfig rmp_faults;
  app.add_option("--map", map_path, "ROS map YAML (default: the bundled map)");
  app.add_option("--pose", pose_text,
                 "x,y,yaw start pose in the map [m, m, rad] (default: the most open cell)");
  app.add_option("--rmp-link", rmp_config.pty_link, "symlink to the RMP pty slave");
  app.add_option("--rmp-can", rmp_config.can_interface, "also serve the RMP on this CAN interface");
  app.add_option("--rmp-drop", rmp_faults.drop, "RMP: probability a frame is not sent");
  app.add_option("--rmp-corrupt", rmp_faults.corrupt, "RMP: probability of a flipped bit");
  app.add_option("--laser-model", laser_model, "urg-04lx | utm-30lx | ust-10lx");
  app.add_option("--laser-host", laser_host, "SCIP TCP listen address");
  app.add_option("--laser-port", laser_port, "SCIP TCP port (0 = ephemeral, printed)");
  app.add_option("--laser-pty", laser_pty, "serve SCIP on a pty symlinked here instead of TCP");
  app.add_option("--duration", duration, "exit after this many seconds (0 = until SIGINT)");
  app.add_option("--status-period", status_period, "print the true pose this often [s]");
  bool ideal_base = false;
  app.add_flag("--ideal-base", ideal_base,
               "RMP without command delay, velocity lag or odometry errors (the old emulator)");
  CLI11_PARSE(app, argc, argv);
  if (ideal_base) {
    const rmp::RmpModelParams ideal = rmp::RmpModelParams::ideal();
    rmp_config.model.command_delay = ideal.command_delay;
    rmp_config.model.velocity_time_constant = ideal.velocity_time_constant;
    rmp_config.model.odometry = ideal.odometry;
  }

  try {
    const auto map = safenav::maps::OccupancyMap::load(map_path);
    safenav::Pose2 pose = most_open_pose(map);
    if (!pose_text.empty() &&
        (std::sscanf(pose_text.c_str(), "%lf,%lf,%lf", &pose.x, &pose.y, &pose.yaw) != 3 ||
         !std::isfinite(pose.x) || !std::isfinite(pose.y) || !std::isfinite(pose.yaw))) {
      throw std::invalid_argument("--pose = \"" + pose_text + "\" is invalid: must be x,y,yaw");
    }
    const scip::EmulatedModel model = scip::EmulatedModel::by_name(laser_model);
    // The RMP model delays, lags and mis-reads the motion itself; the world only moves it.
    sim::SimulationConfig world_config = rmp::world_config_for_plant(rmp_config.model);
    world_config.laser = geometry_for(model);
    auto world = std::make_shared<sim::SharedWorld>(map, world_config);
    world->with([&](sim::SimulatedWorld& w) { w.set_pose(pose); });

    scip::EmulatorConfig laser_config;
    laser_config.transport = laser_pty.empty() ? scip::EmulatorConfig::Transport::Tcp
                                               : scip::EmulatorConfig::Transport::Pty;
    laser_config.host = laser_host;
    laser_config.port = laser_port;
    laser_config.pty_link = laser_pty;
    scip::ScipEmulator laser(model, world_scans(world, model.no_echo_code), laser_config);
    rmp::RmpEmulator base(rmp_config, std::make_unique<rmp::WorldPlant>(world));
    base.set_faults(rmp_faults);
    laser.start();

    const std::string base_spec =
        rmp_config.pty_link.empty() ? base.slave_path() : rmp_config.pty_link;
    std::printf("safenav_device_emulator: map %s, start pose %.2f,%.2f,%.2f\n", map_path.c_str(),
                pose.x, pose.y, pose.yaw);
    std::printf("  RMP 200 on pty %s%s%s\n", base.slave_path().c_str(),
                rmp_config.pty_link.empty() ? "" : " linked at ", rmp_config.pty_link.c_str());
    std::printf("  %s on %s\n", model.name.c_str(), laser.endpoint().c_str());
    std::printf("  run: safenav --base rmp:%s --laser %s\n", base_spec.c_str(),
                laser_pty.empty()
                    ? ("scip-tcp:" + laser_host + ":" + std::to_string(laser.port())).c_str()
                    : ("scip:" + laser_pty).c_str());
    std::fflush(stdout);
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    // A peer that hangs up is an I/O error to handle, never a reason for the process to die.
    std::signal(SIGPIPE, SIG_IGN);
    safenav::hardware::tools::DeviceEmulatorControl control(laser, base);
    StdinLines input;
    const auto start = std::chrono::steady_clock::now();
    auto next_status = start;
    while (!g_stop) {
      const auto now = std::chrono::steady_clock::now();
      if (duration > 0.0 && now - start >= std::chrono::duration<double>(duration)) break;
      if (status_period > 0.0 && now >= next_status) {
        const auto snap = base.snapshot();
        const auto collision =
            world->with([](const sim::SimulatedWorld& w) { return w.collision(); });
        std::printf("true pose x=%.3f y=%.3f yaw=%.3f v=%.3f w=%.3f%s%s\n", snap.pose.x,
                    snap.pose.y, snap.pose.yaw, snap.velocity.v, snap.velocity.omega,
                    collision ? " COLLISION: " : "", collision ? collision->what.c_str() : "");
        std::fflush(stdout);
        next_status += std::chrono::duration_cast<std::chrono::steady_clock::duration>(
            std::chrono::duration<double>(status_period));
      }
      input.poll_for(50, [&](const std::string& line) {
        const std::string reply = control.apply(line);
        if (reply.empty()) return;
        std::printf("%s\n", reply.c_str());
        std::fflush(stdout);
      });
    }
    laser.stop();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "safenav_device_emulator: %s\n", e.what());
    return 1;
  }
  return 0;
}
