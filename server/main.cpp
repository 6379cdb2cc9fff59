// safenav: drives a Segway RMP 200 with a Hokuyo laser (or the simulator) to goals set from a
// browser or a script. CLI and wiring only; everything else lives in safenav_server.

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <iostream>
#include <memory>

#include "server/api/access_gate.hpp"
#include "server/api/replay_server.hpp"
#include "server/api/ws_server.hpp"
#include "server/logging/audit_log.hpp"
#include "server/logging/run_log.hpp"
#include "server/recording/foxglove_encode.hpp"
#include "server/recording/recorder.hpp"
#include "server/runtime/recording_control.hpp"
#include "server/runtime/runtime.hpp"
#include "server/runtime/runtime_config.hpp"
#include "server/security/access_controller.hpp"
#include "server/security/listen_policy.hpp"

namespace {
safenav::server::WsServer* g_server = nullptr;
void on_signal(int) {
  if (g_server != nullptr) g_server->request_stop();
}
}  // namespace

int main(int argc, char** argv) {
  using namespace safenav::server;
  CLI::App app{
      "safenav: safe navigation server for a Segway RMP 200 + Hokuyo laser.\n"
      "Start it in simulation with no options, then open the printed URL in a browser:\n"
      "click the map to send the robot to a goal (drag to set its heading).\n"
      "Scripts use the HTTP API (/api/v1/...) or the WebSocket API (docs/api.md)."};
  std::string config_file, map, listen, base, laser, laser_model, web_root;
  int port = -1;
  double rate = 0.0;
  bool realtime = false;
  int realtime_priority = 0;
  std::vector<std::string> params;
  std::vector<double> initial_pose;
  std::string log_level = "info";
  std::string tokens_file, tls_cert, tls_key, log_dir, record_dir, recordings_dir, replay_file;
  app.add_option("--config", config_file, "YAML config file (options below override it)")
      ->check(CLI::ExistingFile);
  app.add_option("--map", map, "map YAML (ROS map_server format); default: the bundled map");
  std::string zones;
  app.add_option("--zones", zones,
                 "keepout / speed zones: a zones YAML listing Nav2 filter masks (docs/maps.md)");
  app.add_option("--listen", listen, "address to listen on (default 127.0.0.1: this machine only)");
  app.add_option("--port", port, "TCP port (default 8080; 0 picks a free one and prints it)");
  app.add_option("--base", base,
                 "sim | rmp-serial:/dev/ttyUSB0 (or rmp:PATH) | rmp-can:can0 (default sim)");
  app.add_option("--laser", laser,
                 "sim | scip-tcp:HOST:PORT | scip-serial:/dev/ttyACM0 (default sim)");
  app.add_option("--laser-model", laser_model, "URG-04LX | UTM-30LX | UST-10LX (default UTM-30LX)");
  app.add_option("--web-root", web_root,
                 "folder with the web UI (default: web/ of the source tree)");
  app.add_option("--rate", rate, "control loop rate [Hz] (default 40)");
  app.add_flag("--realtime", realtime,
               "run the control thread SCHED_FIFO with locked memory (needs CAP_SYS_NICE and "
               "CAP_IPC_LOCK; if refused, says so in the log and runs on normally)");
  app.add_option("--realtime-priority", realtime_priority,
                 "SCHED_FIFO priority of the control thread, 1..99 (default 80; implies "
                 "--realtime)");
  app.add_option("--initial-pose", initial_pose, "X Y YAW: start pose in the map [m m rad]")
      ->expected(3);
  std::string localization;
  app.add_option("--localization", localization,
                 "on | off: laser localization on the map (default on); off = odometry from "
                 "the initial pose")
      ->check(CLI::IsMember({"on", "off"}));
  app.add_option("--param", params, "NAME=VALUE parameter override (repeatable), e.g. z_safe=0.4");
  app.add_option("--log-level", log_level, "debug | info | warn | error");
  app.add_option("--tokens", tokens_file,
                 "token file (make entries with safenav-token); required to listen beyond "
                 "this machine")
      ->check(CLI::ExistingFile);
  app.add_option("--tls-cert", tls_cert, "PEM certificate: serve https/wss (with --tls-key)");
  app.add_option("--tls-key", tls_key, "PEM private key of --tls-cert");
  app.add_option("--log-dir", log_dir,
                 "folder for the run log (JSON lines with the audit trail); default: none");
  auto* record_opt = app.add_option(
      "--record", record_dir,
      "record this run as MCAP into this folder from the start (every Foxglove topic, "
      "one frame per control cycle, plus commands and parameter changes; opens in "
      "Foxglove / Lichtblick); record_start / record_stop (API, UI) also write there. "
      "Default: no recording at start, API recordings go to ./recordings");
  app.add_option("--recordings", recordings_dir,
                 "folder where record_start (API, UI) writes MCAP files (default: --record's "
                 "folder, else ./recordings); requests may name a sub-folder, never leave it")
      ->excludes(record_opt);
  app.add_option("--replay", replay_file,
                 "play an MCAP recording back on 127.0.0.1 (no robot, no devices): through the "
                 "Foxglove WebSocket protocol (pause, seek, speed: rangedPlayback) and in the "
                 "web UI with a timeline; starts when a client subscribes")
      ->check(CLI::ExistingFile);
  CLI11_PARSE(app, argc, argv);

  try {
    spdlog::set_level(spdlog::level::from_str(log_level));
    if (!replay_file.empty()) {
      ReplayConfig replay;
      replay.file = replay_file;
      replay.port = port >= 0 ? port : 8080;
      // The web UI opens the recording with a timeline (docs/ui.md "Replay").
      replay.web_root = std::filesystem::path(web_root.empty() ? SAFENAV_WEB_ROOT : web_root);
      if (!replay.web_root.empty())
        replay.uplot_root = replay.web_root / "node_modules" / "uplot" / "dist";
      ReplayServer server(replay);
      static ReplayServer* g_replay = nullptr;
      g_replay = &server;
      auto stop = [](int) {
        if (g_replay != nullptr) g_replay->request_stop();
      };
      std::signal(SIGINT, stop);
      std::signal(SIGTERM, stop);
      std::signal(SIGPIPE, SIG_IGN);
      std::cout << "safenav: replaying " << replay_file
                << " (Foxglove WebSocket ws://127.0.0.1:" << server.port() << "/)" << std::endl;
      std::cout << "safenav: open http://127.0.0.1:" << server.port() << "/?replay (timeline)"
                << std::endl;
      server.run();
      g_replay = nullptr;
      return 0;
    }
    RuntimeConfig rc;
    NetworkConfig nc;
    nc.web_root = SAFENAV_WEB_ROOT;
    if (!config_file.empty()) load_config_file(config_file, &rc, &nc);
    if (!map.empty()) rc.map_yaml = map;
    if (!zones.empty()) rc.zones_yaml = zones;
    if (!listen.empty()) nc.listen = listen;
    nc.listen = resolve_listen_address(nc.listen);
    if (port >= 0) nc.port = port;
    if (!base.empty()) rc.base = parse_base_spec(base);
    if (!laser.empty()) rc.laser = parse_laser_spec(laser);
    if (!laser_model.empty()) rc.laser_model = laser_model;
    if (!web_root.empty()) nc.web_root = web_root;
    if (rate > 0.0) rc.rate_hz = rate;
    if (!record_dir.empty()) rc.record_dir = record_dir;
    if (!recordings_dir.empty()) rc.record_dir = recordings_dir;
    if (realtime) rc.realtime.enabled = true;
    if (realtime_priority != 0) {
      rc.realtime.enabled = true;
      rc.realtime.priority = realtime_priority;
    }
    if (initial_pose.size() == 3) {
      rc.initial_pose = safenav::Pose2{initial_pose[0], initial_pose[1], initial_pose[2]};
    }
    if (!localization.empty()) rc.localization = localization == "on";
    apply_param_overrides(params, &rc.params);
    if (!tokens_file.empty()) nc.security.tokens_file = tokens_file;
    if (tls_cert.empty() != tls_key.empty()) {
      throw std::invalid_argument("--tls-cert and --tls-key must be given together");
    }
    if (!tls_cert.empty()) nc.security.tls = safenav::security::TlsFiles{tls_cert, tls_key};
    if (!log_dir.empty()) {
      safenav::logging::RunLogConfig log;
      log.directory = log_dir;
      nc.log = log;
    }
    // Refuse a network address without tokens before any device is opened or port bound.
    (void)safenav::security::validate_listen(nc.listen, nc.security.tokens_file.has_value(),
                                             nc.security.tls.has_value());

    std::unique_ptr<safenav::logging::RunLog> run_log;
    if (nc.log) run_log = std::make_unique<safenav::logging::RunLog>(*nc.log);
    safenav::logging::AuditLog audit(run_log.get());

    Runtime runtime(rc);
    WsServerConfig wc;
    wc.listen = nc.listen;
    wc.port = nc.port;
    wc.web_root = nc.web_root;
    if (nc.security.tls) {
      wc.tls_cert = nc.security.tls->cert;
      wc.tls_key = nc.security.tls->key;
    }
    if (!nc.web_root.empty()) wc.uplot_root = nc.web_root / "node_modules" / "uplot" / "dist";
    WsServer server(runtime, wc);
    // Built once the port is bound: the origin policy names the actual port (--port 0).
    safenav::security::AccessController acl(nc.security, nc.listen,
                                            static_cast<std::uint16_t>(server.port()));
    for (const auto& w : acl.warnings()) spdlog::warn("safenav: {}", w);
    AccessGate gate(runtime, acl, &audit);
    server.set_access(&gate);
    server.set_run_log(run_log.get());
    runtime.set_wake([&server] { server.wake(); });
    // Every command that reaches the Runtime (WebSocket or HTTP, accepted or refused), on the
    // lws thread: one non-waiting push each into the running recording, if any.
    runtime.set_audit_hook(
        [&runtime](const SessionInfo& session, const Command& cmd, const Reply& reply) {
          safenav::recording::Recorder* rec = runtime.recording().recorder();
          if (rec == nullptr) return;
          const std::uint64_t ns = safenav::recording::unix_now_ns();
          rec->record_message(safenav::recording::Topic::Commands,
                              safenav::recording::command_message(
                                  session.id, session.role, to_string(cmd.op), reply.ok,
                                  reply.message, safenav::recording::command_fields(cmd), ns),
                              ns);
        });
    g_server = &server;
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    // A peer that hangs up is an I/O error to handle, never a reason for the process to die.
    std::signal(SIGPIPE, SIG_IGN);
    // Likewise a file-size limit (ulimit -f): the run log's write fails with EFBIG and is
    // counted and reported, instead of SIGXFSZ killing the controller.
    std::signal(SIGXFSZ, SIG_IGN);
    runtime.start();
    if (!record_dir.empty()) {
      const Reply started = runtime.recording().start("", runtime.map(), runtime.frame_epoch_ns());
      if (!started.ok) throw std::runtime_error("--record " + record_dir + ": " + started.message);
      std::cout << "safenav: recording to " << started.result["path"].get<std::string>()
                << std::endl;
    }
    std::cout << "safenav: open " << (nc.security.tls ? "https" : "http") << "://" << wc.listen
              << ":" << server.port() << "/" << std::endl;
    server.run();
    g_server = nullptr;
    server.set_access(nullptr);  // the gate dies before the server's sockets do
    server.set_run_log(nullptr);
    runtime.stop();  // stops a running recording after the loop (summary and footer)
    spdlog::info("safenav: stopped");
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "safenav: " << e.what() << std::endl;
    return 2;
  }
}
