#include "server/mission/mission.hpp"

#include <yaml-cpp/yaml.h>

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "hardware/sim/simulated_world.hpp"
#include "maps/clearance_map.hpp"
#include "maps/roadmap_planner.hpp"
#include "maps/zone_planning.hpp"
#include "server/nav/inline_localization.hpp"
#include "server/nav/localization_link.hpp"
#include "server/nav/navigator.hpp"
#include "server/nav/planner_worker.hpp"
#include "server/recording/foxglove_encode.hpp"
#include "server/recording/recorder.hpp"
#include "server/runtime/devices.hpp"

namespace safenav::server {
namespace {

double number(const YAML::Node& node, const std::string& where) {
  double v = 0.0;
  try {
    v = node.as<double>();
  } catch (const std::exception&) {
    throw std::invalid_argument(where + " must be a number");
  }
  if (!std::isfinite(v)) throw std::invalid_argument(where + " must be finite");
  return v;
}

double bounded(const YAML::Node& node, const std::string& where, double lo, double hi,
               const char* unit) {
  const double v = number(node, where);
  if (v < lo || v > hi) {
    throw std::invalid_argument(where + " = " + std::to_string(v) + " " + unit +
                                " is out of range [" + std::to_string(lo) + ", " +
                                std::to_string(hi) + "]");
  }
  return v;
}

// A wait or timeout [s]: > 0 (>= 0 for waits), at most a day.
double seconds(const YAML::Node& node, const std::string& where, bool zero_ok) {
  const double v = bounded(node, where, 0.0, kMaxMissionSeconds, "s");
  if (!zero_ok && v <= 0) throw std::invalid_argument(where + " must be > 0 s");
  return v;
}

Pose2 pose(const YAML::Node& node, const std::string& where) {
  if (!node.IsMap()) throw std::invalid_argument(where + " must be a map {x, y, yaw}");
  for (const char* key : {"x", "y"}) {
    if (!node[key]) throw std::invalid_argument(where + "." + key + " is missing");
  }
  return {bounded(node["x"], where + ".x", -kMaxMissionCoordinate, kMaxMissionCoordinate, "m"),
          bounded(node["y"], where + ".y", -kMaxMissionCoordinate, kMaxMissionCoordinate, "m"),
          node["yaw"] ? bounded(node["yaw"], where + ".yaw", -kMaxMissionYaw, kMaxMissionYaw, "rad")
                      : 0.0};
}

void check_step_count(std::size_t n, const std::string& where) {
  if (n > kMaxMissionSteps) {
    throw std::invalid_argument(where + ": " + std::to_string(n) + " steps is too many: at most " +
                                std::to_string(kMaxMissionSteps));
  }
}

nlohmann::json yaml_to_json_numbers(const YAML::Node& node, const std::string& where) {
  if (!node.IsMap()) throw std::invalid_argument(where + " must be a map {name: value}");
  nlohmann::json out = nlohmann::json::object();
  for (const auto& item : node) {
    const std::string name = item.first.as<std::string>();
    out[name] = number(item.second, where + "." + name);
  }
  return out;
}

// Tolerance on "clearance below z_safe" before a cycle counts as a violation [m] (the
// Navigator's rule for the perceived count).
constexpr double kViolationTolerance = 1e-3;

/// [s] CPU time of the calling thread: what a run costs, whatever else the machine is doing.
double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

}  // namespace

Mission parse_mission(const std::string& text, const std::string& where) {
  if (text.size() > kMaxMissionFileBytes) {
    throw std::invalid_argument(where + ": " + std::to_string(text.size()) +
                                " bytes is too large: at most " +
                                std::to_string(kMaxMissionFileBytes));
  }
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const std::exception& e) {
    throw std::invalid_argument(where + ": " + e.what());
  }
  if (!root.IsMap()) throw std::invalid_argument(where + ": must be a map with 'steps'");
  Mission m;
  for (const auto& item : root) {
    const std::string key = item.first.as<std::string>();
    if (key == "steps" || key == "goals") continue;
    if (key == "timeout") {
      m.timeout = seconds(item.second, where + ": timeout", false);
    } else if (key == "initial_pose") {
      m.initial_pose = pose(item.second, where + ": initial_pose");
    } else if (key == "map") {
      m.map = item.second.as<std::string>();
    } else {
      throw std::invalid_argument(where + ": unknown key '" + key + "'");
    }
  }
  // "goals: [...]" is shorthand for a list of goal steps.
  if (const auto goals = root["goals"]) {
    if (!goals.IsSequence()) throw std::invalid_argument(where + ": goals must be a list");
    check_step_count(goals.size(), where);
    for (std::size_t i = 0; i < goals.size(); ++i) {
      MissionStep s;
      s.goal = pose(goals[i], where + ": goals[" + std::to_string(i) + "]");
      if (goals[i]["timeout"])
        s.timeout = seconds(goals[i]["timeout"],
                            where + ": goals[" + std::to_string(i) + "].timeout", false);
      m.steps.push_back(s);
    }
  }
  if (const auto steps = root["steps"]) {
    if (!steps.IsSequence()) throw std::invalid_argument(where + ": steps must be a list");
    check_step_count(steps.size() + m.steps.size(), where);
    for (std::size_t i = 0; i < steps.size(); ++i) {
      const std::string at = where + ": steps[" + std::to_string(i) + "]";
      const YAML::Node s = steps[i];
      MissionStep step;
      if (s["goal"]) {
        step.kind = MissionStep::Kind::Goal;
        step.goal = pose(s["goal"], at + ".goal");
        if (s["timeout"]) step.timeout = seconds(s["timeout"], at + ".timeout", false);
      } else if (s["wait"]) {
        step.kind = MissionStep::Kind::Wait;
        step.wait = seconds(s["wait"], at + ".wait", true);
      } else if (s["params"]) {
        step.kind = MissionStep::Kind::Params;
        step.values = yaml_to_json_numbers(s["params"], at + ".params");
      } else {
        throw std::invalid_argument(at + " must have one of goal, wait, params");
      }
      m.steps.push_back(step);
    }
  }
  if (m.steps.empty()) throw std::invalid_argument(where + ": the mission has no steps");
  return m;
}

Mission load_mission(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw std::invalid_argument("mission " + file.string() + ": cannot open");
  std::stringstream text;
  text << in.rdbuf();
  Mission m = parse_mission(text.str(), "mission " + file.string());
  if (m.map && m.map->is_relative()) m.map = file.parent_path() / *m.map;
  return m;
}

const char* to_string(MissionEnd end) {
  switch (end) {
    case MissionEnd::Completed:
      return "completed";
    case MissionEnd::GoalFailed:
      return "goal_failed";
    case MissionEnd::Refused:
      return "refused";
    case MissionEnd::EmergencyStop:
      return "emergency_stop";
    case MissionEnd::ConnectionLost:
      return "connection_lost";
    case MissionEnd::Timeout:
      return "timeout";
  }
  return "?";
}

int exit_code(MissionEnd end) {
  switch (end) {
    case MissionEnd::Completed:
      return 0;
    case MissionEnd::ConnectionLost:
      return 3;
    default:
      return 1;
  }
}

nlohmann::json to_json(const MissionReport& r) {
  nlohmann::json goals = nlohmann::json::array();
  auto finite_or_null = [](double v) {
    return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
  };
  for (const auto& g : r.goals) {
    goals.push_back({{"goal", {{"x", g.goal.x}, {"y", g.goal.y}, {"yaw", g.goal.yaw}}},
                     {"result", g.result},
                     {"reached", g.result == "reached"},
                     {"time_s", g.time_s},
                     {"path_length_m", g.path_length_m},
                     {"min_clearance_m", finite_or_null(g.min_clearance_m)},
                     {"violations", g.violations},
                     {"clearance_source", g.clearance_source},
                     {"perceived_min_clearance_m", finite_or_null(g.perceived_min_clearance_m)},
                     {"perceived_violations", g.perceived_violations},
                     {"min_map_clearance_m", finite_or_null(g.min_map_clearance_m)},
                     {"recoveries", g.recoveries},
                     {"pose_error_rms_m", finite_or_null(g.pose_error_rms_m)},
                     {"pose_error_max_m", finite_or_null(g.pose_error_max_m)},
                     {"heading_error_rms_deg",
                      finite_or_null(g.heading_error_rms_rad * 180.0 / 3.14159265358979323846)},
                     {"recoveries_helped",
                      {{"replan", g.recoveries_helped[0]},
                       {"back_off_avoid", g.recoveries_helped[1]},
                       {"other_side", g.recoveries_helped[2]}}},
                     {"true_goal_error_m", finite_or_null(g.true_goal_error_m)},
                     {"message", g.message}});
  }
  return {{"ok", r.ok},
          {"end", to_string(r.end)},
          {"goals", goals},
          {"sim_time_s", r.sim_time_s},
          {"wall_time_s", r.wall_time_s},
          {"cpu_time_s", r.cpu_time_s},
          {"speedup", r.wall_time_s > 0 ? r.sim_time_s / r.wall_time_s : 0.0},
          {"speedup_cpu", r.cpu_time_s > 0 ? r.sim_time_s / r.cpu_time_s : 0.0},
          {"collision", r.collision},
          {"message", r.message},
          {"localization", r.localization},
          {"events", r.events}};
}

MissionReport run_offline(const Mission& mission, const maps::OccupancyMap& map,
                          const OfflineOptions& options) {
  const auto wall0 = std::chrono::steady_clock::now();
  const double cpu0 = thread_cpu_seconds();
  MissionReport report;
  ServerParams params = options.params;
  params.controller.control_period = options.period;
  const auto table = make_param_table();

  hardware::sim::SimulationConfig sim = options.ideal_sim ? hardware::sim::SimulationConfig::ideal()
                                                          : hardware::sim::SimulationConfig{};
  // The ideal base applies a command at once: predicting over a delay it does not have would
  // only make the comparison unfair.
  if (options.ideal_sim) params.controller.actuation_delay = 0.0;
  if (options.exact_odometry && !options.ideal_sim)
    sim.odometry_noise = hardware::sim::SimulationConfig::ideal().odometry_noise;
  sim.robot_radius = params.controller.robot_radius;
  sim.laser_mount = options.laser_mount;
  sim.laser = laser_geometry(options.laser_model);
  sim.seed = options.seed;
  hardware::sim::SimulatedWorld world(map, sim);
  // One clearance field for the start pose, the true-clearance record and every roadmap.
  const auto field =
      options.clearance ? options.clearance : std::make_shared<const maps::ClearanceMap>(map);
  const maps::ClearanceMap& clearance = *field;
  const Pose2 start = mission.initial_pose.value_or(most_open_pose(clearance));
  world.set_pose(start);

  // Routes are planned on the map with the keepout cells made obstacles (maps/zone_planning).
  const bool keepout = options.zones && options.zones->has_keepout();
  const auto planning_field =
      keepout ? std::make_shared<const maps::ClearanceMap>(maps::with_keepout(map, *options.zones))
              : field;
  std::shared_ptr<const maps::RoadmapPlanner> planner =
      options.planner && !keepout
          ? options.planner
          : std::make_shared<const maps::RoadmapPlanner>(
                planning_field, planner_config(params, options.seed, *planning_field));
  NavigatorConfig nav_config;
  nav_config.laser_mount = options.laser_mount;
  if (std::isfinite(options.carrot_lookahead))
    nav_config.carrot_lookahead = options.carrot_lookahead;
  Navigator nav(params, nav_config);
  nav.set_zones(options.zones.get());
  // Localization in the loop: the filter on this map, started from the mission's start pose.
  std::unique_ptr<InlineLocalization> localizer;
  std::unique_ptr<LocalizationLink> link;
  if (options.localization) {
    localizer =
        std::make_unique<InlineLocalization>(localization::LocalizationParams{}, options.seed);
    localizer->core().set_map(
        std::shared_ptr<const maps::OccupancyMap>(&map, [](const maps::OccupancyMap*) {}));
    const auto& lp = localizer->params();
    localizer->core().set_pose(start, world.base_state().odom_pose, lp.initial_sigma_xy,
                               lp.initial_sigma_yaw);
    link = std::make_unique<LocalizationLink>(*localizer, options.laser_mount);
    report.localization = "on";
  } else if (options.initial_pose_error.x != 0.0 || options.initial_pose_error.y != 0.0 ||
             options.initial_pose_error.yaw != 0.0) {
    NavCommand wrong;
    wrong.op = NavOp::SetInitialPose;
    wrong.pose = compose(start, options.initial_pose_error);
    nav.handle(wrong, 0.0);
  }
  auto frame = std::make_unique<TelemetryFrame>();
  auto outcome = std::make_unique<PlanOutcome>();

  const double dt = options.period;
  double t = 0.0;
  Twist2 last_command;
  recording::Recorder* const rec = options.recorder;
  auto stamp = [&] { return recording::frame_time_ns(options.record_epoch_ns, t); };
  // What the mission did, as a live server records a client's commands.
  auto record_command = [&](const Command& c, bool ok, const std::string& message) {
    if (rec == nullptr) return;
    rec->record_message(recording::Topic::Commands,
                        recording::command_message("mission", "operator", to_string(c.op), ok,
                                                   message, recording::command_fields(c), stamp()),
                        stamp());
  };
  if (rec != nullptr) {
    rec->record_map(std::shared_ptr<const maps::OccupancyMap>(&map, [](const auto*) {}), stamp());
    rec->record_message(recording::Topic::Params,
                        recording::params_message(table.values(params), stamp()), stamp());
  }
  auto cycle = [&] {
    world.advance(dt);
    t += dt;
    const auto& scan = world.latest_scan();
    const hardware::BaseState base = world.base_state();
    if (link) nav.set_localization(link->cycle(t, base, scan ? &*scan : nullptr), t);
    const Twist2 cmd = nav.step(t, base, scan ? &*scan : nullptr, frame.get());
    if (link) link->fill(frame.get());
    world.set_command(cmd);
    PlanRequest request;
    if (nav.take_plan_request(&request)) {
      const maps::PlanResult result =
          planner->plan(request.start, request.goal, avoid_zone(request));
      if (options.record_trace && !result.waypoints.empty()) {
        report.trace.routes.push_back(result.waypoints);
        report.trace.route_times.push_back(t);
      }
      to_outcome(result, request.id, outcome.get());
      nav.on_plan_outcome(*outcome, t);
    }
    NavEvent event;
    while (nav.take_event(&event)) {
      char line[sizeof(event.message.text) + 48];
      std::snprintf(line, sizeof line, "t=%.2f s %s: %s", event.t, to_string(event.level),
                    event.message.c_str());
      report.events.emplace_back(line);
      if (rec != nullptr) {
        const auto ns = recording::frame_time_ns(options.record_epoch_ns, event.t);
        rec->record_message(
            recording::Topic::Events,
            recording::log_message(to_string(event.level), event.message.c_str(), ns), ns);
      }
    }
    if (rec != nullptr) rec->record_frame(*frame, stamp());
    last_command = cmd;
    if (options.on_cycle) options.on_cycle(t, world);
  };

  // A few cycles first, so the Navigator has a pose and a scan before the first goal.
  for (int i = 0; i < 8; ++i) cycle();
  bool failed = false;
  for (const MissionStep& step : mission.steps) {
    if (failed || t >= mission.timeout) break;
    if (step.kind == MissionStep::Kind::Wait) {
      const double end = std::min(t + step.wait, mission.timeout);  // waits end with it
      while (t < end) cycle();                                      // cycle() advances t
      continue;
    }
    if (step.kind == MissionStep::Kind::Params) {
      ServerParams next;
      const ParamUpdate update = table.apply(params, step.values, &next);
      if (rec != nullptr) {
        Command c;
        c.op = Op::SetParams;
        c.values = step.values;
        record_command(c, update.ok, update.message);
        if (update.ok) {
          rec->record_message(recording::Topic::Params,
                              recording::params_message(table.values(next), stamp()), stamp());
        }
      }
      if (!update.ok) {
        report.message = "params step refused: " + update.message;
        report.end = MissionEnd::Refused;
        failed = true;
        break;
      }
      if (roadmap_affected(params, next)) {
        planner = std::make_shared<const maps::RoadmapPlanner>(
            planning_field, planner_config(next, options.seed, *planning_field));
      }
      params = next;
      nav.set_params(params);
      continue;
    }
    NavCommand cmd;
    cmd.op = NavOp::Goal;
    cmd.pose = step.goal;
    nav.handle(cmd, t);
    if (rec != nullptr) {
      Command c;
      c.op = Op::Goal;
      c.pose = step.goal;
      record_command(c, true, "");
    }
    GoalReport g;
    g.goal = step.goal;
    g.min_map_clearance_m = INFINITY;
    g.min_clearance_m = INFINITY;
    const double t_goal = t;
    double error_sq = 0.0, heading_sq = 0.0, error_max = 0.0;
    int error_samples = 0;
    while (!nav.mission_done() && t - t_goal < step.timeout && t < mission.timeout) {
      cycle();
      {
        // Where the Navigator believes the robot is, against the truth.
        const Pose2 est = nav.pose();
        const Pose2 truth = world.true_pose();
        const double e = std::hypot(est.x - truth.x, est.y - truth.y);
        const double h = wrap_angle(est.yaw - truth.yaw);
        error_sq += e * e;
        heading_sq += h * h;
        error_max = std::max(error_max, e);
        ++error_samples;
      }
      // The safety figure is the truth, not what the laser saw: the simulator's disc at its
      // true pose against the map and the true people (they move within one cycle).
      const Pose2 p = world.true_pose();
      const double radius = params.controller.robot_radius;
      const double map_clearance = clearance.clearance_bilinear(p.x, p.y) - radius;
      double true_clearance = map_clearance;
      for (const maps::MovingCircle& person : world.people()) {
        true_clearance = std::min(
            true_clearance, std::hypot(person.x - p.x, person.y - p.y) - person.radius - radius);
      }
      g.min_map_clearance_m = std::min(g.min_map_clearance_m, map_clearance);
      g.min_clearance_m = std::min(g.min_clearance_m, true_clearance);
      if (true_clearance < params.controller.z_safe - kViolationTolerance) ++g.violations;
      if (options.record_trace) {
        const NavDiagnostics d = nav.diagnostics();
        report.trace.samples.push_back({t, p, map_clearance, true_clearance,
                                        static_cast<int>(report.goals.size()), last_command,
                                        d.route_index, d.avoiding, d.active_rows,
                                        d.perceived_clearance, d.recovery != RecoveryPhase::Idle});
      }
      if (world.collision()) {
        report.collision = world.collision()->what;
        break;
      }
    }
    const GoalRecord& rec = nav.goal_records()[0];
    g.time_s = t - t_goal;
    if (error_samples > 0) {
      g.pose_error_rms_m = std::sqrt(error_sq / error_samples);
      g.pose_error_max_m = error_max;
      g.heading_error_rms_rad = std::sqrt(heading_sq / error_samples);
    }
    g.path_length_m = rec.path_length;
    g.perceived_min_clearance_m = rec.min_clearance;
    g.perceived_violations = rec.violations;
    g.recoveries = rec.recoveries;
    g.recoveries_helped = rec.helped;
    g.true_goal_error_m =
        std::hypot(world.true_pose().x - step.goal.x, world.true_pose().y - step.goal.y);
    g.message = rec.message.c_str();
    if (rec.result == GoalResult::Reached) {
      g.result = "reached";
    } else if (rec.result == GoalResult::Active) {
      g.result = "timeout";
      g.message = "not reached within " + std::to_string(step.timeout) + " s";
      NavCommand cancel;
      cancel.op = NavOp::Cancel;
      nav.handle(cancel, t);
    } else {
      g.result = to_string(rec.result);
    }
    if (!report.collision.empty()) {
      g.result = "failed";
      g.message = "collision: " + report.collision;
    }
    failed = g.result != "reached" || g.violations > 0;
    report.goals.push_back(g);
  }
  report.sim_time_s = t;
  report.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  report.cpu_time_s = thread_cpu_seconds() - cpu0;
  int goals = 0;
  for (const auto& s : mission.steps) goals += s.kind == MissionStep::Kind::Goal ? 1 : 0;
  report.ok = !failed && report.collision.empty() && static_cast<int>(report.goals.size()) == goals;
  if (!report.ok && report.end == MissionEnd::Completed) {
    report.end = t >= mission.timeout ? MissionEnd::Timeout : MissionEnd::GoalFailed;
  }
  if (report.message.empty()) {
    report.message = report.ok ? "all goals reached" : "mission failed";
  }
  return report;
}

}  // namespace safenav::server
