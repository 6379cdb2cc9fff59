// safenav-arrival: how often the whole stack (roadmap, route following, stall recovery, the
// CLF-CBF-QP controller, the simulator) gets where it is sent. For every map of the test data
// and for generated buildings (bench/arrival/building_maps.hpp), draws start/goal pairs the
// exact oracle says are reachable (bench/arrival/reachability.hpp), runs one-goal offline
// missions in-process (server::run_offline, default parameters) and prints per map: reached,
// time to goal against the shortest clearance-keeping path / v_max, path-length ratio,
// violations, collisions, recoveries, and why the others ended. See docs/benchmarks.md
// "Arrival".

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "bench/arrival/building_maps.hpp"
#include "bench/arrival/draw_run.hpp"
#include "bench/arrival/reachability.hpp"
#include "maps/clearance_map.hpp"
#include "maps/roadmap_planner.hpp"
#include "server/mission/mission.hpp"
#include "server/nav/planner_worker.hpp"

namespace fs = std::filesystem;
using namespace safenav;

namespace {

struct Options {
  fs::path maps_dir{SAFENAV_TEST_MAPS_DIR};
  fs::path default_map{SAFENAV_DEFAULT_MAP};
  std::vector<std::string> families{"real", "office", "hall", "floor"};
  std::vector<unsigned> seeds{101, 102, 103};  // generator seeds (tuning used 1..3)
  int pairs{10};
  int floor_pairs{5};
  int floor_side{4000};
  unsigned sim_seed{1};
  double end_clearance{0.85};  // [m] at start and goal (robot 0.4 + z_safe 0.3 + margin)
  double corridor{0.85};       // [m] kept all the way by the oracle's connecting corridor
  double min_distance{3.0};    // [m] straight-line start-goal distance at least
  double min_reached{-1.0};    // [%] exit 1 if a map reaches fewer (and on any violation)
  std::string only;            // run only maps whose name contains one of a|b|c
  fs::path json;               // per-run records
  std::string params_json;     // parameter overrides, e.g. {"route_margin": 0.1}
  double smooth{0.0};          // [m] --smooth M: route smoothing up to M (0: server default)
  double carrot{NAN};          // [m] carrot look-ahead (NaN: the Navigator's default)
  fs::path draw_dir;           // failed runs drawn here (map, routes, trajectory)
  bool verbose{false};
  bool ideal_sim{false};       // --ideal-sim: no delay, exact odometry (default: the real base)
  bool localization{false};    // --localization: laser localization in the loop (issue #17)
  bool exact_odometry{false};  // --exact-odometry: the real base without odometry drift
};

[[noreturn]] void usage(const char* why) {
  std::fprintf(stderr,
               "%s\nusage: safenav-arrival [--maps-dir D] [--families real,office,hall,floor] "
               "[--seeds 101,102,103] [--pairs N] [--floor-pairs N] [--floor-side CELLS] "
               "[--sim-seed S] [--only NAME] [--json FILE] [--params JSON] [--min-reached PCT] "
               "[--carrot M] [--smooth M] [--draw-failures DIR] [--ideal-sim] [--localization] "
               "[--exact-odometry] "
               "[--verbose]\n",
               why);
  std::exit(2);
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string item; std::getline(in, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage(("missing value for " + a).c_str());
      return argv[++i];
    };
    if (a == "--maps-dir")
      o.maps_dir = value();
    else if (a == "--families")
      o.families = split(value());
    else if (a == "--seeds") {
      o.seeds.clear();
      for (const auto& s : split(value())) o.seeds.push_back(static_cast<unsigned>(std::stoul(s)));
    } else if (a == "--pairs")
      o.pairs = std::stoi(value());
    else if (a == "--floor-pairs")
      o.floor_pairs = std::stoi(value());
    else if (a == "--floor-side")
      o.floor_side = std::stoi(value());
    else if (a == "--sim-seed")
      o.sim_seed = static_cast<unsigned>(std::stoul(value()));
    else if (a == "--only")
      o.only = value();
    else if (a == "--json")
      o.json = value();
    else if (a == "--params")
      o.params_json = value();
    else if (a == "--min-reached")
      o.min_reached = std::stod(value());
    else if (a == "--smooth")
      o.smooth = std::stod(value());
    else if (a == "--carrot")
      o.carrot = std::stod(value());
    else if (a == "--draw-failures")
      o.draw_dir = value();
    else if (a == "--verbose")
      o.verbose = true;
    else if (a == "--ideal-sim")
      o.ideal_sim = true;
    else if (a == "--localization")
      o.localization = true;
    else if (a == "--exact-odometry")
      o.exact_odometry = true;
    else
      usage(("unknown option " + a).c_str());
  }
  return o;
}

struct Run {
  arrival::PosePair pair;
  server::GoalReport goal;
  bool collision{false};
  double bound{0.0};  // [s] 1.5 * shortest / v_max + 10
};

struct MapResult {
  std::string name, family;
  int cells_w{0}, cells_h{0};
  double roadmap_s{0.0};
  std::vector<Run> runs;
  double sim_s{0.0}, wall_s{0.0}, cpu_s{0.0};
  std::vector<double> route_ms;  // [ms] one route query per pair
  int no_route{0};               // oracle-reachable pairs the planner refused (must be 0)
};

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const double at = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(at));
  const auto hi = std::min(v.size() - 1, lo + 1);
  if (std::isinf(v[lo]) || std::isinf(v[hi])) return v[hi];
  return v[lo] + (at - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

/// Why a run ended, in a few words (for the table's last column).
std::string reason(const Run& r) {
  if (r.collision) return "collision";
  if (r.goal.result == "reached") return r.goal.violations > 0 ? "violation" : "reached";
  if (r.goal.result == "timeout") return "timeout";
  const std::string& m = r.goal.message;
  if (m.find("stuck") != std::string::npos) return "stuck";
  if (m.find("no route") != std::string::npos) return "no route";
  if (m.find("start") != std::string::npos) return "bad start";
  return r.goal.result + ": " + m.substr(0, 40);
}

MapResult run_map(const std::string& name, const std::string& family, const maps::OccupancyMap& map,
                  std::uint64_t pair_seed, int pairs, const Options& o,
                  const server::ServerParams& params) {
  MapResult out;
  out.name = name;
  out.family = family;
  out.cells_w = map.width();
  out.cells_h = map.height();
  const auto field = std::make_shared<const maps::ClearanceMap>(map);
  const arrival::ReachOracle oracle(field, o.corridor);
  const auto drawn = arrival::draw_pairs(oracle, pairs, o.end_clearance, o.min_distance, pair_seed);
  const auto t0 = std::chrono::steady_clock::now();
  maps::PlannerConfig config = server::planner_config(params, o.sim_seed, *field);
  const auto planner = std::make_shared<const maps::RoadmapPlanner>(field, config);
  out.roadmap_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double v_max = params.controller.max_speed;
  // Route query times with the server's planner settings (smoothing included), one per pair.
  for (const auto& pair : drawn) {
    const auto q0 = std::chrono::steady_clock::now();
    const maps::PlanResult route = planner->plan(pair.start, pair.goal);
    out.route_ms.push_back(
        1e3 * std::chrono::duration<double>(std::chrono::steady_clock::now() - q0).count());
    if (route.status != maps::PlanStatus::Exact) ++out.no_route;
  }
  for (const auto& pair : drawn) {
    server::Mission mission;
    mission.initial_pose = pair.start;
    server::MissionStep step;
    step.goal = pair.goal;
    step.timeout = std::max(120.0, 4.0 * pair.shortest / v_max + 60.0);
    mission.steps.push_back(step);
    mission.timeout = step.timeout + 10.0;
    server::OfflineOptions opt;
    opt.params = params;
    opt.seed = o.sim_seed;
    opt.clearance = field;
    opt.planner = planner;
    opt.carrot_lookahead = o.carrot;
    opt.ideal_sim = o.ideal_sim;
    opt.localization = o.localization;
    opt.exact_odometry = o.exact_odometry;
    opt.record_trace = !o.draw_dir.empty();
    const server::MissionReport rep = server::run_offline(mission, map, opt);
    Run run;
    run.pair = pair;
    run.bound = 1.5 * pair.shortest / v_max + 10.0;
    run.collision = !rep.collision.empty();
    if (!rep.goals.empty())
      run.goal = rep.goals.front();
    else
      run.goal.result = "failed", run.goal.message = rep.message;
    if (!o.draw_dir.empty() && (run.goal.result != "reached" || run.collision)) {
      arrival::draw_run(map, rep.trace, pair.start, pair.goal,
                        o.draw_dir / (name + "-" + std::to_string(out.runs.size()) + ".png"));
    }
    out.sim_s += rep.sim_time_s;
    out.wall_s += rep.wall_time_s;
    out.cpu_s += rep.cpu_time_s;
    if (o.verbose) {
      std::printf("  %s (%.2f, %.2f) -> (%.2f, %.2f) L=%.1f m: %s in %.1f s, %d recoveries %s\n",
                  name.c_str(), pair.start.x, pair.start.y, pair.goal.x, pair.goal.y, pair.shortest,
                  reason(run).c_str(), run.goal.time_s, run.goal.recoveries,
                  run.goal.result == "reached" ? "" : run.goal.message.c_str());
      if (run.goal.result != "reached") {
        for (const auto& e : rep.events) std::printf("      %s\n", e.c_str());
      }
      std::fflush(stdout);
    }
    out.runs.push_back(std::move(run));
  }
  return out;
}

struct Row {
  int n{0}, reached{0}, violations{0}, collisions{0}, recoveries{0}, in_bound{0};
  std::array<int, 3> helped{};    // recoveries after which the robot got past, by step
  double median_true_error{NAN};  // [m] true position to goal at arrival (reached runs)
  double med_t{NAN}, p90_t{NAN}, med_ratio{NAN}, med_over_bound{NAN}, med_len_ratio{NAN};
  std::map<std::string, int> ends;
};

Row summarise(const std::vector<const Run*>& runs, double v_max) {
  Row row;
  std::vector<double> times, ratios, over, lens, errors;
  for (const Run* r : runs) {
    ++row.n;
    const bool ok = r->goal.result == "reached" && !r->collision;
    row.reached += ok ? 1 : 0;
    row.violations += r->goal.violations;
    row.collisions += r->collision ? 1 : 0;
    row.recoveries += r->goal.recoveries;
    for (std::size_t k = 0; k < row.helped.size(); ++k)
      row.helped[k] += r->goal.recoveries_helped[k];
    const std::string why = reason(*r);
    if (why != "reached") ++row.ends[why];
    const double ideal = r->pair.shortest / v_max;
    if (ok) {
      times.push_back(r->goal.time_s);
      ratios.push_back(r->goal.time_s / ideal);
      lens.push_back(r->goal.path_length_m / r->pair.shortest);
      row.in_bound += r->goal.time_s <= r->bound ? 1 : 0;
      errors.push_back(r->goal.true_goal_error_m);
    }
    over.push_back(ok ? r->goal.time_s / r->bound : INFINITY);
  }
  row.med_t = quantile(times, 0.5);
  row.p90_t = quantile(times, 0.9);
  row.med_ratio = quantile(ratios, 0.5);
  row.med_over_bound = quantile(over, 0.5);
  row.med_len_ratio = quantile(lens, 0.5);
  row.median_true_error = quantile(errors, 0.5);
  return row;
}

void print_header() {
  std::printf(
      "| map | cells | pairs | reached | median / p90 time [s] | median t / (L/v_max) | "
      "median t / (1.5 L/v_max + 10 s) | path / L | violations | collisions | recoveries | "
      "other ends |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n");
}

void print_row(const std::string& name, const std::string& cells, const Row& r) {
  std::string ends;
  for (const auto& [k, v] : r.ends)
    ends += (ends.empty() ? "" : ", ") + std::to_string(v) + " " + k;
  std::printf(
      "| %s | %s | %d | %d (%.0f %%) | %.1f / %.1f | %.2f | %.2f | %.2f | %d | %d | %d | %s |\n",
      name.c_str(), cells.c_str(), r.n, r.reached, r.n > 0 ? 100.0 * r.reached / r.n : 0.0, r.med_t,
      r.p90_t, r.med_ratio, r.med_over_bound, r.med_len_ratio, r.violations, r.collisions,
      r.recoveries, ends.empty() ? "-" : ends.c_str());
  std::fflush(stdout);
}

bool wanted(const Options& o, const std::string& family) {
  return std::find(o.families.begin(), o.families.end(), family) != o.families.end();
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  server::ServerParams params;
  if (!o.params_json.empty()) {
    const auto table = server::make_param_table();
    server::ServerParams next;
    const auto update = table.apply(params, nlohmann::json::parse(o.params_json), &next);
    if (!update.ok) usage(("--params refused: " + update.message).c_str());
    params = next;
  }
  if (o.smooth > 0.0) params.planner.preferred_clearance = o.smooth;
  const double v_max = params.controller.max_speed;
  std::vector<MapResult> results;
  const auto keep = [&](const std::string& name) {  // --only a|b|c: any of the substrings
    if (o.only.empty()) return true;
    std::stringstream in(o.only);
    for (std::string part; std::getline(in, part, '|');)
      if (!part.empty() && name.find(part) != std::string::npos) return true;
    return false;
  };
  print_header();
  const auto add = [&](MapResult r) {
    std::vector<const Run*> runs;
    for (const Run& run : r.runs) runs.push_back(&run);
    print_row(r.name, std::to_string(r.cells_w) + "x" + std::to_string(r.cells_h),
              summarise(runs, v_max));
    results.push_back(std::move(r));
  };
  const auto seed_of = [](const std::string& name) {
    std::uint64_t h = 1469598103934665603ULL;
    for (const char c : name) h = (h ^ static_cast<unsigned char>(c)) * 1099511628211ULL;
    return h;
  };
  if (wanted(o, "real")) {
    std::vector<std::pair<std::string, fs::path>> real;
    if (fs::exists(o.default_map)) real.emplace_back("nav2_depot", o.default_map);
    if (fs::is_directory(o.maps_dir)) {
      std::vector<fs::path> dirs;
      for (const auto& d : fs::directory_iterator(o.maps_dir))
        if (d.is_directory()) dirs.push_back(d.path());
      std::sort(dirs.begin(), dirs.end());
      for (const auto& d : dirs) {
        if (d.filename() == "nav2_depot") continue;  // maps/default/ is that map
        for (const auto& f : fs::directory_iterator(d)) {
          if (f.path().extension() == ".yaml") real.emplace_back(d.filename().string(), f.path());
        }
      }
    }
    for (const auto& [name, path] : real) {
      if (!keep(name)) continue;
      add(run_map(name, "real", maps::OccupancyMap::load(path), seed_of(name), o.pairs, o, params));
    }
  }
  for (const unsigned seed : o.seeds) {
    if (wanted(o, "office")) {
      auto b = arrival::office_map(seed);
      if (keep(b.name)) add(run_map(b.name, "office", b.map, seed_of(b.name), o.pairs, o, params));
    }
    if (wanted(o, "hall")) {
      auto b = arrival::hall_map(seed);
      if (keep(b.name)) add(run_map(b.name, "hall", b.map, seed_of(b.name), o.pairs, o, params));
    }
    if (wanted(o, "floor")) {
      auto b = arrival::floor_map(seed, o.floor_side);
      if (keep(b.name))
        add(run_map(b.name, "floor", b.map, seed_of(b.name), o.floor_pairs, o, params));
    }
  }
  // Planner figures per map, then the table per family and overall.
  bool ok = true;
  std::map<std::string, std::vector<const Run*>> by_family;
  std::vector<const Run*> all;
  double sim = 0.0, wall = 0.0, cpu = 0.0;
  std::printf(
      "\n| map | roadmap ready [s] | route query median / max [ms] | no route |\n"
      "|---|---|---|---|\n");
  for (const MapResult& r : results) {
    for (const Run& run : r.runs) {
      by_family[r.family].push_back(&run);
      all.push_back(&run);
    }
    sim += r.sim_s;
    wall += r.wall_s;
    cpu += r.cpu_s;
    std::printf("| %s | %.2f | %.1f / %.1f | %d |\n", r.name.c_str(), r.roadmap_s,
                quantile(r.route_ms, 0.5), quantile(r.route_ms, 1.0), r.no_route);
    if (r.no_route > 0) ok = false;
    const std::vector<const Run*> runs = [&] {
      std::vector<const Run*> v;
      for (const Run& run : r.runs) v.push_back(&run);
      return v;
    }();
    const Row row = summarise(runs, v_max);
    if (row.violations > 0 || row.collisions > 0) ok = false;
    if (o.min_reached >= 0.0 && row.n > 0 && 100.0 * row.reached < o.min_reached * row.n)
      ok = false;
  }
  std::printf("\n");
  print_header();
  for (const auto& [family, runs] : by_family)
    print_row("**" + family + "**", "", summarise(runs, v_max));
  const Row total = summarise(all, v_max);
  print_row("**all**", "", total);
  std::printf(
      "\nrecoveries that got the robot past its stall, by step: re-plan %d, back-off + avoid %d, "
      "back-off + other side %d (of %d); median true distance to the goal at arrival %.3f m\n",
      total.helped[0], total.helped[1], total.helped[2], total.recoveries, total.median_true_error);
  std::printf(
      "\nsimulated %.0f s in %.1f s wall, %.1f s CPU: %.0fx real time by the wall clock, %.0fx by "
      "CPU (missions only)\n",
      sim, wall, cpu, wall > 0 ? sim / wall : 0.0, cpu > 0 ? sim / cpu : 0.0);
  if (!o.json.empty()) {
    nlohmann::json j = nlohmann::json::array();
    for (const MapResult& r : results) {
      for (const Run& run : r.runs) {
        j.push_back({{"map", r.name},
                     {"family", r.family},
                     {"start", {run.pair.start.x, run.pair.start.y, run.pair.start.yaw}},
                     {"goal", {run.pair.goal.x, run.pair.goal.y, run.pair.goal.yaw}},
                     {"shortest_m", run.pair.shortest},
                     {"result", run.goal.result},
                     {"end", reason(run)},
                     {"time_s", run.goal.time_s},
                     {"path_m", run.goal.path_length_m},
                     {"recoveries", run.goal.recoveries},
                     {"recoveries_helped", run.goal.recoveries_helped},
                     {"true_goal_error_m", run.goal.true_goal_error_m},
                     {"violations", run.goal.violations},
                     {"min_clearance_m", run.goal.min_clearance_m},
                     {"message", run.goal.message}});
      }
    }
    std::ofstream(o.json) << j.dump(1) << "\n";
  }
  return ok ? 0 : 1;
}
