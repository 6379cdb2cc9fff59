#pragma once
// The run-time fault controls of safenav_device_emulator, one command per stdin line, so that a
// test (or a person at the terminal) can make either device go silent and come back while the
// stack drives - over the real transports, with nothing changed in the program under test.

#include <string>
#include <string_view>

#include "hardware/rmp/rmp_emulator.hpp"
#include "hardware/scip/emulator.hpp"

namespace safenav::hardware::tools {

/// Applies control lines to the two emulated devices; keeps the laser's fault settings (the SCIP
/// emulator has no getter for them).
class DeviceEmulatorControl {
 public:
  DeviceEmulatorControl(scip::ScipEmulator& laser, rmp::RmpEmulator& base)
      : laser_(laser), base_(base) {}

  /// Executes one command and returns the line to print: "control: ok <command>" on success,
  /// "control: error: <why>" for bad input (nothing is changed then), the help text, or ""
  /// for an empty line.
  std::string apply(std::string_view line);

  static const char* help();

 private:
  scip::ScipEmulator& laser_;
  rmp::RmpEmulator& base_;
  scip::EmulatorFaults laser_faults_;
};

}  // namespace safenav::hardware::tools
