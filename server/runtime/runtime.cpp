#include "server/runtime/runtime.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <mutex>

#include "hardware/sim/simulated_devices.hpp"
#include "maps/clearance_map.hpp"
#include "maps/default_map.hpp"
#include "server/nav/control_loop.hpp"
#include "server/nav/navigator.hpp"
#include "server/nav/planner_worker.hpp"
#include "server/params/param_store.hpp"
#include "server/protocol/protocol.hpp"
#include "server/recording/foxglove_encode.hpp"
#include "server/runtime/devices.hpp"
#include "server/runtime/localization_worker.hpp"
#include "server/runtime/recording_control.hpp"

namespace safenav::server {

using nlohmann::json;
using protocol::ErrorCode;

json reply_message(const Command& cmd, const Reply& reply) {
  json m;
  if (reply.ok) {
    m = {{"type", protocol::type::kAck}, {"op", to_string(cmd.op)}, {"result", reply.result}};
  } else {
    m = {{"type", protocol::type::kError},
         {"op", to_string(cmd.op)},
         {"code", protocol::to_string(reply.code)},
         {"message", reply.message}};
  }
  if (!cmd.id.is_null()) m["id"] = cmd.id;
  return m;
}

json error_message(const CommandError& e) {
  json m = {{"type", protocol::type::kError},
            {"code", protocol::to_string(e.code)},
            {"message", e.message}};
  if (!e.id.is_null()) m["id"] = e.id;
  if (!e.op.empty()) m["op"] = e.op;
  return m;
}

namespace {

json pose_json(const Pose2& p) { return {{"x", p.x}, {"y", p.y}, {"yaw", p.yaw}}; }

json link_json(hardware::LinkState link) { return hardware::to_string(link); }

}  // namespace

struct Runtime::Impl {
  RuntimeConfig config;
  ParamTable<ServerParams> table{make_param_table()};
  ServerParams params;  // lws thread's view of the published snapshot
  std::unique_ptr<ParamStore> store;
  std::shared_ptr<const maps::OccupancyMap> initial_map;
  // Simulation: the map the simulated world reads (set on the planner thread by load_map; the
  // world only references it, so it is declared before `devices` to outlive it).
  std::shared_ptr<const maps::OccupancyMap> world_map;
  std::unique_ptr<Devices> devices;
  std::unique_ptr<Navigator> navigator;
  std::unique_ptr<PlannerWorker> planner;
  std::unique_ptr<LocalizationWorker> localization;  ///< null with --localization off
  std::unique_ptr<ControlLoop> loop;                 ///< after `localization`: reads it
  // Every cycle's frame for the recorder; declared before `recording`, which consumes it.
  std::unique_ptr<FrameRing> frame_ring{std::make_unique<FrameRing>()};
  std::unique_ptr<RecordingControl> recording;
  std::uint64_t epoch_ns{0};
  double start_time{steady_now()};
  std::function<void()> wake;
  AuditHook audit;
  CommandGate gate;
  bool started{false};
  std::vector<std::string> notices;  // lws thread: params broadcasts waiting for drain_notices

  mutable std::mutex png_mutex;
  mutable std::uint64_t png_version{0};                          // GUARDED_BY(png_mutex)
  mutable std::shared_ptr<const std::vector<std::uint8_t>> png;  // GUARDED_BY(png_mutex)

  Reply submit(const NavCommand& cmd, json result) {
    if (!loop->submit(cmd)) {
      return Reply::refused(ErrorCode::Busy,
                            "the control loop's command queue is full: retry shortly");
    }
    return Reply::accepted(std::move(result));
  }
  bool navigating() const {
    const NavState s = loop->nav_state();
    return s == NavState::Planning || s == NavState::Driving || s == NavState::Paused ||
           s == NavState::Teleop;
  }
  Reply check_in_map(const Pose2& p, const std::string& what) const {
    const auto map = planner->map();
    int col = 0;
    int row = 0;
    if (!map->world_to_cell(p.x, p.y, &col, &row)) {
      const auto o = map->origin();
      return Reply::refused(ErrorCode::InvalidField,
                            what + " (" + format_number(p.x) + ", " + format_number(p.y) +
                                ") m is outside the map: x in [" + format_number(o.x) + ", " +
                                format_number(o.x + map->width() * map->resolution()) +
                                "], y in [" + format_number(o.y) + ", " +
                                format_number(o.y + map->height() * map->resolution()) + "] m");
    }
    return Reply::accepted();
  }
  /// The base's odometry now (what a pose estimate given now refers to).
  Pose2 odometry_now() const { return devices->base->state().odom_pose; }
  /// Hands a pose estimate to the localization thread (σ NaN: the filter's defaults).
  bool estimate_pose(const Pose2& pose, const Pose2& odom, double sigma_xy, double sigma_yaw) {
    const auto& p = localization->params();
    // Scans taken before now saw the robot before this estimate (in simulation: before it was
    // placed there), with odometry of the old place: the filter must not use them.
    return localization->set_pose(
        pose, odom, std::isfinite(sigma_xy) ? sigma_xy : p.initial_sigma_xy,
        std::isfinite(sigma_yaw) ? sigma_yaw : p.initial_sigma_yaw, steady_now());
  }
  Reply localization_command(const Command& cmd);
  Reply execute(const Command& cmd);
  std::filesystem::path resolve_map(const std::string& path, std::string* why) const;
};

Runtime::Runtime(RuntimeConfig config) : impl_(std::make_unique<Impl>()) {
  Impl& im = *impl_;
  im.config = std::move(config);
  controller::validate(im.config.params.controller);
  if (!std::isfinite(im.config.rate_hz) || im.config.rate_hz < 1.0 || im.config.rate_hz > 200.0) {
    throw std::invalid_argument("rate = " + format_number(im.config.rate_hz) +
                                " Hz is invalid: must be in [1, 200]");
  }
  validate(im.config.realtime);
  if (im.config.map_yaml.empty()) im.config.map_yaml = maps::default_map_yaml();
  if (im.config.maps_root.empty()) {
    im.config.maps_root = im.config.map_yaml.parent_path().parent_path();
  }
  im.initial_map =
      std::make_shared<const maps::OccupancyMap>(maps::OccupancyMap::load(im.config.map_yaml));
  const Pose2 start = im.config.initial_pose.value_or(most_open_pose(*im.initial_map));
  im.params = im.config.params;
  // The period the controller plans with is the loop's.
  im.params.controller.control_period = 1.0 / im.config.rate_hz;
  im.store = std::make_unique<ParamStore>(im.params);
  im.devices = open_devices(im.config, *im.initial_map, start);

  NavigatorConfig nav;
  nav.laser_mount = im.devices->laser_mount;
  im.navigator = std::make_unique<Navigator>(im.params, nav);
  if (!im.devices->world) {
    // A real base: odometry starts at zero; the map pose comes from the configuration.
    NavCommand init;
    init.op = NavOp::SetInitialPose;
    init.pose = start;
    im.navigator->handle(init, 0.0);
  }
  im.planner = std::make_unique<PlannerWorker>(im.initial_map, im.params, im.config.seed);
  if (!im.config.zones_yaml.empty()) {
    // Loaded here, before anything runs: a bad zones file stops the start with its reason.
    im.planner->set_initial_zones(
        std::make_shared<const maps::ZoneSet>(maps::ZoneSet::load(im.config.zones_yaml)));
  }
  if (im.config.localization) {
    // The filter starts from the configured (or most open) pose with the default spread: on
    // the real base that pose is a guess; the first scans (taken at rest: no-motion updates)
    // confirm or correct it before any goal is driven.
    im.localization =
        std::make_unique<LocalizationWorker>(localization::LocalizationParams{}, im.config.seed);
    im.localization->set_map(im.initial_map);
    im.estimate_pose(start, im.devices->world ? start : im.odometry_now(), NAN, NAN);
  }
  // Every map loaded at run time goes to the localization thread (its pose is then unknown on
  // the real base: set a pose estimate or start global localization).
  auto localize_on = [&im](const std::shared_ptr<const maps::OccupancyMap>& map) {
    if (im.localization) im.localization->set_map(map);
  };
  if (!im.devices->world) {
    im.planner->set_map_hook([localize_on](const std::shared_ptr<const maps::OccupancyMap>& map,
                                           const maps::ClearanceMap&) { localize_on(map); });
  } else {
    // load_map in simulation moves the robot into the new world: the simulated laser and the
    // collision check see the new map, the robot stands at its most open point, at rest, and
    // navigation is cancelled (a goal in the old map's coordinates means nothing here). Runs on
    // the planner thread, which start() starts once im.loop exists.
    im.planner->set_map_hook([&im, localize_on](
                                 const std::shared_ptr<const maps::OccupancyMap>& map,
                                 const maps::ClearanceMap& clearance) {
      const Pose2 start = most_open_pose(clearance);
      im.devices->world->with([&](hardware::sim::SimulatedWorld& w) { w.set_map(*map, start); });
      im.world_map = map;  // after the swap: the world no longer reads the previous map
      localize_on(map);
      // The simulated robot stands where it was put (odometry restarts there).
      if (im.localization) im.estimate_pose(start, start, NAN, NAN);
      NavCommand cancel;
      cancel.op = NavOp::Cancel;
      for (int i = 0; i < 50 && !im.loop->submit(cancel); ++i) std::this_thread::yield();
      spdlog::info("simulated world now on {}, robot at ({:.2f}, {:.2f}, {:.2f}), stopped",
                   map->source().string(), start.x, start.y, start.yaw);
    });
  }
  im.loop = std::make_unique<ControlLoop>(*im.navigator, *im.devices->base, *im.devices->laser,
                                          *im.planner, *im.store, 1.0 / im.config.rate_hz);
  im.loop->set_realtime(im.config.realtime);
  im.loop->set_frame_ring(im.frame_ring.get());
  im.recording = std::make_unique<RecordingControl>(im.config.record_dir, *im.frame_ring);
  if (im.localization) im.loop->set_localization(im.localization.get(), im.devices->laser_mount);
  spdlog::info("map {} ({}x{} cells at {} m), robot at ({:.2f}, {:.2f}, {:.2f})",
               im.config.map_yaml.string(), im.initial_map->width(), im.initial_map->height(),
               im.initial_map->resolution(), start.x, start.y, start.yaw);
}

Runtime::~Runtime() { stop(); }

void Runtime::start() {
  Impl& im = *impl_;
  if (im.started) return;
  im.started = true;
  auto wake = [&im] {
    if (im.wake) im.wake();
  };
  im.loop->set_wake(wake);
  im.planner->set_wake(wake);
  im.planner->start();
  im.loop->start();
  // Frame t counts from the loop's start, which was a few microseconds ago.
  im.epoch_ns = recording::unix_now_ns();
}

void Runtime::stop() {
  Impl& im = *impl_;
  if (!im.started) return;
  im.started = false;
  im.loop->stop();
  (void)im.recording->stop();  // after the loop: the last cycles are in the file
  im.planner->stop();
  im.devices->base->stop();
}

RecordingControl& Runtime::recording() { return *impl_->recording; }
json Runtime::recording_status() const { return impl_->recording->status(); }
std::uint64_t Runtime::frame_epoch_ns() const { return impl_->epoch_ns; }

void Runtime::set_wake(std::function<void()> wake) { impl_->wake = std::move(wake); }
void Runtime::set_audit_hook(AuditHook hook) { impl_->audit = std::move(hook); }
void Runtime::set_command_gate(CommandGate gate) { impl_->gate = std::move(gate); }

Reply Runtime::execute(const Command& cmd, const SessionInfo& session) {
  Reply reply;
  if (impl_->gate) {
    reply = impl_->gate(session, cmd);
    if (!reply.ok) {
      if (impl_->audit) impl_->audit(session, cmd, reply);
      return reply;
    }
  }
  reply = impl_->execute(cmd);
  if (impl_->audit) {
    impl_->audit(session, cmd, reply);
  } else if (cmd.op != Op::GetParams) {
    spdlog::info("{} {}: {} {}", session.id, to_string(cmd.op), reply.ok ? "accepted" : "refused",
                 reply.ok ? "" : reply.message);
  }
  return reply;
}

std::filesystem::path Runtime::Impl::resolve_map(const std::string& path, std::string* why) const {
  namespace fs = std::filesystem;
  fs::path p(path);
  if (p.extension() != ".yaml" && p.extension() != ".yml") {
    *why = "path '" + path + "' must name a map YAML file (.yaml)";
    return {};
  }
  if (!p.is_absolute()) p = config.maps_root / p;
  std::error_code ec;
  const fs::path real = fs::weakly_canonical(p, ec);
  const fs::path root = fs::weakly_canonical(config.maps_root, ec);
  const auto [root_end, real_it] =
      std::mismatch(root.begin(), root.end(), real.begin(), real.end());
  if (ec || root_end != root.end()) {
    *why = "path '" + path + "' is outside the maps folder " + root.string();
    return {};
  }
  if (!fs::is_regular_file(real, ec)) {
    *why = "no map file at '" + path + "' (looked for " + real.string() + ")";
    return {};
  }
  return real;
}

Reply Runtime::Impl::execute(const Command& cmd) {
  NavCommand nav;
  if ((cmd.op == Op::Goal || cmd.op == Op::Mission || cmd.op == Op::Resume ||
       cmd.op == Op::Teleop) &&
      loop->nav_state() == NavState::EStop) {
    return Reply::refused(ErrorCode::NotAllowed, "emergency stop engaged: release it first");
  }
  switch (cmd.op) {
    case Op::Goal: {
      if (Reply r = check_in_map(cmd.pose, "goal"); !r.ok) return r;
      nav.op = NavOp::Goal;
      nav.pose = cmd.pose;
      return submit(nav, {{"goal", pose_json(cmd.pose)}});
    }
    case Op::Mission: {
      nav.op = NavOp::Mission;
      for (std::size_t i = 0; i < cmd.goals.size(); ++i) {
        if (Reply r = check_in_map(cmd.goals[i], "goals[" + std::to_string(i) + "]"); !r.ok) {
          return r;
        }
        nav.goals[i] = cmd.goals[i];
      }
      nav.goal_count = static_cast<int>(cmd.goals.size());
      return submit(nav, {{"count", nav.goal_count}});
    }
    case Op::Cancel:
      nav.op = NavOp::Cancel;
      return submit(nav, {});
    case Op::Pause:
      nav.op = NavOp::Pause;
      return submit(nav, {});
    case Op::Resume:
      nav.op = NavOp::Resume;
      return submit(nav, {});
    case Op::Release:
      nav.op = NavOp::Release;
      return submit(nav, {});
    case Op::Teleop:
      nav.op = NavOp::Teleop;
      nav.twist = cmd.twist;
      return submit(nav, {{"valid_s", kTeleopValidity}});
    case Op::Estop: {
      nav.op = NavOp::Estop;
      nav.reason.assign(cmd.reason.c_str());
      // An emergency stop must not be lost to a full queue: also stop the base directly.
      devices->base->stop();
      Reply r = submit(nav, {{"reason", cmd.reason}});
      if (!r.ok) {
        for (int i = 0; i < 50 && !loop->submit(nav); ++i) std::this_thread::yield();
        r = Reply::accepted({{"reason", cmd.reason}});
      }
      return r;
    }
    case Op::SetInitialPose: {
      if (Reply r = check_in_map(cmd.pose, "pose"); !r.ok) return r;
      if (navigating()) {
        return Reply::refused(ErrorCode::Busy,
                              "the robot is navigating: cancel before setting the pose");
      }
      if (devices->world) {
        // In simulation the world itself is moved: odometry follows the true pose.
        devices->world->with([&](hardware::sim::SimulatedWorld& w) { w.set_pose(cmd.pose); });
        if (localization) estimate_pose(cmd.pose, cmd.pose, NAN, NAN);
        return Reply::accepted({{"pose", pose_json(cmd.pose)}, {"simulated", true}});
      }
      if (localization) estimate_pose(cmd.pose, odometry_now(), NAN, NAN);
      nav.op = NavOp::SetInitialPose;
      nav.pose = cmd.pose;
      return submit(nav, {{"pose", pose_json(cmd.pose)}});
    }
    case Op::SetParams: {
      ServerParams next;
      const ParamUpdate update = table.apply(params, cmd.values, &next);
      if (!update.ok) return Reply::refused(ErrorCode::InvalidParam, update.message);
      const bool rebuild = roadmap_affected(params, next);
      params = next;
      store->publish(params);
      if (rebuild) planner->request_rebuild(params);
      json changed = json::object();
      const json all = table.values(params);
      for (const auto& name : update.changed) changed[name] = all[name];
      // Every client (including this one) gets the new values.
      notices.push_back(json{{"type", protocol::type::kParams}, {"values", all}}.dump());
      return Reply::accepted({{"values", changed}, {"roadmap_rebuild", rebuild}});
    }
    case Op::GetParams:
      return Reply::accepted({{"values", table.values(params)}});
    case Op::LoadMap: {
      if (navigating()) {
        return Reply::refused(ErrorCode::Busy,
                              "the robot is navigating: cancel before loading a map");
      }
      std::string why;
      const auto path = resolve_map(cmd.path, &why);
      if (path.empty()) return Reply::refused(ErrorCode::InvalidField, why);
      planner->request_load_map(path);
      return Reply::accepted({{"loading", cmd.path}});
    }
    case Op::SetZones: {
      ZonesRequest request;
      if (!cmd.path.empty()) {
        std::string why;
        const auto path = resolve_map(cmd.path, &why);
        if (path.empty()) return Reply::refused(ErrorCode::InvalidField, why);
        request.file = path;
      }
      for (std::size_t i = 0; i < cmd.zone_filters.size(); ++i) {
        const ZoneFilterCommand& f = cmd.zone_filters[i];
        ZoneMaskData mask;
        mask.info = {static_cast<maps::ZoneFilterType>(f.type), f.base, f.multiplier};
        mask.yaml = f.yaml;
        mask.image = f.image;
        mask.name = "filters[" + std::to_string(i) + "]";
        request.masks.push_back(std::move(mask));
      }
      // Decoded and checked on the planner thread: a "zones" message follows (or an error event).
      const std::size_t count = request.masks.size();
      planner->request_zones(std::move(request));
      if (!cmd.path.empty()) return Reply::accepted({{"loading", cmd.path}});
      return Reply::accepted({{"filters", count}});
    }
    case Op::RecordStart:
      return recording->start(cmd.path, planner->map(), epoch_ns);
    case Op::RecordStop:
      return recording->stop();
    case Op::SetPoseEstimate:
    case Op::GlobalLocalization:
      return localization_command(cmd);
    case Op::Subscribe:
    case Op::Heartbeat:
      return Reply::accepted();
    case Op::Auth:
    case Op::LeaseAcquire:
    case Op::LeaseRelease:
    case Op::LeaseHandover:
    case Op::LeaseAccept:
    case Op::LeaseDecline:
    case Op::LeaseRequest:
      return Reply::refused(ErrorCode::Unavailable,
                            "access control is handled by the network front end");
  }
  return Reply::refused(ErrorCode::UnknownOp, "unhandled op");
}

Reply Runtime::Impl::localization_command(const Command& cmd) {
  if (!localization) {
    return Reply::refused(ErrorCode::Unavailable,
                          "localization is off (--localization off): use set_initial_pose");
  }
  const Pose2 odom = odometry_now();
  if (cmd.op == Op::GlobalLocalization) {
    if (!localization->global_localization(odom, steady_now())) {
      return Reply::refused(ErrorCode::Busy, "the localization thread is busy: retry shortly");
    }
    return Reply::accepted({{"particles", localization->params().global_particles}});
  }
  if (Reply r = check_in_map(cmd.pose, "pose"); !r.ok) return r;
  // Allowed while navigating: this is how an operator helps a lost robot. Navigation stays
  // paused until the new estimate is trusted.
  if (!estimate_pose(cmd.pose, odom, cmd.sigma_xy, cmd.sigma_yaw)) {
    return Reply::refused(ErrorCode::Busy, "the localization thread is busy: retry shortly");
  }
  const auto& p = localization->params();
  return Reply::accepted(
      {{"pose", pose_json(cmd.pose)},
       {"sigma_xy", std::isfinite(cmd.sigma_xy) ? cmd.sigma_xy : p.initial_sigma_xy},
       {"sigma_yaw", std::isfinite(cmd.sigma_yaw) ? cmd.sigma_yaw : p.initial_sigma_yaw}});
}

json Runtime::params_message() const {
  return {{"type", protocol::type::kParams}, {"values", impl_->table.values(impl_->params)}};
}

json Runtime::map_message() const {
  const auto map = impl_->planner->map();
  const auto v = impl_->planner->map_version();
  const Pose2 o = map->origin();
  return {{"type", protocol::type::kMap},
          {"version", v},
          {"width", map->width()},
          {"height", map->height()},
          {"resolution", map->resolution()},
          {"origin", {o.x, o.y, o.yaw}},
          {"image", std::string(protocol::kApiPrefix) + "/map.png?v=" + std::to_string(v)},
          {"source", map->source().filename().string()}};
}

json Runtime::zones_message() const {
  const auto zones = impl_->planner->zones();
  const auto v = impl_->planner->zones_version();
  json filters = json::array();
  for (std::size_t i = 0; i < zones->masks().size(); ++i) {
    const maps::ZoneMask& m = zones->masks()[i];
    const maps::GridFrame& f = m.frame();
    filters.push_back({{"type", static_cast<int>(m.info().type)},
                       {"kind", maps::to_string(m.info().type)},
                       {"base", m.info().base},
                       {"multiplier", m.info().multiplier},
                       {"width", f.width},
                       {"height", f.height},
                       {"resolution", f.resolution},
                       {"origin", {f.origin.x, f.origin.y, 0.0}},
                       {"image", std::string(protocol::kApiPrefix) + "/zones/" + std::to_string(i) +
                                     ".png?v=" + std::to_string(v)}});
  }
  return {{"type", protocol::type::kZones},
          {"version", v},
          {"source", zones->source().filename().string()},
          {"filters", filters}};
}

std::shared_ptr<const std::vector<std::uint8_t>> Runtime::zone_png(std::size_t index) const {
  const auto zones = impl_->planner->zones();
  if (index >= zones->masks().size()) return nullptr;
  return std::make_shared<const std::vector<std::uint8_t>>(
      maps::encode_mask_png(zones->masks()[index]));
}

json Runtime::hello(const SessionInfo& session) const {
  return {{"type", protocol::type::kHello},
          {"protocol", protocol::kVersion},
          {"server", protocol::kServerName},
          {"session", session.id},
          {"role", session.role},
          {"params_schema", impl_->table.schema(impl_->params)},
          {"map", map_message()},
          {"zones", zones_message()},
          {"roadmap_ready", impl_->planner->roadmap_ready()}};
}

json Runtime::devices() const {
  const auto base = impl_->devices->base->state();
  const auto laser = impl_->devices->laser->status();
  return {{"base",
           {{"link", link_json(base.link)},
            {"mode", base.mode},
            // [V]; null where the base does not report it (the simulator, a base not yet heard)
            {"battery_voltage",
             base.base_battery_voltage > 0.0 ? json(base.base_battery_voltage) : json(nullptr)},
            {"faults", base.faults}}},
          {"laser",
           {{"link", link_json(laser.link)}, {"model", laser.model}, {"faults", laser.faults}}}};
}

json Runtime::health() const {
  const auto base = impl_->devices->base->state();
  const auto laser = impl_->devices->laser->status();
  const auto stats = impl_->loop->stats();
  const json devices = this->devices();
  const bool ok = base.link == hardware::LinkState::Ok && laser.link == hardware::LinkState::Ok;
  // Start-to-start period percentiles over the last 400 cycles (10 s at 40 Hz).
  std::vector<double> periods;
  impl_->loop->period_samples(&periods);
  if (periods.size() > 400) periods.erase(periods.begin(), periods.end() - 400);
  std::sort(periods.begin(), periods.end());
  auto percentile = [&](double q) {
    return periods.empty() ? 0.0
                           : 1e3 * periods[static_cast<std::size_t>(q * (periods.size() - 1))];
  };
  return {{"status", ok ? "ok" : "degraded"},
          {"uptime_s", steady_now() - impl_->start_time},
          {"devices", devices},
          {"roadmap_ready", impl_->planner->roadmap_ready()},
          {"loop",
           {{"period_ms", impl_->loop->period() * 1e3},
            {"cycles", stats.cycles},
            {"overruns", stats.overruns},
            {"max_cycle_ms", stats.max_cycle_ms},
            {"period_ms_p50", percentile(0.5)},
            {"period_ms_p99", percentile(0.99)},
            {"period_ms_max", percentile(1.0)},
            {"realtime", impl_->loop->realtime_summary()}}}};
}

bool Runtime::read_telemetry(std::uint64_t* seen, TelemetryFrame* out) const {
  return impl_->loop->read_telemetry(seen, out);
}

void Runtime::drain_notices(std::vector<std::string>* out) {
  for (auto& n : impl_->notices) out->push_back(std::move(n));
  impl_->notices.clear();
  NavEvent e;
  while (impl_->loop->take_event(&e)) {
    out->push_back(json{
        {"type", protocol::type::kEvent},
        {"level", to_string(e.level)},
        {"message", e.message.c_str()},
        {"t", e.t}}.dump());
  }
  for (const auto& n : impl_->planner->take_notices()) {
    out->push_back(json{{"type", protocol::type::kEvent},
                        {"level", to_string(n.level)},
                        {"message", n.message},
                        {"t", steady_now() - impl_->start_time}}
                       .dump());
    if (n.map_changed) out->push_back(map_message().dump());
    if (n.zones_changed) out->push_back(zones_message().dump());
  }
}

std::shared_ptr<const maps::OccupancyMap> Runtime::map() const { return impl_->planner->map(); }

std::uint64_t Runtime::map_version() const { return impl_->planner->map_version(); }

std::shared_ptr<const std::vector<std::uint8_t>> Runtime::clearance_png() const {
  auto overlay = impl_->planner->clearance_overlay();
  if (!overlay) return nullptr;
  // Aliasing pointer: the PNG lives as long as the overlay it belongs to.
  return {overlay, &overlay->png};
}

json Runtime::clearance_message() const {
  auto overlay = impl_->planner->clearance_overlay();
  if (!overlay) return nullptr;
  const maps::ClearanceBands& b = overlay->bands;
  const maps::GridFrame& f = overlay->frame;
  return {{"version", overlay->roadmap_version},
          {"width", f.width},
          {"height", f.height},
          {"resolution", f.resolution},
          {"origin", {f.origin.x, f.origin.y, f.origin.yaw}},
          {"bands",
           {{"robot_radius", b.robot_radius},
            {"z_safe", b.z_safe},
            {"margin", b.margin},
            {"keep_out", b.keep_out()},
            {"required", b.required()}}},
          // grey value of each class in the PNG (class x 85)
          {"classes", {{"blocked", 0}, {"too_close", 85}, {"margin", 170}, {"free", 255}}},
          {"image", std::string(protocol::kApiPrefix) +
                        "/clearance.png?v=" + std::to_string(overlay->roadmap_version)}};
}

std::shared_ptr<const std::vector<std::uint8_t>> Runtime::map_png() const {
  std::lock_guard lock(impl_->png_mutex);
  const auto v = impl_->planner->map_version();
  if (!impl_->png || impl_->png_version != v) {
    impl_->png =
        std::make_shared<const std::vector<std::uint8_t>>(impl_->planner->map()->encode_png());
    impl_->png_version = v;
  }
  return impl_->png;
}

}  // namespace safenav::server
