#pragma once
// Whether the navigation may trust the localized pose (issue #17 item 3): a rule over the
// estimates the localization thread publishes. Trusted after `converge_updates` good updates in
// a row (confidence, spread); one update below par while trusted = "degraded" (drive slowly);
// `lost_updates` updates below `lost_confidence`, or a correction larger than any odometry
// error between two updates (a jump), = lost. A new pose estimate, global spread or map starts
// it over at "converging". Pure: no clock, no threads, no allocation.

#include <cstdint>

#include "controller/pose.hpp"
#include "server/nav/localization_port.hpp"
#include "server/protocol/telemetry.hpp"

namespace safenav::server {

enum class LocalizationState : std::uint8_t {
  Off,         ///< no localization: the map pose is odometry from the initial pose
  Converging,  ///< started afresh, not yet trusted
  Ok,          ///< trusted
  Lost,        ///< was trusted (or never got an estimate) and no longer is
};
const char* to_string(LocalizationState state);

/// The thresholds (docs/localization.md "In the running robot" lists them with their reasons).
struct LocalizationGuardConfig {
  double trust_confidence{0.5};  ///< [-] an update at or above (and spread within) is good
  double lost_confidence{0.25};  ///< [-] an update below is bad
  int converge_updates{2};       ///< good updates in a row to trust a fresh estimate, >= 1
  /// Good updates in a row (with no recovery particles drawn) to trust a lost estimate again,
  /// or one from a global spread, >= 1. More than an operator's estimate needs: the filter's
  /// first confident hypothesis there is often a look-alike place, and at rest (no-motion
  /// updates) only time tells them apart.
  int recover_updates{8};
  int lost_updates{2};         ///< bad updates in a row to declare the pose lost, >= 1
  double max_sigma_xy{0.25};   ///< [m] largest position std dev (either axis) of a good update
  double max_sigma_yaw{0.15};  ///< [rad] largest heading std dev of a good update
  /// [m] / [rad] A trusted estimate that moves by more than this between two updates (0.25 m of
  /// driving apart) has jumped: odometry is never that wrong over one step.
  double max_jump_xy{0.5};
  double max_jump_yaw{0.35};
  double degraded_speed{0.3};  ///< [m/s] |v| cap while degraded
  /// [s] While not trusted, the control loop hands a scan over this often even if the robot
  /// stands still (no-motion updates), so a held robot can re-converge.
  double stationary_update_period{0.25};
};

/// What the Navigator is told every cycle.
struct LocalizationVerdict {
  LocalizationState state{LocalizationState::Off};
  bool degraded{false};  ///< trusted, but the last update was below par: slow down
  bool has_estimate{false};
  Pose2 map_to_odom;           ///< valid if has_estimate
  double degraded_speed{0.3};  ///< [m/s]
  FixedText reason;            ///< why not trusted (Converging, Lost), for the operator
};

class LocalizationGuard {
 public:
  explicit LocalizationGuard(LocalizationGuardConfig config = {});
  /// A new output of the localization thread (any publication: updates and commands).
  void on_output(const LocalizationOutput& out);
  const LocalizationVerdict& verdict() const { return verdict_; }
  const LocalizationGuardConfig& config() const { return config_; }

 private:
  void judge_update(const LocalizationOutput& out);
  void lose(const char* why);

  LocalizationGuardConfig config_;
  LocalizationVerdict verdict_;
  std::uint64_t resets_{~std::uint64_t{0}};
  std::uint64_t inputs_used_{0};
  int good_{0};
  int needed_{2};  ///< good updates needed to trust the current (not yet trusted) estimate
  int bad_{0};
  bool have_previous_{false};
  Pose2 previous_map_to_odom_;
};

}  // namespace safenav::server
