#pragma once
// One sub-step of a base's first-order velocity loop, shared by the simulated world and the RMP
// emulator's model so that both answer a command alike.

#include <cmath>

namespace safenav::hardware::sim {

/// [m/s or rad/s] within this of its target the loop holds the target exactly: a real loop
/// settles (the RMP 200 reports wheel speeds in steps of 1/332 m/s ≈ 3 mm/s, so a smaller
/// residue is invisible), and "at rest" must be reachable, not only approached forever.
inline constexpr double kVelocitySettled = 1e-3;

/// The velocity after a sub-step of h [s] from v toward target, k = 1 − e^{−h/τ}.
inline double lag_toward(double v, double target, double k) {
  const double next = v + (target - v) * k;
  return std::abs(target - next) < kVelocitySettled ? target : next;
}

}  // namespace safenav::hardware::sim
