#include "hardware/scip/emulated_model.hpp"

#include <algorithm>
#include <cctype>
#include <stdexcept>

namespace safenav::hardware::scip {
namespace {

SensorParameters params(const char* model, std::uint32_t dmin, std::uint32_t dmax, int ares,
                        int amin, int amax, int afrt, int rpm) {
  SensorParameters p;
  p.model = model;
  p.dmin = dmin;
  p.dmax = dmax;
  p.ares = ares;
  p.amin = amin;
  p.amax = amax;
  p.afrt = afrt;
  p.scan_rpm = rpm;
  return p;
}

}  // namespace

EmulatedModel EmulatedModel::urg_04lx() {
  EmulatedModel m;
  m.name = "URG-04LX";
  m.pp = params("URG-04LX", 20, 5600, 1024, 44, 725, 384, 600);
  m.vv = {"VEND:Hokuyo Automatic Co.,Ltd.", "PROD:SOKUIKI Sensor URG-04LX",
          "FIRM:3.4.03(safenav-emulator)", "PROT:SCIP 2.0", "SERI:H0000001"};
  m.boots_in_scip11 = true;
  m.has_intensity = false;
  m.serial_bit_rates = true;
  m.no_echo_code = 0;  // URG-04LX: 0 = "object possibly at 22 m" (nothing in range)
  m.bit_rate_text = "19200[bps]";
  return m;
}

EmulatedModel EmulatedModel::utm_30lx() {
  EmulatedModel m;
  m.name = "UTM-30LX";
  m.pp = params("UTM-30LX", 23, 60000, 1440, 0, 1080, 540, 2400);
  m.vv = {"VEND:Hokuyo Automatic Co.,Ltd.", "PROD:SOKUIKI Sensor TOP-URG UTM-30LX",
          "FIRM:1.1.3(safenav-emulator)", "PROT:SCIP 2.0", "SERI:H0000002"};
  m.no_echo_code = 1;  // UTM-30LX: 1 = no object in range
  m.bit_rate_text = "USB Full Speed";
  m.has_multi_echo = true;  // the -EW's multi-echo (urg_library's get_multiecho sample)
  return m;
}

EmulatedModel EmulatedModel::ust_10lx() {
  EmulatedModel m;
  m.name = "UST-10LX";
  m.pp = params("UST-10LX", 20, 30000, 1440, 0, 1080, 540, 2400);
  m.vv = {"VEND:Hokuyo Automatic Co.,Ltd.", "PROD:UST-10LX", "FIRM:1.0.0(safenav-emulator)",
          "PROT:SCIP 2.2", "SERI:H0000003"};
  m.no_echo_code = 1;
  m.bit_rate_text = "100[Mbps]";
  return m;
}

EmulatedModel EmulatedModel::by_name(const std::string& name) {
  std::string n = name;
  std::transform(n.begin(), n.end(), n.begin(), [](unsigned char c) { return std::toupper(c); });
  if (n == "URG-04LX") return urg_04lx();
  if (n == "UTM-30LX" || n == "UTM-30LX-EW") return utm_30lx();
  if (n == "UST-10LX") return ust_10lx();
  throw std::invalid_argument("model = \"" + name +
                              "\" is invalid: must be URG-04LX, UTM-30LX or UST-10LX");
}

}  // namespace safenav::hardware::scip
