#pragma once
// ScipEmulator: an EmulatorProtocol served on TCP (one client at a time, like the sensors) or
// on a pseudo-terminal (as /dev/ttyACM would be), on its own thread, with fault injection.

#include <atomic>
#include <cstdint>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "hardware/scip/emulator_protocol.hpp"

namespace safenav::hardware::scip {

/// Faults applied to outgoing lines; changeable at run time (ScipEmulator::set_faults).
struct EmulatorFaults {
  double drop_line_probability{0.0};     ///< a whole line (with its LF) is not sent
  double corrupt_sum_probability{0.0};   ///< the sum character of a line is altered
  double partial_line_probability{0.0};  ///< only the first half of a line is sent (no LF)
  bool stall{false};                     ///< nothing is sent (commands are still read)
  std::uint64_t seed{1};
};

struct EmulatorConfig {
  enum class Transport : std::uint8_t { Tcp, Pty };
  Transport transport{Transport::Tcp};
  std::string host{"127.0.0.1"};     ///< TCP listen address
  int port{0};                       ///< TCP port; 0 = ephemeral (see ScipEmulator::port())
  std::string pty_link;              ///< optional symlink to the pty slave (re-pointed on reopen)
  std::uint32_t timer_offset_ms{0};  ///< sensor timer at start (e.g. near 2^24 to test wraps)
};

struct EmulatorCounters {
  std::uint64_t connections{0};
  std::uint64_t commands{0};
  std::uint64_t scans{0};
  std::uint64_t dropped_lines{0};
  std::uint64_t corrupted_lines{0};
  std::uint64_t partial_lines{0};
  /// Bytes ignored because the pty's bit rate (set by the client) was not the sensor's (RS-232C
  /// model only): a UART at the wrong rate receives garbage, so the sensor answers nothing.
  std::uint64_t wrong_rate_bytes{0};
};

class ScipEmulator {
 public:
  /// Opens the listening socket or pty now (throws std::runtime_error naming the cause).
  ScipEmulator(EmulatedModel model, ScanSource source, EmulatorConfig config = {});
  ~ScipEmulator();
  ScipEmulator(const ScipEmulator&) = delete;
  ScipEmulator& operator=(const ScipEmulator&) = delete;

  void start();
  void stop();

  int port() const { return port_; }  ///< bound TCP port
  std::string pty_path() const;       ///< current pty slave path
  std::string endpoint() const;       ///< "tcp:127.0.0.1:PORT" or the pty path

  void set_faults(const EmulatorFaults& faults);
  /// Further echoes per step for ND/NE/HD/HE (models with multi-echo); none by default.
  void set_echo_source(EchoSource source);
  /// Drops the client (TCP), or closes the pty and creates a new one after `absent_for` [s]
  /// (like a USB unplug and replug: the link is removed meanwhile, then points at the new slave;
  /// the kernel may give the new pty the old pty's number, as udev gives a replugged sensor its
  /// old /dev/ttyACMn). Watch counters().connections, not the path, to see the new device.
  /// `absent_for` = +infinity keeps the device unplugged until replug().
  void disconnect(double absent_for = 0.0);
  /// Ends the absence of a pty unplugged by disconnect() now.
  void replug();
  /// Power-cycles the emulated sensor (URG-04LX falls back to SCIP 1.1).
  void power_cycle();
  EmulatorCounters counters() const;
  /// Every command line received so far (for tests checking what a client sent).
  std::vector<std::string> received_commands() const;

 private:
  void run();
  void open_pty();
  void close_client();
  void handle_input(const char* data, std::size_t n, double t);
  bool line_rate_matches();  // with mutex_ held
  void send(const std::string& bytes);
  void flush();
  double now() const;

  EmulatorConfig config_;
  mutable std::mutex mutex_;  // guards protocol_, faults_, counters_, pty path, commands_
  EmulatorProtocol protocol_;
  EmulatorFaults faults_;
  std::mt19937_64 rng_;
  EmulatorCounters counters_;
  std::vector<std::string> commands_;
  std::string rx_line_;
  bool rx_cr_{false};
  std::string tx_;       // pending output bytes
  std::string pending_;  // reply bytes from the protocol, before fault injection

  int listen_fd_{-1};
  int client_fd_{-1};
  int pty_slave_fd_{-1};  // kept open so the master never sees a hang-up between clients
  std::string pty_path_;
  int port_{0};
  int wake_[2]{-1, -1};
  std::atomic<bool> stop_{false};
  std::atomic<bool> disconnect_requested_{false};
  std::atomic<double> absent_for_{0.0};  // [s] of the pending disconnect
  std::atomic<bool> replug_requested_{false};
  double reopen_at_{-1.0};  // [s] emulator time of the pty's return; < 0: none
  std::atomic<bool> power_cycle_requested_{false};
  std::thread thread_;
  double t0_{0.0};
};

}  // namespace safenav::hardware::scip
