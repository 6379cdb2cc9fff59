#pragma once
// A driver talking to an emulator over a real pty, for the integration tests. Waits are
// bounded condition polls (generous deadlines), never timing assertions.

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <thread>

#include "hardware/rmp/rmp_driver.hpp"
#include "hardware/rmp/rmp_emulator.hpp"
#include "hardware/rmp/serial_transport.hpp"

namespace safenav::hardware::rmp::test {

/// Polls `pred` every 10 ms until it holds or `timeout_s` passes; returns whether it held.
inline bool eventually(const std::function<bool()>& pred, double timeout_s = 5.0) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < deadline) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return pred();
}

inline std::string unique_link(const std::string& tag) {
  static std::atomic<int> counter{0};
  return (std::filesystem::temp_directory_path() /
          ("safenav_rmp_" + tag + "_" + std::to_string(::getpid()) + "_" +
           std::to_string(counter++)))
      .string();
}

inline bool has_fault_containing(const BaseState& s, const std::string& text) {
  for (const auto& f : s.faults) {
    if (f.find(text) != std::string::npos) return true;
  }
  return false;
}

inline std::string faults_text(const BaseState& s) {
  std::string out;
  for (const auto& f : s.faults) out += "[" + f + "] ";
  return out;
}

/// Emulator on a pty symlink + driver opening that symlink.
struct Link {
  /// The ideal base by default: these tests check the driver and the protocol against the
  /// emulator's ground truth (rmp_model_test.cpp checks the realistic model).
  explicit Link(const std::string& tag, RmpModelParams model = RmpModelParams::ideal(),
                RmpDriverConfig driver = {}) {
    link = unique_link(tag);
    RmpEmulatorConfig ec;
    ec.pty_link = link;
    ec.model = model;
    emulator = std::make_unique<RmpEmulator>(ec);
    this->driver = std::make_unique<RmpDriver>(std::make_unique<SerialTransport>(link), driver);
  }
  bool wait_ok(double timeout_s = 5.0) const {
    return eventually([&] { return driver->state().link == LinkState::Ok; }, timeout_s);
  }
  /// Keeps commanding `cmd` at 20 Hz (like a control loop) for `seconds`.
  void drive(const Twist2& cmd, double seconds) const {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < end) {
      driver->command(cmd);
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  }
  /// Stops and waits until both the base and the driver's view are at rest.
  bool settle() const {
    driver->stop();
    return eventually([&] {
      driver->stop();
      const auto s = emulator->snapshot();
      const auto d = driver->state();
      return s.velocity.v == 0.0 && s.velocity.omega == 0.0 && d.velocity.v == 0.0 &&
             d.velocity.omega == 0.0 && d.link == LinkState::Ok;
    });
  }

  std::string link;
  std::unique_ptr<RmpEmulator> emulator;
  std::unique_ptr<RmpDriver> driver;
};

}  // namespace safenav::hardware::rmp::test
