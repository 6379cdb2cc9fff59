// safenav_walking_person: a person (disc of radius 0.25 m) walks across the robot's straight
// path at 0.5-1.5 m/s; the robot (start (0,0), goal (8,0)) sees them only through the simulated
// laser. Reports the smallest true clearance for three sources of the obstacle velocity in the
// barrier rows, over several crossing times and both sides:
//   none     every scan point is static (track_obstacles = 0)
//   tracked  the robot's own ObstacleTracker on the simulated scan (track_obstacles = 1, the
//            policy given by --policy: approach (default) or full)
//   true     a perfect tracker tags the person's scan points with their true velocity
//   safenav_walking_person [--policy approach|full] [--speeds 0.5,1.0]

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "controller/tools/sim_world.hpp"

using namespace safenav::controller;

namespace {

enum class Source { None, Tracked, True };
const char* name(Source s) {
  return s == Source::None ? "none" : s == Source::Tracked ? "tracked" : "true velocity";
}

}  // namespace

int main(int argc, char** argv) {
  int policy = 1;
  std::vector<double> speeds{0.5, 0.75, 1.0, 1.25, 1.5};
  for (int i = 1; i + 1 < argc; i += 2) {
    if (std::strcmp(argv[i], "--policy") == 0) {
      policy = std::strcmp(argv[i + 1], "full") == 0 ? 0 : 1;
    } else if (std::strcmp(argv[i], "--speeds") == 0) {
      speeds.clear();
      for (const char* p = argv[i + 1]; *p != '\0';) {
        char* end = nullptr;
        const double v = std::strtod(p, &end);
        if (end == p) break;
        speeds.push_back(v);
        p = *end == ',' ? end + 1 : end;
      }
    } else {
      std::fprintf(stderr, "usage: %s [--policy approach|full] [--speeds a,b,...]\n", argv[0]);
      return 2;
    }
  }
  std::printf("tracked rows use policy: %s\n\n", policy == 1 ? "approach" : "full");
  std::printf(
      "| person speed [m/s] | obstacle velocity | min clearance - z_safe [m] | same, robot moving |"
      " runs below z_safe | of those, robot moving | reached |\n|---|---|---|---|---|---|---|\n");
  for (double speed : speeds) {
    for (Source source : {Source::None, Source::Tracked, Source::True}) {
      double worst = 1e9, worst_moving = 1e9;
      int violations = 0, moving_violations = 0, reached = 0, runs = 0;
      for (double cross_time = 3.0; cross_time <= 9.0; cross_time += 0.5) {
        for (double side : {-1.0, 1.0}) {
          sim::Episode ep;
          ep.start = {0, 0, 0};
          ep.goal = {8, 0, 0};
          ep.time_limit = 40.0;
          ep.params.track_obstacles = source == Source::Tracked ? 1 : 0;
          ep.params.track_velocity_policy = policy;
          ep.give_obstacle_velocity = source == Source::True;
          ep.circles = {{4.0, -side * speed * cross_time, 0.25, 0.0, side * speed}};
          const sim::EpisodeResult r = sim::run_episode(ep);
          worst = std::min(worst, r.min_clearance - ep.params.z_safe);
          worst_moving = std::min(worst_moving, r.min_clearance_moving - ep.params.z_safe);
          violations += r.violated;
          moving_violations += r.min_clearance_moving < ep.params.z_safe - sim::kClearanceTolerance;
          reached += r.reached;
          ++runs;
        }
      }
      std::printf("| %.2f | %s | %+.3f | %+.3f | %d / %d | %d | %d / %d |\n", speed, name(source),
                  worst, worst_moving, violations, runs, moving_violations, reached, runs);
      std::fflush(stdout);
    }
  }
  return 0;
}
