#include "hardware/tools/device_emulator_control.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

namespace safenav::hardware::tools {

namespace {

bool parse_on_off(std::istringstream& in, const std::string& what) {
  std::string word;
  in >> word;
  if (word == "on") return true;
  if (word == "off") return false;
  throw std::invalid_argument(what + " needs on or off, got \"" + word + "\"");
}

// A disconnect needs a finite, non-negative absence; 60 s is more than any test or person needs
// and keeps a typo from unplugging a device for good.
double parse_seconds(std::istringstream& in, const std::string& what) {
  double s = 0.0;
  if (!(in >> s) || !std::isfinite(s) || s < 0.0 || s > 60.0) {
    throw std::invalid_argument(what + " needs a duration in [0, 60] s");
  }
  return s;
}

std::string seconds_text(double s) {
  char text[32];
  std::snprintf(text, sizeof text, "%g s", s);
  return text;
}

void expect_end(std::istringstream& in, const std::string& what) {
  std::string extra;
  if (in >> extra) throw std::invalid_argument(what + ": unexpected \"" + extra + "\"");
}

}  // namespace

const char* DeviceEmulatorControl::help() {
  return "control: commands (one per line on stdin):\n"
         "  laser stall on|off        the sensor sends nothing (frozen stream)\n"
         "  laser disconnect          drop the TCP client (the driver reconnects)\n"
         "  laser disconnect SECONDS  pty: unplug it, replug after SECONDS\n"
         "  rmp stall on|off          no status frames (commands still obeyed)\n"
         "  rmp disconnect SECONDS    the pty and its link vanish, a new one after SECONDS\n"
         "  help";
}

std::string DeviceEmulatorControl::apply(std::string_view line) {
  std::istringstream in{std::string(line)};
  std::string device, action;
  in >> device >> action;
  const std::string what = device + " " + action;
  try {
    if (device.empty()) return "";
    if (device == "help") return help();
    if (device == "laser" && action == "stall") {
      const bool on = parse_on_off(in, what);
      expect_end(in, what);
      laser_faults_.stall = on;
      laser_.set_faults(laser_faults_);
      return "control: ok laser stall " + std::string(on ? "on" : "off");
    }
    if (device == "laser" && action == "disconnect") {
      double s = 0.0;
      if (in >> std::ws; !in.eof()) s = parse_seconds(in, what);
      expect_end(in, what);
      laser_.disconnect(s);
      return "control: ok laser disconnect " + seconds_text(s);
    }
    if (device == "rmp" && action == "stall") {
      const bool on = parse_on_off(in, what);
      expect_end(in, what);
      rmp::RmpFaultConfig f = base_.faults();
      f.stall = on;
      base_.set_faults(f);
      return "control: ok rmp stall " + std::string(on ? "on" : "off");
    }
    if (device == "rmp" && action == "disconnect") {
      const double s = parse_seconds(in, what);
      expect_end(in, what);
      base_.disconnect_for(s);
      return "control: ok rmp disconnect " + seconds_text(s);
    }
    throw std::invalid_argument("unknown command \"" + std::string(line) + "\" (try help)");
  } catch (const std::invalid_argument& e) {
    return std::string("control: error: ") + e.what();
  }
}

}  // namespace safenav::hardware::tools
