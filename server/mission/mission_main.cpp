// safenav-mission: runs a mission file headless and writes a JSON report. --offline steps the
// Navigator and the simulator in-process; --server URL drives a live safenav over API v1.
// Exit: 0 every goal reached without a clearance violation, 1 the mission failed (goal failed
// or timed out, command refused, emergency stop), 2 bad input, 3 connection failed or lost.

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <cstdlib>
#include <fstream>
#include <iostream>

#include "maps/default_map.hpp"
#include "server/mission/api_client.hpp"
#include "server/mission/mission.hpp"
#include "server/mission/mission_live.hpp"
#include "server/recording/foxglove_encode.hpp"
#include "server/recording/recorder.hpp"
#include "server/runtime/runtime_config.hpp"

namespace {

using namespace safenav::server;

/// One CSV row per control cycle and one comment line per route, for diagnosing a run.
void write_trace(const OfflineTrace& trace, const std::string& file) {
  std::ofstream out(file);
  for (std::size_t i = 0; i < trace.routes.size(); ++i) {
    out << "# route " << i << " at t=" << trace.route_times[i] << " s:";
    for (const auto& w : trace.routes[i]) out << " (" << w.x << ", " << w.y << ")";
    out << "\n";
  }
  out << "t,x,y,yaw,map_clearance,true_clearance,goal,v,omega,route_index,avoiding,active_rows,"
         "perceived_clearance,recovering\n";
  for (const TraceSample& s : trace.samples) {
    out << s.t << ',' << s.pose.x << ',' << s.pose.y << ',' << s.pose.yaw << ','
        << s.map_clearance_m << ',' << s.true_clearance_m << ',' << s.goal << ',' << s.command.v
        << ',' << s.command.omega << ',' << s.route_index << ',' << (s.avoiding ? 1 : 0) << ','
        << s.active_rows << ',' << s.perceived_clearance_m << ',' << (s.recovering ? 1 : 0) << "\n";
  }
  if (!out) throw std::runtime_error("cannot write the trace to " + file);
}

MissionReport run_offline_file(const Mission& mission, const std::string& map, unsigned seed,
                               const std::string& laser_model, bool ideal_sim, bool localization,
                               bool trace, const std::vector<std::string>& params,
                               safenav::recording::Recorder* recorder, const std::string& zones,
                               nlohmann::json* extra) {
  const std::filesystem::path map_path = !map.empty() ? std::filesystem::path(map)
                                         : mission.map.has_value()
                                             ? *mission.map
                                             : safenav::maps::default_map_yaml();
  const auto occupancy = safenav::maps::OccupancyMap::load(map_path);
  OfflineOptions options;
  options.seed = seed;
  options.laser_model = laser_model;
  options.record_trace = trace;
  options.ideal_sim = ideal_sim;
  options.localization = localization;
  options.recorder = recorder;
  options.record_epoch_ns = safenav::recording::unix_now_ns();
  apply_param_overrides(params, &options.params);
  if (!zones.empty()) {
    options.zones = std::make_shared<const safenav::maps::ZoneSet>(
        safenav::maps::ZoneSet::load(std::filesystem::path(zones)));
    (*extra)["zones"] = zones;
  }
  (*extra)["mode"] = "offline";
  (*extra)["map"] = map_path.string();
  (*extra)["sim"] = ideal_sim ? "ideal" : "realistic";
  (*extra)["localization"] = localization ? "on" : "off";
  return run_offline(mission, occupancy, options);
}

MissionReport run_server(const Mission& mission, const std::string& url, const std::string& token,
                         const ApiClientOptions& client_options, nlohmann::json* extra) {
  const ApiEndpoint endpoint = parse_endpoint(url);  // throws invalid_argument: exit 2
  (*extra)["mode"] = "live";
  (*extra)["server"] = endpoint.url();
  if (mission.map) {
    std::cerr << "safenav-mission: note: map is an offline setting; the live server keeps its "
                 "own map (initial_pose is sent as set_pose_estimate)\n";
  }
  std::unique_ptr<ApiClient> client;
  try {
    client = std::make_unique<ApiClient>(endpoint, client_options);
  } catch (const std::runtime_error& e) {
    MissionReport r;
    r.end = MissionEnd::ConnectionLost;
    r.message = e.what();
    return r;
  }
  LiveOptions options;
  options.token = token;
  return run_live(mission, *client, options);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "safenav-mission: run a mission (goals, waits, parameter changes) headless and write a "
      "JSON report.\n"
      "  --offline      step the Navigator and the simulator in-process, as fast as the CPU "
      "allows\n"
      "  --server URL   drive a running safenav (e.g. ws://127.0.0.1:8080 or the http:// address "
      "it prints)\n"
      "Exit status: 0 all goals reached, 1 mission failed (goal, refusal, emergency stop), 2 bad "
      "input, 3 connection failed or lost."};
  std::string mission_file, map, report_file, trace_file, record_dir, laser_model = "UTM-30LX";
  bool offline = false;
  std::string server, token, ca_file;
  bool allow_self_signed = false;
  std::vector<std::string> params;
  unsigned seed = 1;
  app.add_option("mission", mission_file, "mission file (YAML or JSON)")
      ->required()
      ->check(CLI::ExistingFile);
  auto* offline_flag =
      app.add_flag("--offline", offline, "simulate in-process instead of driving a live server");
  auto* server_opt = app.add_option(
      "--server", server, "ws[s]://HOST:PORT[/ws] or http[s]://HOST:PORT of a live safenav");
  offline_flag->excludes(server_opt);
  app.add_option("--token", token,
                 "access token for a server started with --tokens (default: $SAFENAV_TOKEN)")
      ->needs(server_opt);
  app.add_option("--ca", ca_file, "wss: CA bundle to trust (default: the system's)")
      ->needs(server_opt);
  app.add_flag("--allow-self-signed", allow_self_signed,
               "wss: accept a self-signed certificate (testing only)")
      ->needs(server_opt);
  app.add_option("--map", map,
                 "map YAML (offline; default: the mission's map, else the bundled one)")
      ->excludes(server_opt);
  std::string zones;
  app.add_option("--zones", zones,
                 "offline: keepout / speed zones, a zones YAML of Nav2 filter masks (docs/maps.md)")
      ->excludes(server_opt);
  app.add_option("--report", report_file, "write the JSON report here (default: stdout)");
  app.add_option("--trace", trace_file,
                 "offline: write every control cycle (pose, command, mode, clearances) as CSV")
      ->excludes(server_opt);
  app.add_option("--record", record_dir,
                 "offline: write the run as MCAP into this folder (the topics a live safenav "
                 "records; opens in Foxglove / Lichtblick)")
      ->excludes(server_opt);
  app.add_option("--param", params, "NAME=VALUE parameter override (offline, repeatable)")
      ->excludes(server_opt);
  app.add_option("--seed", seed, "roadmap and simulator seed (offline)")->excludes(server_opt);
  std::string localization = "off";
  app.add_option("--localization", localization,
                 "on | off (offline, default off): laser localization in the loop; the "
                 "mission's initial_pose is then its initial estimate")
      ->check(CLI::IsMember({"on", "off"}))
      ->excludes(server_opt);
  bool ideal_sim = false;
  app.add_flag("--ideal-sim", ideal_sim,
               "offline: an ideal base and laser (no delay, exact odometry, instantaneous scans) "
               "instead of the real base's worst realistic values (docs/hardware.md)");
  app.add_option("--laser-model", laser_model, "URG-04LX | UTM-30LX | UST-10LX (offline)")
      ->excludes(server_opt);
  CLI11_PARSE(app, argc, argv);
  spdlog::set_level(spdlog::level::warn);
  try {
    if (!offline && server.empty()) {
      throw std::invalid_argument("say where to run the mission: --offline or --server URL");
    }
    if (token.empty()) {
      if (const char* env = std::getenv("SAFENAV_TOKEN")) token = env;
    }
    const Mission mission = load_mission(mission_file);
    nlohmann::json extra;
    ApiClientOptions client_options;
    client_options.ca_file = ca_file;
    client_options.allow_self_signed = allow_self_signed;
    std::unique_ptr<safenav::recording::Recorder> recorder;
    if (!record_dir.empty()) {
      safenav::recording::RecorderConfig rcfg;
      rcfg.file = safenav::recording::recording_file_in(record_dir);
      rcfg.drop_when_full = false;  // simulated time: wait for the disk rather than drop
      recorder = std::make_unique<safenav::recording::Recorder>(rcfg);
    }
    const MissionReport report =
        offline ? run_offline_file(mission, map, seed, laser_model, ideal_sim, localization == "on",
                                   !trace_file.empty(), params, recorder.get(), zones, &extra)
                : run_server(mission, server, token, client_options, &extra);
    if (recorder) {
      recorder->stop();
      const auto st = recorder->stats();
      extra["recording"] = {{"file", recorder->file().string()},
                            {"messages", st.messages},
                            {"chunks", st.chunks},
                            {"bytes", st.bytes},
                            {"dropped", st.dropped},
                            {"write_errors", st.write_errors}};
    }
    if (!trace_file.empty()) write_trace(report.trace, trace_file);
    nlohmann::json j = to_json(report);
    j.update(extra);
    if (report_file.empty()) {
      std::cout << j.dump(2) << std::endl;
    } else {
      std::ofstream out(report_file);
      out << j.dump(2) << std::endl;
      if (!out) throw std::runtime_error("cannot write the report to " + report_file);
    }
    if (!report.ok) std::cerr << "safenav-mission: " << report.message << std::endl;
    return report.ok ? 0 : std::max(1, exit_code(report.end));
  } catch (const std::exception& e) {
    std::cerr << "safenav-mission: " << e.what() << std::endl;
    return 2;
  }
}
