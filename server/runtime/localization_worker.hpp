#pragma once
// The localization thread: owns a MonteCarloLocalizer (docs/localization.md) and the map's
// likelihood field, takes (odometry, scan) pairs from the control thread and publishes the
// newest estimate. The control thread only uses the try_ forms (offer, try_latest), so it never
// waits on the filter; inputs offered while the worker is busy are dropped and counted.
// The filter and its bookkeeping are server/nav/localization_core (shared with the offline
// runner's InlineLocalization); this class only adds the thread and the hand-off.

#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <memory>
#include <mutex>
#include <thread>

#include "controller/pose.hpp"
#include "localization/localization_params.hpp"
#include "localization/monte_carlo_localizer.hpp"
#include "maps/occupancy_map.hpp"
#include "server/nav/localization_core.hpp"
#include "server/nav/localization_port.hpp"
#include "server/nav/mailbox.hpp"

namespace safenav::server {

class LocalizationWorker final : public LocalizationPort {
 public:
  /// Starts the thread. Throws std::invalid_argument for invalid parameters.
  explicit LocalizationWorker(localization::LocalizationParams params = {}, std::uint64_t seed = 1);
  ~LocalizationWorker();  ///< stops and joins the thread
  LocalizationWorker(const LocalizationWorker&) = delete;
  LocalizationWorker& operator=(const LocalizationWorker&) = delete;

  // --- Commands (any thread but the control thread: they may wait briefly for the lock).
  // false if the command queue is full.
  /// A new map: the worker builds its field and forgets the pose (set one or spread).
  bool set_map(std::shared_ptr<const maps::OccupancyMap> map);
  /// "2D pose estimate": base_link at `map_pose` when odometry read `odom`.
  /// Scans stamped before `not_before` [s, steady clock] are ignored afterwards (see
  /// LocalizationCore::set_pose).
  bool set_pose(const Pose2& map_pose, const Pose2& odom, double sigma_xy, double sigma_yaw,
                double not_before = -INFINITY);
  /// Global localization from a uniform spread over the map's free space.
  bool global_localization(const Pose2& odom, double not_before = -INFINITY);

  // --- Control thread: never waits.
  /// True if the filter would use a scan taken at `odom`, judged from the last output read.
  static bool scan_due(const LocalizationOutput& last, const Pose2& odom,
                       const localization::LocalizationParams& params) {
    return localization_scan_due(last, odom, params);
  }
  /// Hands one input over; false (dropped, counted) if the worker has not taken the previous
  /// one yet or the lock is held right now.
  bool offer(const LocalizationInput& input) override;
  /// Copies the newest output into *out if newer than *seen (updated); false if none is newer
  /// or the worker is publishing right now (try again next cycle).
  bool try_latest(std::uint64_t* seen, LocalizationOutput* out) const override;
  std::uint64_t dropped_inputs() const { return dropped_.load(std::memory_order_relaxed); }

  const localization::LocalizationParams& params() const override { return core_.params(); }

 private:
  struct Command {
    enum class Kind { SetMap, SetPose, Global } kind{Kind::SetPose};
    std::shared_ptr<const maps::OccupancyMap> map;
    Pose2 pose;
    Pose2 odom;
    double sigma_xy{0.0};
    double sigma_yaw{0.0};
    double not_before{-INFINITY};
  };
  void run(std::stop_token stop);
  void execute(const Command& c);
  void publish();

  BoundedQueue<Command, 8> commands_;
  BoundedQueue<LocalizationInput, 1> inputs_;
  std::atomic<std::uint64_t> dropped_{0};

  LocalizationCore core_;  // worker thread only, once the thread runs

  mutable std::mutex out_mutex_;
  LocalizationOutput out_;  // GUARDED_BY(out_mutex_)

  std::jthread thread_;  // last: started once everything above exists
};

}  // namespace safenav::server
