#pragma once
// Route planning off the control thread: one std::jthread owns the map and the PRM roadmap,
// answers route queries, rebuilds the roadmap when the clearance changes and loads new maps.
// Requests come in through bounded queues (the control thread only try-pushes); outcomes go
// back through a mailbox the control thread try-pops. A newer rebuild cancels a running one.

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <stop_token>
#include <string>
#include <thread>
#include <vector>

#include "maps/clearance_overlay.hpp"
#include "maps/occupancy_map.hpp"
#include "maps/roadmap_planner.hpp"
#include "maps/zone_mask.hpp"
#include "server/nav/mailbox.hpp"
#include "server/nav/nav_types.hpp"
#include "server/params/server_params.hpp"

namespace safenav::server {

/// The planner configuration for a parameter set (milestones = the cap, params.planner.milestones).
maps::PlannerConfig planner_config(const ServerParams& params, unsigned seed);
/// The planner configuration for a parameter set on a map: milestones = milestone_density times
/// the free area [m^2] that keeps the route clearance, within [100, params.planner.milestones],
/// so a small map gets a small roadmap instead of the cap (3000 would take 0.4 s on the 30 m
/// default map for no better routes).
maps::PlannerConfig planner_config(const ServerParams& params, unsigned seed,
                                   const maps::ClearanceMap& clearance);
/// The free area [m^2] of `clearance` with at least `required` [m] clearance.
double free_area(const maps::ClearanceMap& clearance, double required);

/// The planner's form of a request's stall-spot zone (none unless avoid_radius > 0).
maps::AvoidZone avoid_zone(const PlanRequest& request);

/// Converts a planner result to the fixed-capacity outcome handed to the Navigator.
void to_outcome(const maps::PlanResult& result, std::uint64_t id, PlanOutcome* out);

/// The clearance overlay of the roadmap in use (issue 19 item 3): its PNG (class per cell,
/// maps/clearance_overlay.hpp), the bands it was classed with and the versions it belongs to.
struct ClearanceOverlay {
  std::uint64_t roadmap_version{0};
  maps::GridFrame frame;  ///< the map's grid (size, resolution, origin)
  maps::ClearanceBands bands;
  std::vector<std::uint8_t> png;
};

/// A notice for operators (sent as an "event", or a "map" broadcast when a map was loaded).
struct PlannerNotice {
  EventLevel level{EventLevel::Info};
  std::string message;
  bool map_changed{false};
  bool zones_changed{false};  ///< new zones are in use (send a "zones" message)
};

/// One zone mask given in memory (the API's set_zones): its map_server YAML and image bytes.
struct ZoneMaskData {
  maps::ZoneFilterInfo info;
  std::string yaml;
  std::vector<std::uint8_t> image;
  std::string name;  ///< labels errors, e.g. "keepout_mask.yaml"
};

/// A zones change for the planner thread: a zones file, or masks in memory; neither clears them.
struct ZonesRequest {
  std::optional<std::filesystem::path> file;
  std::vector<ZoneMaskData> masks;
};

class PlannerWorker {
 public:
  PlannerWorker(std::shared_ptr<const maps::OccupancyMap> map, const ServerParams& params,
                unsigned seed);
  ~PlannerWorker();
  PlannerWorker(const PlannerWorker&) = delete;
  PlannerWorker& operator=(const PlannerWorker&) = delete;

  void start();
  void stop();

  /// Control thread: queues a route query without waiting; false if the queue is busy/full.
  bool try_request_plan(const PlanRequest& request);
  /// Control thread: the oldest outcome, without waiting.
  bool try_take_outcome(PlanOutcome* out) { return outcomes_.try_pop(out); }

  /// Any thread: rebuild the roadmap for `params` (the newest request wins).
  void request_rebuild(const ServerParams& params);
  /// Any thread: load the map at `yaml`, then rebuild the roadmap on it.
  void request_load_map(const std::filesystem::path& yaml);

  /// Any thread: load these zones (on the planner thread: a bad file keeps the current zones and
  /// queues an error notice), then rebuild the roadmap with their keepout cells as obstacles.
  void request_zones(ZonesRequest request);
  /// Before start(): use these zones from the first roadmap on (already loaded and checked).
  void set_initial_zones(std::shared_ptr<const maps::ZoneSet> zones) {
    publish_zones(std::move(zones));
  }
  /// Any thread: the zones in use (never null; empty when there are none).
  std::shared_ptr<const maps::ZoneSet> zones() const;
  std::uint64_t zones_version() const { return zones_version_.load(); }
  /// Control thread only: the zones in use, without waiting or allocating. The pointer stays
  /// valid until the next call (the planner thread frees a zone set only once the control
  /// thread has taken a newer one).
  const maps::ZoneSet* zones_for_control();

  /// Increments whenever a new roadmap (new map or clearance) is in use.
  std::uint64_t roadmap_version() const { return roadmap_version_.load(); }
  bool roadmap_ready() const { return roadmap_version_.load() > 0; }
  /// Any thread: the map routes are planned on.
  std::shared_ptr<const maps::OccupancyMap> map() const;
  std::uint64_t map_version() const { return map_version_.load(); }
  /// Any thread: the overlay of the newest roadmap (null before the first one is built).
  std::shared_ptr<const ClearanceOverlay> clearance_overlay() const;
  /// Any thread: notices since the last call.
  std::vector<PlannerNotice> take_notices();
  /// Called (on the worker thread) after a notice is queued, to wake the network thread.
  void set_wake(std::function<void()> wake) { wake_ = std::move(wake); }
  /// Called (on the worker thread, before start()) when a loaded map and its roadmap are in
  /// use, with the map's clearance field: the simulator swaps its world here.
  using MapHook = std::function<void(const std::shared_ptr<const maps::OccupancyMap>& map,
                                     const maps::ClearanceMap& clearance)>;
  void set_map_hook(MapHook hook) { map_hook_ = std::move(hook); }

 private:
  void run(std::stop_token stop);
  /// Builds a roadmap for `map`; false if cancelled by a newer request.
  bool rebuild(const std::shared_ptr<const maps::OccupancyMap>& map, const ServerParams& params,
               std::stop_token stop);
  void notice(EventLevel level, std::string message, bool map_changed = false,
              bool zones_changed = false);
  /// Builds the zones of a request (throws with the reason).
  static std::shared_ptr<const maps::ZoneSet> build_zones(const ZonesRequest& request);
  /// Makes `zones` the ones in use (worker thread).
  void publish_zones(std::shared_ptr<const maps::ZoneSet> zones);
  /// A route that first leaves a keepout zone the start is in (worker thread).
  maps::PlanResult plan_route(const PlanRequest& request, std::stop_token stop) const;

  unsigned seed_;
  BoundedQueue<PlanRequest, 8> requests_;
  BoundedQueue<PlanOutcome, 4> outcomes_;

  mutable std::mutex mutex_;
  std::condition_variable_any wakeup_;
  std::shared_ptr<const maps::OccupancyMap> map_;     // GUARDED_BY(mutex_)
  std::optional<ServerParams> pending_rebuild_;       // GUARDED_BY(mutex_)
  std::optional<std::filesystem::path> pending_map_;  // GUARDED_BY(mutex_)
  std::optional<ZonesRequest> pending_zones_;         // GUARDED_BY(mutex_)
  std::shared_ptr<const maps::ZoneSet> zones_;        // GUARDED_BY(mutex_)
  std::stop_source build_cancel_;                     // GUARDED_BY(mutex_)
  std::vector<PlannerNotice> notices_;                // GUARDED_BY(mutex_)
  ServerParams params_;                               // GUARDED_BY(mutex_)
  std::shared_ptr<const ClearanceOverlay> overlay_;   // GUARDED_BY(mutex_)

  std::unique_ptr<maps::RoadmapPlanner> planner_;  // worker thread only
  // Worker thread only: the clearance field of clearance_map_ (depends on the map only).
  std::shared_ptr<const maps::ClearanceMap> clearance_;
  std::shared_ptr<const maps::OccupancyMap> clearance_map_;
  // Worker thread only: the field the roadmap is built on: clearance_ itself, or that of the map
  // with the keepout cells of planning_zones_ made obstacles.
  std::shared_ptr<const maps::ClearanceMap> planning_clearance_;
  std::shared_ptr<const maps::ZoneSet> planning_zones_;
  std::shared_ptr<const maps::ClearanceMap> planner_clearance_;  ///< the field planner_ uses
  std::shared_ptr<const maps::ClearanceMap> planner_world_;      ///< its map's own (no keepout)
  // Zone sets handed to the control thread: kept until it has taken a newer one.
  struct ZonesSnapshot {
    std::uint64_t version{0};
    std::shared_ptr<const maps::ZoneSet> zones;
  };
  std::vector<std::unique_ptr<ZonesSnapshot>> snapshots_;  // GUARDED_BY(mutex_)
  std::atomic<const ZonesSnapshot*> published_zones_{nullptr};
  std::atomic<std::uint64_t> control_zones_version_{0};
  std::atomic<std::uint64_t> zones_version_{0};
  std::atomic<std::uint64_t> roadmap_version_{0};
  std::atomic<std::uint64_t> map_version_{1};
  std::function<void()> wake_;
  MapHook map_hook_;
  std::jthread thread_;
};

}  // namespace safenav::server
