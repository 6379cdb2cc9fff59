#pragma once
// The localizer as the localization thread and the offline runner both drive it: a
// MonteCarloLocalizer over the current map's likelihood field, its commands (map, pose
// estimate, global spread), one scan per update, and the LocalizationOutput it publishes. No
// threads here: LocalizationWorker (server/runtime) runs it on its own thread,
// InlineLocalization within the caller's step.

#include <cmath>
#include <memory>

#include "controller/pose.hpp"
#include "localization/localization_params.hpp"
#include "localization/monte_carlo_localizer.hpp"
#include "maps/occupancy_map.hpp"
#include "server/nav/localization_port.hpp"

namespace safenav::server {

class LocalizationCore {
 public:
  /// Throws std::invalid_argument for invalid parameters.
  explicit LocalizationCore(localization::LocalizationParams params = {}, std::uint64_t seed = 1);

  /// A new map: builds its likelihood field (allocates) and forgets the pose. A map without any
  /// cell the robot fits in leaves no filter (has_map false).
  void set_map(const std::shared_ptr<const maps::OccupancyMap>& map);
  /// "2D pose estimate" (ignored without a map). Scans stamped before `not_before` [s] are
  /// ignored from now on: taken before the robot was placed (a simulated teleport, a map load)
  /// while the command was on its way, their odometry belongs to the old place.
  void set_pose(const Pose2& map_pose, const Pose2& odom, double sigma_xy, double sigma_yaw,
                double not_before = -INFINITY);
  /// Uniform spread over the map's free space (ignored without a map).
  void global_localization(const Pose2& odom, double not_before = -INFINITY);
  /// One scan; true if the filter ran (output() changed).
  bool use(const LocalizationInput& in);

  const LocalizationOutput& output() const { return out_; }
  const localization::LocalizationParams& params() const { return params_; }
  /// The filter itself (null without a map): particles for tests and figures.
  const localization::MonteCarloLocalizer* filter() const { return mcl_.get(); }

 private:
  void refresh(bool reset);

  localization::LocalizationParams params_;
  std::uint64_t seed_;
  std::unique_ptr<localization::MonteCarloLocalizer> mcl_;
  LocalizationOutput out_;
  double not_before_{-INFINITY};  ///< [s] inputs stamped earlier are ignored
};

}  // namespace safenav::server
