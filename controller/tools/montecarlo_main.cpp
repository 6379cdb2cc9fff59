// safenav_montecarlo: randomized closed-loop episodes (docs/controller.md §Monte-Carlo).
//   safenav_montecarlo [--episodes N] [--seed S] [--heading away|tangent] [--track 0|1]
// Prints one summary line; exit status 1 if any episode came closer than z_safe - 1 mm.

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "controller/tools/sim_world.hpp"

using namespace safenav::controller;

int main(int argc, char** argv) {
  int episodes = 10000;
  std::uint64_t seed = 1;
  int heading = static_cast<int>(AvoidHeading::Tangent);
  int track = ControllerParams{}.track_obstacles;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--episodes"))
      episodes = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--seed"))
      seed = std::strtoull(argv[i + 1], nullptr, 10);
    else if (!std::strcmp(argv[i], "--track"))
      track = std::atoi(argv[i + 1]) != 0 ? 1 : 0;
    else if (!std::strcmp(argv[i], "--heading"))
      heading = std::strcmp(argv[i + 1], "away") ? 1 : 0;
    else {
      std::fprintf(stderr, "unknown option %s\n", argv[i]);
      return 2;
    }
  }
  int reached = 0, violations = 0, infeasible_episodes = 0, failed = 0;
  double worst_margin = 1e9;
  std::vector<double> times;
  for (int e = 0; e < episodes; ++e) {
    sim::Episode ep = sim::random_episode(seed + static_cast<std::uint64_t>(e));
    ep.params.avoid_heading = heading;
    ep.params.track_obstacles = track;
    const sim::EpisodeResult r = sim::run_episode(ep);
    worst_margin = std::min(worst_margin, r.min_clearance - ep.params.z_safe);
    if (r.violated) {
      ++violations;
      std::printf("VIOLATION seed=%llu clearance=%.4f z_safe=%.3f\n",
                  static_cast<unsigned long long>(seed + e), r.min_clearance, ep.params.z_safe);
    }
    if (r.infeasible_steps > 0) ++infeasible_episodes;
    if (r.failed_steps > 0) ++failed;
    if (r.reached) {
      ++reached;
      times.push_back(r.time);
    }
  }
  std::sort(times.begin(), times.end());
  const double median = times.empty() ? 0.0 : times[times.size() / 2];
  const double p90 = times.empty() ? 0.0 : times[times.size() * 9 / 10];
  std::printf(
      "episodes=%d heading=%s track=%d seed=%llu reached=%d (%.1f%%) median_time=%.1fs "
      "p90_time=%.1fs "
      "violations=%d worst(clearance-z_safe)=%.4fm episodes_with_infeasible=%d solver_failed=%d\n",
      episodes, heading == 0 ? "away" : "tangent", track, static_cast<unsigned long long>(seed),
      reached, 100.0 * reached / std::max(episodes, 1), median, p90, violations, worst_margin,
      infeasible_episodes, failed);
  return violations == 0 ? 0 : 1;
}
