#pragma once
// What an emulated Hokuyo answers to VV/PP/II and which commands it supports, per model
// (devices.md §2.7). Identity strings (vendor, firmware, serial) are illustrative.

#include <cstdint>
#include <string>
#include <vector>

#include "hardware/scip/messages.hpp"

namespace safenav::hardware::scip {

struct EmulatedModel {
  std::string name;               ///< "URG-04LX", "UTM-30LX", "UST-10LX"
  SensorParameters pp;            ///< PP values (MODL, DMIN, DMAX, ARES, AMIN, AMAX, AFRT, SCAN)
  std::vector<std::string> vv;    ///< VEND/PROD/FIRM/PROT/SERI lines, without sums
  bool boots_in_scip11{false};    ///< URG-04LX (older firmware) starts in SCIP 1.1
  bool has_intensity{true};       ///< ME/GE supported
  bool has_multi_echo{false};     ///< ND/NE/HD/HE supported (UTM-30LX-EW class)
  bool serial_bit_rates{false};   ///< SS accepted (RS-232C model)
  std::uint32_t no_echo_code{1};  ///< distance reported for "no object" (< DMIN)
  std::string bit_rate_text;      ///< II SBPS value

  static EmulatedModel urg_04lx();
  static EmulatedModel utm_30lx();
  static EmulatedModel ust_10lx();
  /// By name (case-insensitive: "urg-04lx", "utm-30lx", "ust-10lx"); throws std::invalid_argument.
  static EmulatedModel by_name(const std::string& name);
};

}  // namespace safenav::hardware::scip
