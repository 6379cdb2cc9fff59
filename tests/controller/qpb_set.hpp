#pragma once
// What the project's qp-bench set holds (made by qpb_generate.cpp + qpb_reference.py in a ctest
// fixture, docs/qp-solver.md): file names, sizes and seeds, shared by the generator, the tests
// and bench/bench_qp.cpp so they agree on one definition.

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

namespace safenav::controller::testing {

inline constexpr std::array<int, 4> kQpbObstacleCounts{1, 4, 16, 32};
// 6,000 instances in all: enough trajectories for p99 timing and the accuracy tests, few enough
// for the cvxopt references to take a minute or two (tens of ms per instance in Python).
inline constexpr std::size_t kQpbGoToTargetInstances = 1000;
inline constexpr std::size_t kQpbAvoidInstances = 500;
inline constexpr int kQpbStepsPerEpisode = 100;  ///< 2.5 s at 25 ms: many short runs, more variety
inline constexpr int kQpbMaxEpisodes = 2000;
inline constexpr std::uint64_t kQpbSeed = 20261221;
/// Largest KKT residual (tests/controller/qp_kkt.hpp) a reference may have.
inline constexpr double kQpbKktTolerance = 1e-10;

/// "clf_cbf_N4" (go-to-target steps) or "clf_cbf_avoid_N4" (avoid-mode steps), no extension.
inline std::string qpb_file_name(bool avoid, int n) {
  return std::string(avoid ? "clf_cbf_avoid_N" : "clf_cbf_N") + std::to_string(n);
}

}  // namespace safenav::controller::testing
