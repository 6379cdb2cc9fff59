// safenav_rmp_emulator: a wire-level Segway RMP 200 on a pty (and optionally SocketCAN), for
// running the driver and the whole stack without the robot. Faults can be chosen by flags at
// start, scheduled, or typed on stdin while it runs ("help" lists the commands).

#include <poll.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>
#include <thread>

#include "hardware/rmp/rmp_emulator.hpp"
#include "hardware/rmp/status_words.hpp"

namespace {

using safenav::hardware::rmp::OperationalMode;
using safenav::hardware::rmp::RmpEmulator;
using safenav::hardware::rmp::RmpEmulatorConfig;
using safenav::hardware::rmp::RmpFaultConfig;
using safenav::hardware::rmp::RmpModelParams;

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

void print_status(const RmpEmulator& emu) {
  const auto s = emu.snapshot();
  std::printf(
      "pose x=%.3f y=%.3f yaw=%.3f | v=%.3f w=%.3f | mode=%u peer=%s timed_out=%s | cmds=%llu "
      "cfg=%llu/%llu rejected | dropped=%llu corrupted=%llu truncated=%llu | pty=%s\n",
      s.pose.x, s.pose.y, s.pose.yaw, s.velocity.v, s.velocity.omega, static_cast<unsigned>(s.mode),
      s.peer_attached ? "yes" : "no", s.command_timed_out ? "yes" : "no",
      static_cast<unsigned long long>(s.model.commands),
      static_cast<unsigned long long>(s.model.configs_applied),
      static_cast<unsigned long long>(s.model.configs_rejected),
      static_cast<unsigned long long>(s.frames_dropped),
      static_cast<unsigned long long>(s.frames_corrupted),
      static_cast<unsigned long long>(s.frames_truncated),
      s.slave_path.empty() ? "(disconnected)" : s.slave_path.c_str());
  std::fflush(stdout);
}

constexpr const char* kHelp =
    "commands: status | drop P | corrupt P | partial P | fragment P | channelb P | stall on|off\n"
    "          disconnect SECONDS | estop on|off | flags WORD1 WORD2 (hex) | battery BASE_V "
    "[UI_V]\n"
    "          clear (all faults off) | quit\n";

/// Applies one stdin command; returns false on "quit".
bool handle_command(RmpEmulator& emu, const std::string& line) {
  std::istringstream in(line);
  std::string cmd;
  if (!(in >> cmd)) return true;
  RmpFaultConfig f = emu.faults();
  auto set_probability = [&](double RmpFaultConfig::*field) {
    double p = 0.0;
    if (!(in >> p)) throw std::invalid_argument(cmd + " needs a probability in [0, 1]");
    f.*field = p;
    emu.set_faults(f);
  };
  if (cmd == "quit" || cmd == "exit") return false;
  if (cmd == "help")
    std::cout << kHelp;
  else if (cmd == "status")
    print_status(emu);
  else if (cmd == "drop")
    set_probability(&RmpFaultConfig::drop);
  else if (cmd == "corrupt")
    set_probability(&RmpFaultConfig::corrupt);
  else if (cmd == "partial")
    set_probability(&RmpFaultConfig::partial);
  else if (cmd == "fragment")
    set_probability(&RmpFaultConfig::fragment);
  else if (cmd == "channelb")
    set_probability(&RmpFaultConfig::channel_b);
  else if (cmd == "clear")
    emu.set_faults({});
  else if (cmd == "stall") {
    std::string on;
    in >> on;
    f.stall = on == "on";
    emu.set_faults(f);
  } else if (cmd == "disconnect") {
    double s = 1.0;
    in >> s;
    emu.disconnect_for(s);
  } else if (cmd == "estop") {
    std::string on;
    in >> on;
    emu.inject_status_words(0, on == "on" ? safenav::hardware::rmp::word2::kEStopSwitchOpen : 0);
  } else if (cmd == "flags") {
    unsigned w1 = 0, w2 = 0;
    in >> std::hex >> w1 >> w2;
    emu.inject_status_words(static_cast<std::uint16_t>(w1), static_cast<std::uint16_t>(w2));
  } else if (cmd == "battery") {
    double base = 76.0, ui = 9.3;
    in >> base >> ui;
    emu.set_batteries(base, ui);
  } else {
    std::cout << "unknown command '" << cmd << "'\n" << kHelp;
  }
  std::fflush(stdout);
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "Wire-level Segway RMP 200 emulator (USB/FTDI framing on a pty, optional SocketCAN)"};
  RmpEmulatorConfig config;
  config.pty_link = "/tmp/rmp0";
  RmpFaultConfig faults;
  bool no_pty = false;
  std::string mode = "tractor";
  double duration = 0.0, status_period = 0.0;
  double stall_at = -1.0, stall_for = 1.0, disconnect_at = -1.0, disconnect_for = 2.0;
  app.add_option("--link", config.pty_link, "symlink to the pty slave (\"\" for none)");
  app.add_flag("--no-pty", no_pty, "no serial link (CAN only)");
  app.add_option("--can", config.can_interface, "also serve this SocketCAN interface (e.g. vcan0)");
  app.add_option("--mode", mode, "initial mode")
      ->check(CLI::IsMember({"tractor", "balance", "disabled"}));
  app.add_option("--base-battery", config.model.base_battery_voltage, "powerbase battery [V]");
  app.add_option("--ui-battery", config.model.ui_battery_voltage, "UI battery [V]");
  app.add_option("--accel", config.model.linear_acceleration, "linear acceleration [m/s^2]");
  app.add_option("--yaw-accel", config.model.angular_acceleration, "yaw acceleration [rad/s^2]");
  app.add_option("--initial-fore-aft", config.model.initial_fore_aft,
                 "fore/aft integrator start [counts] (e.g. 4294960000 to test the wrap)");
  app.add_option("--seed", config.seed, "fault-injection random seed");
  app.add_option("--drop", faults.drop, "probability a frame is not sent");
  app.add_option("--corrupt", faults.corrupt, "probability a frame gets one bit flipped");
  app.add_option("--partial", faults.partial, "probability only a prefix of a frame is sent");
  app.add_option("--fragment", faults.fragment, "probability a cycle is written in pieces");
  app.add_option("--channel-b", faults.channel_b, "probability a channel-B copy is sent");
  app.add_option("--stall-at", stall_at, "stop streaming at this time [s] after start");
  app.add_option("--stall-for", stall_for, "stall duration [s]");
  app.add_option("--disconnect-at", disconnect_at, "close the pty at this time [s] after start");
  app.add_option("--disconnect-for", disconnect_for, "time until a new pty appears [s]");
  app.add_option("--duration", duration, "exit after this many seconds (0 = run until quit)");
  app.add_option("--status-period", status_period,
                 "print a status line this often [s] (0 = never)");
  bool ideal_base = false;
  app.add_flag("--ideal-base", ideal_base,
               "no command delay, velocity lag or odometry errors (the old emulator)");
  CLI11_PARSE(app, argc, argv);
  if (ideal_base) {
    const RmpModelParams ideal = RmpModelParams::ideal();
    config.model.command_delay = ideal.command_delay;
    config.model.velocity_time_constant = ideal.velocity_time_constant;
    config.model.odometry = ideal.odometry;
  }
  config.use_pty = !no_pty;
  config.model.initial_mode = mode == "balance"    ? OperationalMode::Balance
                              : mode == "disabled" ? OperationalMode::Disabled
                                                   : OperationalMode::Tractor;
  try {
    RmpEmulator emu(config);
    emu.set_faults(faults);
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    std::printf("safenav_rmp_emulator: pty %s%s%s%s\n", emu.slave_path().c_str(),
                config.pty_link.empty() ? "" : " linked at ", config.pty_link.c_str(),
                config.can_interface.empty() ? "" : (" + CAN " + config.can_interface).c_str());
    std::printf("driver spec: rmp:%s   (type 'help' for run-time fault commands)\n",
                config.pty_link.empty() ? emu.slave_path().c_str() : config.pty_link.c_str());
    std::fflush(stdout);
    const auto start = std::chrono::steady_clock::now();
    auto next_status = start;
    bool stdin_open = true, stalled = false, stall_done = false, disconnected = false;
    std::string line;
    while (!g_stop) {
      const double t =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      if (duration > 0.0 && t >= duration) break;
      if (stall_at >= 0.0 && !stalled && !stall_done && t >= stall_at) {
        RmpFaultConfig f = emu.faults();
        f.stall = stalled = true;
        emu.set_faults(f);
      }
      if (stalled && t >= stall_at + stall_for) {
        RmpFaultConfig f = emu.faults();
        f.stall = stalled = false;
        stall_done = true;
        emu.set_faults(f);
      }
      if (disconnect_at >= 0.0 && !disconnected && t >= disconnect_at) {
        emu.disconnect_for(disconnect_for);
        disconnected = true;
      }
      if (status_period > 0.0 && std::chrono::steady_clock::now() >= next_status) {
        print_status(emu);
        next_status += std::chrono::duration_cast<std::chrono::steady_clock::duration>(
            std::chrono::duration<double>(status_period));
      }
      pollfd p{STDIN_FILENO, POLLIN, 0};
      if (!stdin_open || ::poll(&p, 1, 100) <= 0) {
        if (!stdin_open) std::this_thread::sleep_for(std::chrono::milliseconds(100));
        continue;
      }
      if (!std::getline(std::cin, line)) {
        stdin_open = false;  // EOF (e.g. run from CI): keep emulating
        continue;
      }
      bool quit = false;
      do {  // drain every line std::cin already buffered (poll() cannot see those)
        try {
          quit = !handle_command(emu, line);
        } catch (const std::exception& e) {
          std::printf("error: %s\n", e.what());
          std::fflush(stdout);
        }
      } while (!quit && std::cin.rdbuf()->in_avail() > 0 && std::getline(std::cin, line));
      if (quit) break;
    }
    print_status(emu);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "safenav_rmp_emulator: %s\n", e.what());
    return 1;
  }
  return 0;
}
