#pragma once
// What one control period may command without leaving the safe set, computed once for both
// users of the barriers: the CLF-CBF-QP's step() (navigation) and the teleop safety filter
// (an operator's command as the nominal input). Both therefore predict over the same delay,
// compensate the same obstacles, and apply the same barrier rows and braking-distance bound
// (docs/controller.md §3-§4). Internal to the controller; pure computation, no heap.

#include <array>

#include "controller/cbf.hpp"
#include "controller/controller_params.hpp"
#include "controller/delay_prediction.hpp"
#include "controller/obstacles.hpp"
#include "controller/qp_problem.hpp"

namespace safenav::controller {

struct ControlInput;
struct ControlOutput;
enum class ControlStatus : std::uint8_t;

struct SafetyEnvelope {
  /// Ok, or InvalidInput / DelayExceeded / ScanTooOld: then nothing below is meaningful and the
  /// caller sends v = omega = 0.
  ControlStatus fault;
  Prediction pred;        ///< state when the new command takes effect (relative to now)
  Pose2 pose;             ///< that predicted pose, in the frame of ControlInput::pose
  ObstacleSet obstacles;  ///< brought to the predicted pose, radii grown by the errors
  Interval v_box;         ///< reachable in one period within the limits
  Interval w_box;
  Interval w_range;  ///< w_box, or narrowed to the held yaw rate (see hold plan in the .cpp)
  Twist2 brake;      ///< strongest deceleration toward zero the boxes allow
  double v0{0.0};    ///< [m/s] predicted speed
  std::array<Barrier, kMaxObstacles> barriers{};
  std::array<SpeedRow, kMaxObstacles> zeroing{};  ///< unrelaxed zeroing rows
  double forward_bound{0.0};                      ///< [m/s] braking-distance bound, forward
  double reverse_bound{0.0};                      ///< [m/s] same, backing up (mirrored)
  int forward_limiter{-1};  ///< obstacle whose braking bound is forward_bound (-1: none)
  int most_violated{-1};    ///< obstacle with the most negative h (-1: inside the safe set)
};

/// Fills the envelope for `in` with parameters `p` and the controller's own command history
/// (used when in.sent_commands is empty). Also sets out->min_clearance, delay,
/// predicted_velocity, in_safe_set, speed_bound and recovering.
void build_safety_envelope(const ControlInput& in, const ControllerParams& p,
                           const CommandHistory& history, SafetyEnvelope* env, ControlOutput* out);

/// Smallest h over the fallback plan "command v = 0 and yaw rate `omega_cmd`" from `v`, on the
/// given obstacles (moving at their velocity), sampled every 50 ms until the stop.
double fallback_clearance(const SafetyEnvelope& env, const Twist2& v, double omega_cmd,
                          const ControllerParams& p);

}  // namespace safenav::controller
