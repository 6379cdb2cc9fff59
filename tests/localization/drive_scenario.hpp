#pragma once
// A simulated drive for the localization tests and benchmarks: a tour of PRM routes on a map,
// followed at 0.8 m/s by a simple pure-pursuit unicycle, the true pose seen by the simulated
// laser (maps::LaserSimulator) while the odometry drifts with seeded errors, and the localizer
// fed as the control loop would feed it (every 25 ms, a scan when it wants one).

#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "controller/pose.hpp"
#include "localization/localization_params.hpp"
#include "localization/monte_carlo_localizer.hpp"
#include "maps/laser_random.hpp"
#include "maps/laser_simulator.hpp"
#include "maps/occupancy_map.hpp"

namespace safenav::localization::test {

/// Wheel-odometry errors of a pneumatic-tyred differential base (the RMP 200): a tyre-scale
/// error, a turn-scale error, a yaw drift from unequal wheel diameters, white noise, and now
/// and then a slip.
struct OdometryErrors {
  double linear_scale{0.02};     ///< [-] odometry reads (1 + this) x the distance travelled
  double angular_scale{-0.03};   ///< [-] odometry reads (1 + this) x each turn
  double yaw_per_metre{0.01};    ///< [rad/m] heading drift per metre driven
  double linear_noise{0.01};     ///< [m/sqrt(m)] white noise on the distance
  double angular_noise{0.01};    ///< [rad/sqrt(m + rad)] white noise on the heading
  double slips_per_metre{0.02};  ///< [1/m] rate of slip events
  double slip_distance{0.05};    ///< [m] std dev of the distance lost in a slip
  double slip_yaw{0.03};         ///< [rad] std dev of the heading error of a slip

  static OdometryErrors none() { return {0, 0, 0, 0, 0, 0, 0, 0}; }
};

/// Integrates odometry from true motion increments with OdometryErrors.
class OdometrySimulator {
 public:
  OdometrySimulator(const OdometryErrors& errors, std::uint64_t seed);
  /// The odometry reading after the base moved from `before` to `after` (true map poses).
  const Pose2& advance(const Pose2& before, const Pose2& after);
  const Pose2& odom() const { return odom_; }

 private:
  OdometryErrors e_;
  maps::Xoshiro256pp rng_;
  maps::ZigguratNormal normal_;
  Pose2 odom_;
};

/// A tour: PRM routes through random goals, concatenated, until `length` [m] is driven.
/// Empty if the map has no valid goal pair.
std::vector<Pose2> plan_tour(const maps::OccupancyMap& map, double length, std::uint64_t seed,
                             std::optional<Pose2> start = std::nullopt);

/// A valid start (for the roadmap's clearance) about `distance` [m] from `from`.
std::optional<Pose2> point_at_distance(const maps::OccupancyMap& map, const Pose2& from,
                                       double distance, std::uint64_t seed);

struct DriveConfig {
  /// Legs driven one after the other; between legs the robot is teleported (kidnapped) to the
  /// next leg's start while odometry notices nothing.
  std::vector<std::vector<Pose2>> legs;
  double speed{0.8};         ///< [m/s] cruise
  double period{0.025};      ///< [s] control period (40 Hz)
  double time_limit{600.0};  ///< [s]
  Pose2 laser_mount{0.25, 0.0, 0.0};
  maps::LaserNoise laser_noise{};
  OdometryErrors odometry{};
  LocalizationParams params{};
  std::uint64_t seed{1};
  enum class Start { AtTruth, Offset, Global } start{Start::AtTruth};
  Pose2 initial_offset{};          ///< Offset: error of the pose given (base_link frame)
  double initial_sigma_xy{0.05};   ///< [m] AtTruth/Offset: sigma given with the pose
  double initial_sigma_yaw{0.03};  ///< [rad]
};

struct DriveRecord {
  double t{0.0};  ///< [s]
  int leg{0};
  Pose2 truth;          ///< base_link in map
  Pose2 estimate;       ///< the localizer's map pose for the current odometry
  Pose2 odometry_only;  ///< start pose composed with odometry
  bool updated{false};  ///< the filter ran this step
  double confidence{0.0};
  double update_seconds{0.0};  ///< thread CPU time of the update [s], 0 if none
  int particles{0};
};

/// Drives the legs; one record per control period. `observe` (optional) sees the localizer
/// after every step.
std::vector<DriveRecord> drive(const maps::OccupancyMap& map, const DriveConfig& config,
                               const std::function<void(const MonteCarloLocalizer&)>& observe = {});

/// Position and heading errors over records [from, to).
struct ErrorStats {
  double rms_position{0.0};  ///< [m]
  double max_position{0.0};  ///< [m]
  double rms_yaw{0.0};       ///< [rad]
  double max_yaw{0.0};       ///< [rad]
  int samples{0};
};
ErrorStats errors_of(const std::vector<DriveRecord>& records, bool odometry_only,
                     double from_time = 0.0, double to_time = 1e300);

double position_error(const Pose2& a, const Pose2& b);

/// First time [s] after which the error stays within `tolerance` [m] and `yaw_tolerance` [rad]
/// until `until` [s]; infinity if it never settles.
double settle_time(const std::vector<DriveRecord>& records, double tolerance, double yaw_tolerance,
                   double until = 1e300);

}  // namespace safenav::localization::test
