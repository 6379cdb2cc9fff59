// Round-trip test helper: loads a zones file with safenav's loader (maps::ZoneSet::load) and
// prints each mask's filter info, grid and values as JSON, for tests/maps/zones_roundtrip_test.py.

#include <iostream>
#include <string>

#include "maps/zone_mask.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: zone_mask_dump ZONES.yaml\n";
    return 2;
  }
  try {
    const safenav::maps::ZoneSet set = safenav::maps::ZoneSet::load(argv[1]);
    std::cout << "{\"masks\":[";
    bool first = true;
    for (const auto& m : set.masks()) {
      const auto& f = m.frame();
      std::cout << (first ? "" : ",") << "{\"type\":" << static_cast<int>(m.info().type)
                << ",\"base\":" << m.info().base << ",\"multiplier\":" << m.info().multiplier
                << ",\"width\":" << f.width << ",\"height\":" << f.height
                << ",\"resolution\":" << f.resolution << ",\"origin\":[" << f.origin.x << ","
                << f.origin.y << "],\"values\":[";
      for (std::size_t i = 0; i < m.values().size(); ++i) {
        std::cout << (i ? "," : "") << static_cast<int>(m.values()[i]);
      }
      std::cout << "]}";
      first = false;
    }
    std::cout << "]}\n";
  } catch (const std::exception& e) {
    std::cerr << "zone_mask_dump: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
