#include "server/nav/planner_worker.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "maps/zone_planning.hpp"
#include "server/params/format_number.hpp"

namespace safenav::server {
namespace {
/// The smallest roadmap built: below this a PRM with k = 10 neighbours is hardly a graph.
constexpr int kMinMilestones = 100;
}  // namespace

maps::PlannerConfig planner_config(const ServerParams& params, unsigned seed) {
  maps::PlannerConfig config;
  config.robot_radius = params.controller.robot_radius;
  config.z_safe = params.controller.z_safe;
  // Routes keep the controller's own safety margin plus the planner's, so the controller is
  // not forced into avoidance (z2) along every wall of the route.
  config.margin = params.controller.safety_margin + params.planner.route_margin;
  config.milestones = params.planner.milestones;
  // Smoothed routes keep away from walls where there is room (docs/maps.md "Route smoothing").
  config.preferred_clearance = params.planner.preferred_clearance;
  config.max_waypoints = kMaxTelemetryRoute;  // what a route message and the follower hold
  config.build_time_limit = params.planner.build_time_limit;
  config.query_time_limit = params.planner.plan_timeout;
  config.seed = seed;
  return config;
}

double free_area(const maps::ClearanceMap& clearance, double required) {
  std::size_t cells = 0;
  for (const float c : clearance.cells()) cells += c >= required ? 1 : 0;
  const double res = clearance.frame().resolution;
  return static_cast<double>(cells) * res * res;
}

maps::PlannerConfig planner_config(const ServerParams& params, unsigned seed,
                                   const maps::ClearanceMap& clearance) {
  maps::PlannerConfig config = planner_config(params, seed);
  const double wanted = std::ceil(params.planner.milestone_density *
                                  free_area(clearance, config.required_clearance()));
  const int cap = std::max(params.planner.milestones, kMinMilestones);
  config.milestones = static_cast<int>(
      std::clamp(wanted, static_cast<double>(kMinMilestones), static_cast<double>(cap)));
  return config;
}

maps::AvoidZone avoid_zone(const PlanRequest& request) {
  return {{request.avoid_x, request.avoid_y}, request.avoid_radius, request.avoid_penalty};
}

void to_outcome(const maps::PlanResult& result, std::uint64_t id, PlanOutcome* out) {
  out->id = id;
  out->plan_time_s = result.plan_time_s;
  out->count = 0;
  if (result.status != maps::PlanStatus::Exact) {
    out->status = result.status == maps::PlanStatus::Cancelled ? PlanOutcomeStatus::Cancelled
                                                               : PlanOutcomeStatus::Failed;
    out->message.assign(result.message.empty() ? "no route" : result.message.c_str());
    return;
  }
  if (result.waypoints.empty() ||
      result.waypoints.size() > static_cast<std::size_t>(kMaxTelemetryRoute)) {
    out->status = PlanOutcomeStatus::Failed;
    const std::string why = "route has " + std::to_string(result.waypoints.size()) +
                            " waypoints: must be 1.." + std::to_string(kMaxTelemetryRoute);
    out->message.assign(why.c_str());
    return;
  }
  for (const Pose2& p : result.waypoints) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.yaw)) {
      out->status = PlanOutcomeStatus::Failed;
      out->message.assign("planner returned a non-finite waypoint");
      return;
    }
  }
  out->status = PlanOutcomeStatus::Ok;
  out->message.assign(result.message.c_str());
  out->count = static_cast<int>(result.waypoints.size());
  std::copy(result.waypoints.begin(), result.waypoints.end(), out->waypoints.begin());
}

PlannerWorker::PlannerWorker(std::shared_ptr<const maps::OccupancyMap> map,
                             const ServerParams& params, unsigned seed)
    : seed_(seed),
      map_(std::move(map)),
      pending_rebuild_(params),
      zones_(std::make_shared<const maps::ZoneSet>()),
      params_(params) {
  publish_zones(zones_);
}

PlannerWorker::~PlannerWorker() { stop(); }

void PlannerWorker::start() {
  if (thread_.joinable()) return;
  thread_ = std::jthread([this](std::stop_token stop) { run(stop); });
}

void PlannerWorker::stop() {
  if (!thread_.joinable()) return;
  {
    std::lock_guard lock(mutex_);
    build_cancel_.request_stop();
  }
  thread_.request_stop();
  wakeup_.notify_all();
  thread_.join();
}

bool PlannerWorker::try_request_plan(const PlanRequest& request) {
  if (!requests_.try_push(request)) return false;
  // notify without the mutex: never waits; the worker also polls, so a lost wake-up only
  // delays the query by one poll interval.
  wakeup_.notify_one();
  return true;
}

void PlannerWorker::request_rebuild(const ServerParams& params) {
  {
    std::lock_guard lock(mutex_);
    pending_rebuild_ = params;
    params_ = params;
    build_cancel_.request_stop();
  }
  wakeup_.notify_one();
}

void PlannerWorker::request_load_map(const std::filesystem::path& yaml) {
  {
    std::lock_guard lock(mutex_);
    pending_map_ = yaml;
    build_cancel_.request_stop();
  }
  wakeup_.notify_one();
}

void PlannerWorker::request_zones(ZonesRequest request) {
  {
    std::lock_guard lock(mutex_);
    pending_zones_ = std::move(request);
    build_cancel_.request_stop();
  }
  wakeup_.notify_one();
}

std::shared_ptr<const maps::ZoneSet> PlannerWorker::zones() const {
  std::lock_guard lock(mutex_);
  return zones_;
}

const maps::ZoneSet* PlannerWorker::zones_for_control() {
  const ZonesSnapshot* snapshot = published_zones_.load(std::memory_order_acquire);
  if (snapshot == nullptr) return nullptr;
  control_zones_version_.store(snapshot->version, std::memory_order_release);
  return snapshot->zones.get();
}

void PlannerWorker::publish_zones(std::shared_ptr<const maps::ZoneSet> zones) {
  std::lock_guard lock(mutex_);
  zones_ = zones;
  auto snapshot = std::make_unique<ZonesSnapshot>();
  snapshot->version = zones_version_.load() + 1;
  snapshot->zones = std::move(zones);
  published_zones_.store(snapshot.get(), std::memory_order_release);
  zones_version_.store(snapshot->version);
  snapshots_.push_back(std::move(snapshot));
  // Older sets the control thread can no longer be using: it took a newer one since.
  const std::uint64_t taken = control_zones_version_.load(std::memory_order_acquire);
  std::erase_if(snapshots_, [&](const auto& s) {
    return s->version < taken && s.get() != published_zones_.load();
  });
}

std::shared_ptr<const maps::ZoneSet> PlannerWorker::build_zones(const ZonesRequest& request) {
  if (request.file)
    return std::make_shared<const maps::ZoneSet>(maps::ZoneSet::load(*request.file));
  std::vector<maps::ZoneMask> masks;
  for (const ZoneMaskData& m : request.masks) {
    const std::span<const std::uint8_t> image(m.image.data(), m.image.size());
    masks.push_back(maps::ZoneMask::parse(m.yaml, image, m.info, m.name));
  }
  return std::make_shared<const maps::ZoneSet>(std::move(masks), "(sent by a client)");
}

maps::PlanResult PlannerWorker::plan_route(const PlanRequest& request, std::stop_token stop) const {
  // (No field: a new map whose roadmap is still being built; the old roadmap answers alone.)
  if (!planning_clearance_ || planning_clearance_ == clearance_ ||
      planner_->is_valid(request.start.x, request.start.y)) {
    return planner_->plan(request.start, request.goal, avoid_zone(request), stop);
  }
  // The start is inside a keepout zone (or too close to one): leave it the shortest way, then
  // route from where it ends.
  const double required = planner_->config().required_clearance();
  const std::vector<maps::Point2> exit = maps::keepout_exit(
      *clearance_, *planning_clearance_, required, {request.start.x, request.start.y});
  if (exit.size() < 2)
    return planner_->plan(request.start, request.goal, avoid_zone(request), stop);
  const Pose2 from{exit.back().x, exit.back().y, request.start.yaw};
  maps::PlanResult result = planner_->plan(from, request.goal, avoid_zone(request), stop);
  if (result.status != maps::PlanStatus::Exact) return result;
  std::vector<Pose2> route;
  for (std::size_t i = 0; i + 1 < exit.size(); ++i) {
    const double yaw = std::atan2(exit[i + 1].y - exit[i].y, exit[i + 1].x - exit[i].x);
    route.push_back({exit[i].x, exit[i].y, yaw});
    if (i > 0) result.length += std::hypot(exit[i].x - exit[i - 1].x, exit[i].y - exit[i - 1].y);
  }
  result.length +=
      std::hypot(exit.back().x - exit[exit.size() - 2].x, exit.back().y - exit[exit.size() - 2].y);
  route.insert(route.end(), result.waypoints.begin(), result.waypoints.end());
  result.waypoints = std::move(route);
  result.message = "leaving the keepout zone the robot is in first";
  return result;
}

std::shared_ptr<const maps::OccupancyMap> PlannerWorker::map() const {
  std::lock_guard lock(mutex_);
  return map_;
}

std::shared_ptr<const ClearanceOverlay> PlannerWorker::clearance_overlay() const {
  std::lock_guard lock(mutex_);
  return overlay_;
}

std::vector<PlannerNotice> PlannerWorker::take_notices() {
  std::lock_guard lock(mutex_);
  std::vector<PlannerNotice> out;
  out.swap(notices_);
  return out;
}

void PlannerWorker::notice(EventLevel level, std::string message, bool map_changed,
                           bool zones_changed) {
  if (level == EventLevel::Error) {
    spdlog::error("planner: {}", message);
  } else {
    spdlog::info("planner: {}", message);
  }
  {
    std::lock_guard lock(mutex_);
    notices_.push_back({level, std::move(message), map_changed, zones_changed});
  }
  if (wake_) wake_();
}

bool PlannerWorker::rebuild(const std::shared_ptr<const maps::OccupancyMap>& map,
                            const ServerParams& params, std::stop_token stop) {
  if (clearance_map_ != map) {
    clearance_ = std::make_shared<const maps::ClearanceMap>(*map);
    clearance_map_ = map;
    planning_clearance_.reset();
  }
  // The field with the keepout cells as obstacles: taken over only with the roadmap built on
  // it, so that plan_route() always sees the field of the roadmap in use.
  const std::shared_ptr<const maps::ZoneSet> zones = this->zones();
  std::shared_ptr<const maps::ClearanceMap> planning = planning_clearance_;
  if (!planning || planning_zones_ != zones) {
    planning = zones->has_keepout()
                   ? std::make_shared<const maps::ClearanceMap>(maps::with_keepout(*map, *zones))
                   : clearance_;
  }
  auto planner = std::make_unique<maps::RoadmapPlanner>(
      planning, planner_config(params, seed_, *planning), stop);
  const maps::BuildReport& report = planner->build_report();
  if (report.status == maps::PlanStatus::Cancelled) return false;  // a newer request replaces it
  planner_ = std::move(planner);
  planning_clearance_ = std::move(planning);
  planning_zones_ = zones;
  // The overlay is drawn here, on this thread, from the field the roadmap was built on (keepout
  // zones included) with its bands (a few ms per megacell, beside a build of 0.1-1 s), so the
  // network thread only hands it out.
  auto overlay = std::make_shared<ClearanceOverlay>();
  const maps::PlannerConfig& pc = planner_->config();
  overlay->bands = {pc.robot_radius, pc.z_safe, pc.margin};
  overlay->png = maps::encode_clearance_png(*planning_clearance_, overlay->bands);
  overlay->roadmap_version = roadmap_version_.fetch_add(1) + 1;
  overlay->frame = planning_clearance_->frame();
  {
    std::lock_guard lock(mutex_);
    overlay_ = std::move(overlay);
  }
  notice(report.status == maps::PlanStatus::Exact ? EventLevel::Info : EventLevel::Warn,
         "roadmap ready: " + std::to_string(report.milestones) + " milestones, " +
             std::to_string(report.edges) + " edges, clearance " +
             format_number(planner_->config().required_clearance()) + " m, built in " +
             format_number(report.build_time_s) + " s" +
             (report.message.empty() ? "" : " (" + report.message + ")"));
  return true;
}

void PlannerWorker::run(std::stop_token stop) {
  std::unique_lock lock(mutex_);
  while (!stop.stop_requested()) {
    if (pending_zones_) {
      const ZonesRequest request = std::move(*pending_zones_);
      pending_zones_.reset();
      lock.unlock();
      try {
        auto zones = build_zones(request);
        const std::size_t count = zones->masks().size();
        const std::string from = zones->source().string();
        publish_zones(std::move(zones));
        lock.lock();
        if (!pending_rebuild_) pending_rebuild_ = params_;  // keepout changes the roadmap
        lock.unlock();
        notice(EventLevel::Info,
               count == 0 ? std::string("zones cleared")
                          : "zones loaded: " + std::to_string(count) + " mask(s) from " + from,
               false, true);
      } catch (const std::exception& e) {
        notice(EventLevel::Error,
               std::string("zones not loaded, keeping the current ones: ") + e.what());
      }
      lock.lock();
      continue;
    }
    if (pending_map_) {
      const std::filesystem::path path = *pending_map_;
      pending_map_.reset();
      const ServerParams params = params_;
      build_cancel_ = std::stop_source();
      const std::stop_token cancel = build_cancel_.get_token();
      lock.unlock();
      try {
        auto map = std::make_shared<const maps::OccupancyMap>(maps::OccupancyMap::load(path));
        const bool built = rebuild(map, params, cancel);
        lock.lock();
        map_ = map;
        // A build cancelled by a newer request (a parameter change) still needs a roadmap on
        // this map: keep that request, or make one.
        if (built) {
          pending_rebuild_.reset();
        } else if (!pending_rebuild_) {
          pending_rebuild_ = params_;
        }
        lock.unlock();
        map_version_.fetch_add(1);
        if (map_hook_ && clearance_map_ == map) map_hook_(map, *clearance_);
        notice(EventLevel::Info, "map loaded: " + path.string(), true);
      } catch (const std::exception& e) {
        notice(EventLevel::Error,
               std::string("load_map failed, keeping the current map: ") + e.what());
      }
      lock.lock();
      continue;
    }
    if (pending_rebuild_) {
      const ServerParams params = *pending_rebuild_;
      pending_rebuild_.reset();
      auto map = map_;
      build_cancel_ = std::stop_source();
      const std::stop_token cancel = build_cancel_.get_token();
      lock.unlock();
      try {
        rebuild(map, params, cancel);
      } catch (const std::exception& e) {
        notice(EventLevel::Error, std::string("roadmap build failed: ") + e.what());
      }
      lock.lock();
      continue;
    }
    lock.unlock();
    PlanRequest request;
    bool any = false;
    while (requests_.pop(&request)) {
      any = true;
      auto outcome = std::make_unique<PlanOutcome>();
      if (!planner_) {
        outcome->id = request.id;
        outcome->status = PlanOutcomeStatus::Failed;
        outcome->message.assign("no roadmap: the map could not be prepared for planning");
      } else {
        try {
          const maps::PlanResult result = plan_route(request, stop);
          to_outcome(result, request.id, outcome.get());
        } catch (const std::exception& e) {
          outcome->id = request.id;
          outcome->status = PlanOutcomeStatus::Failed;
          outcome->message.assign(e.what());
        }
      }
      // The control thread drains at 40 Hz; wait (briefly) rather than lose an answer.
      while (!outcomes_.push(*outcome) && !stop.stop_requested()) {
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    }
    lock.lock();
    if (!any && !pending_map_ && !pending_rebuild_ && !pending_zones_) {
      wakeup_.wait_for(lock, stop, std::chrono::milliseconds(20), [&] {
        return pending_map_.has_value() || pending_rebuild_.has_value() ||
               pending_zones_.has_value();
      });
    }
  }
}

}  // namespace safenav::server
