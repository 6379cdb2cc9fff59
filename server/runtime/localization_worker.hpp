#pragma once
// The localization thread: owns a MonteCarloLocalizer (docs/localization.md) and the map's
// likelihood field, takes (odometry, scan) pairs from the control thread and publishes the
// newest estimate. The control thread only uses the try_ forms (offer, try_latest), so it never
// waits on the filter; inputs offered while the worker is busy are dropped and counted.
// Not yet wired into Runtime / Navigator (docs/localization.md "Open").

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <thread>

#include "controller/pose.hpp"
#include "localization/localization_params.hpp"
#include "localization/monte_carlo_localizer.hpp"
#include "maps/occupancy_map.hpp"
#include "server/nav/mailbox.hpp"

namespace safenav::server {

/// Beams a LocalizationInput holds (the telemetry frame's and the control loop's capacity).
inline constexpr std::size_t kMaxLocalizationBeams = 1441;

/// One scan with the odometry at its time: fixed size, so handing it over does not allocate.
struct LocalizationInput {
  Pose2 odom;                   ///< base_link in odom at the scan
  double stamp{0.0};            ///< [s] the scan's time stamp (steady clock)
  double angle_min{0.0};        ///< [rad]
  double angle_increment{0.0};  ///< [rad]
  double range_min{0.0};        ///< [m]
  double range_max{0.0};        ///< [m]
  Pose2 laser_mount;            ///< laser in base_link
  int beams{0};                 ///< used entries of `ranges` (excess beams are cut)
  std::array<float, kMaxLocalizationBeams> ranges{};
};

/// What the worker publishes after every update or command.
struct LocalizationOutput {
  localization::PoseEstimate estimate;  ///< estimate.valid: a pose was set or spread
  Pose2 last_update_odom;               ///< odometry of the last filter update
  bool needs_scan{false};  ///< initialised, waiting for its first scan (use the next one)
  bool has_map{false};
  double last_update_cpu_s{0.0};  ///< [s] thread CPU time of the last update
  std::uint64_t inputs_used{0};   ///< inputs that ran the filter
  std::uint64_t sequence{0};      ///< increments with every publication
};

class LocalizationWorker {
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
  bool set_pose(const Pose2& map_pose, const Pose2& odom, double sigma_xy, double sigma_yaw);
  /// Global localization from a uniform spread over the map's free space.
  bool global_localization(const Pose2& odom);

  // --- Control thread: never waits.
  /// True if the filter would use a scan taken at `odom`, judged from the last output read.
  static bool scan_due(const LocalizationOutput& last, const Pose2& odom,
                       const localization::LocalizationParams& params);
  /// Hands one input over; false (dropped, counted) if the worker has not taken the previous
  /// one yet or the lock is held right now.
  bool offer(const LocalizationInput& input);
  /// Copies the newest output into *out if newer than *seen (updated); false if none is newer
  /// or the worker is publishing right now (try again next cycle).
  bool try_latest(std::uint64_t* seen, LocalizationOutput* out) const;
  std::uint64_t dropped_inputs() const { return dropped_.load(std::memory_order_relaxed); }

  const localization::LocalizationParams& params() const { return params_; }

 private:
  struct Command {
    enum class Kind { SetMap, SetPose, Global } kind{Kind::SetPose};
    std::shared_ptr<const maps::OccupancyMap> map;
    Pose2 pose;
    Pose2 odom;
    double sigma_xy{0.0};
    double sigma_yaw{0.0};
  };
  void run(std::stop_token stop);
  void execute(const Command& c);
  void use(const LocalizationInput& in);
  void publish();

  localization::LocalizationParams params_;
  std::uint64_t seed_;
  BoundedQueue<Command, 8> commands_;
  BoundedQueue<LocalizationInput, 1> inputs_;
  std::atomic<std::uint64_t> dropped_{0};

  // Worker thread only.
  std::unique_ptr<localization::MonteCarloLocalizer> mcl_;
  LocalizationOutput current_;

  mutable std::mutex out_mutex_;
  LocalizationOutput out_;  // GUARDED_BY(out_mutex_)

  std::jthread thread_;  // last: started once everything above exists
};

}  // namespace safenav::server
