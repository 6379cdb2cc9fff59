// safenav_fig3: the paper's Fig. 3 on a real map. Runs an offline mission (Navigator +
// SimulatedWorld: PRM route, simulated laser, CLF-CBF-QP controller) through several waypoints
// on the bundled depot map and draws the map, the planned routes and waypoints, the driven path
// coloured by its true clearance to the map, and start/goal. Exit 0 iff every waypoint was
// reached with zero true clearance violations and no collision; 1 otherwise; 2 on bad input.

#include <CLI/CLI.hpp>

#include <algorithm>
#include <cmath>
#include <iostream>

#include "controller/tools/png_writer.hpp"
#include "maps/default_map.hpp"
#include "server/mission/mission.hpp"
#include "server/runtime/devices.hpp"

namespace {

using safenav::Pose2;
using safenav::controller::sim::Image;
using safenav::controller::sim::Rgb;
using namespace safenav::server;

// Waypoints in the depot: open hall, along the aisle between shelf rows, down the right-hand
// corridor, back to the upper-left hall and down to the lower-left one (map frame [m], yaw [rad]).
constexpr Pose2 kWaypoints[] = {
    {12.0, 9.5, 0.0}, {24.0, 9.6, 0.0}, {28.4, 4.0, -1.57}, {4.0, 12.0, 3.14}, {3.5, 4.5, 3.14}};

// Clearance colour: red at or below z_safe, through yellow, to green at z_safe + 1 m and above.
Rgb clearance_colour(double clearance, double z_safe) {
  const double s = std::clamp((clearance - z_safe) / 1.0, 0.0, 1.0);
  if (s < 0.5) return {220, static_cast<std::uint8_t>(40 + 360 * s), 30};
  return {static_cast<std::uint8_t>(220 - 400 * (s - 0.5)), 220, 30};
}

struct Canvas {
  const safenav::maps::OccupancyMap& map;
  double scale;  // [px/m]
  Image img;
  double px(double x) const { return (x - map.origin().x) * scale; }
  double py(double y) const {
    return (map.height() * map.resolution() - (y - map.origin().y)) * scale;
  }
};

// Per pixel, so any scale works: the pixel centre's cell decides the colour.
void draw_map(Canvas& c, int width, int height) {
  using safenav::maps::CellState;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const double wx = c.map.origin().x + (x + 0.5) / c.scale;
      const double wy =
          c.map.origin().y + c.map.height() * c.map.resolution() - (y + 0.5) / c.scale;
      int col = 0, row = 0;
      const CellState s =
          c.map.world_to_cell(wx, wy, &col, &row) ? c.map.at(col, row) : CellState::Unknown;
      c.img.set(x, y,
                s == CellState::Free       ? Rgb{255, 255, 255}
                : s == CellState::Occupied ? Rgb{60, 60, 60}
                                           : Rgb{200, 200, 200});
    }
  }
}

void draw_pose(Canvas& c, const Pose2& p, double radius_px, Rgb colour) {
  c.img.disc(c.px(p.x), c.py(p.y), radius_px, colour);
  c.img.line(c.px(p.x), c.py(p.y), c.px(p.x + 0.8 * std::cos(p.yaw)),
             c.py(p.y + 0.8 * std::sin(p.yaw)), colour, 3.0);
}

// Colour bar in the top-left corner: z_safe (red) on the left to z_safe + 1 m (green).
void draw_colour_bar(Canvas& c, double z_safe) {
  for (int i = 0; i < 200; ++i) {
    const Rgb colour = clearance_colour(z_safe + i / 200.0, z_safe);
    c.img.line(20 + i, 20, 20 + i, 36, colour);
  }
  for (int tick = 0; tick <= 4; ++tick)
    c.img.line(20 + 50 * tick, 36, 20 + 50 * tick, 42, {0, 0, 0});
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"safenav_fig3: Fig. 3 of the paper on the bundled depot map (offline mission)."};
  std::string out = "fig3.png", map_yaml = safenav::maps::default_map_yaml().string();
  // Seed 1: its fourth leg stalls once beside an aisle post and the Navigator's recovery
  // (re-plan from there, turn in place toward the new route) gets it out (docs/maps.md, Fig. 3).
  unsigned seed = 1;
  double goal_timeout = 200.0;
  app.add_option("--out", out, "PNG to write");
  app.add_option("--map", map_yaml, "map YAML (the waypoints are chosen for the depot map)");
  app.add_option("--seed", seed, "roadmap and simulator seed");
  app.add_option("--goal-timeout", goal_timeout, "[s] per waypoint");
  CLI11_PARSE(app, argc, argv);
  try {
    const auto map = safenav::maps::OccupancyMap::load(map_yaml);
    Mission mission;
    mission.timeout = goal_timeout * std::size(kWaypoints);
    for (const Pose2& w : kWaypoints) {
      MissionStep step;
      step.goal = w;
      step.timeout = goal_timeout;
      mission.steps.push_back(step);
    }
    OfflineOptions options;
    options.seed = seed;
    options.record_trace = true;
    options.ideal_sim = true;  // the paper's setting: a base that obeys at once, exact odometry
    const MissionReport report = run_offline(mission, map, options);
    const double z_safe = options.params.controller.z_safe;

    constexpr double kScale = 30.0;  // [px/m]
    const int width = static_cast<int>(map.width() * map.resolution() * kScale);
    const int height = static_cast<int>(map.height() * map.resolution() * kScale);
    Canvas c{map, kScale, Image(width, height)};
    draw_map(c, width, height);
    for (const auto& route : report.trace.routes) {
      for (std::size_t k = 1; k < route.size(); ++k)
        c.img.line(c.px(route[k - 1].x), c.py(route[k - 1].y), c.px(route[k].x), c.py(route[k].y),
                   {90, 120, 230}, 2.0);
      for (const Pose2& w : route) c.img.disc(c.px(w.x), c.py(w.y), 4, {90, 120, 230});
    }
    const auto& samples = report.trace.samples;
    for (std::size_t k = 1; k < samples.size(); ++k) {
      c.img.line(c.px(samples[k - 1].pose.x), c.py(samples[k - 1].pose.y), c.px(samples[k].pose.x),
                 c.py(samples[k].pose.y), clearance_colour(samples[k].map_clearance_m, z_safe),
                 4.0);
    }
    // Where a stall recovery started (re-plan, turn in place): a magenta ring.
    for (std::size_t k = 0; k < samples.size(); ++k) {
      if (samples[k].recovering && (k == 0 || !samples[k - 1].recovering)) {
        c.img.disc(c.px(samples[k].pose.x), c.py(samples[k].pose.y), 11, {200, 40, 200});
        c.img.disc(c.px(samples[k].pose.x), c.py(samples[k].pose.y), 7, {255, 255, 255});
      }
    }
    for (const Pose2& w : kWaypoints) draw_pose(c, w, 7, {0, 0, 0});
    if (!samples.empty()) {
      draw_pose(c, samples.front().pose, 9, {30, 160, 60});
      c.img.disc(c.px(samples.back().pose.x), c.py(samples.back().pose.y), 6, {200, 30, 30});
    }
    draw_colour_bar(c, z_safe);
    c.img.write_png(out);

    bool ok = report.ok && report.goals.size() == std::size(kWaypoints);
    double min_clearance = INFINITY;
    for (const GoalReport& g : report.goals) {
      ok = ok && g.result == "reached" && g.violations == 0;
      min_clearance = std::min(min_clearance, g.min_map_clearance_m);
    }
    nlohmann::json j = to_json(report);
    j["figure"] = out;
    j["min_map_clearance_m"] =
        std::isfinite(min_clearance) ? nlohmann::json(min_clearance) : nlohmann::json(nullptr);
    std::cout << j.dump(2) << std::endl;
    if (!ok) std::cerr << "safenav_fig3: " << report.message << std::endl;
    return ok ? 0 : 1;
  } catch (const std::exception& e) {
    std::cerr << "safenav_fig3: " << e.what() << std::endl;
    return 2;
  }
}
