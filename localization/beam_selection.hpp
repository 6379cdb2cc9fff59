#pragma once
// Which beams of a scan the sensor model looks at: at most max_beams, evenly spread over the
// beams with a usable return (so a scan with a blind sector still gets max_beams).

#include <span>

#include "controller/obstacles.hpp"

namespace safenav::localization {

/// Writes the base_link endpoints [m] of the selected beams into ex[i], ey[i] and returns how
/// many (<= min(max_beams, ex.size(), ey.size())). A return is usable if finite and within
/// [range_min, range_max): a maximum-range reading says nothing about where a surface is.
/// A scan with non-finite geometry selects nothing.
int select_beams(const controller::ScanView& scan, int max_beams, std::span<double> ex,
                 std::span<double> ey);

}  // namespace safenav::localization
