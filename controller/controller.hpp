#pragma once
// The CLF-CBF-QP controller: one call per control period, data in, data out, plus a status
// (style.md habit 1). Pure computation: no I/O, no heap allocation in step().

#include <cmath>
#include <cstdint>
#include <span>

#include "controller/controller_params.hpp"
#include "controller/delay_prediction.hpp"
#include "controller/obstacles.hpp"
#include "controller/qp_problem.hpp"
#include "controller/qp_solver.hpp"
#include "controller/safety_envelope.hpp"

namespace safenav::controller {

/// Outcome of one step. Anything but Ok/GoalReached/Stuck means the command is the fallback:
/// v = 0 (the base brakes at its own limit) and omega = 0, except Infeasible, which may turn
/// (in place, or away while braking when that keeps more clearance).
enum class ControlStatus : std::uint8_t {
  Ok,             ///< command from the QP (or the final in-place turn)
  GoalReached,    ///< final goal within both tolerances; braking to a stop
  InvalidInput,   ///< a non-finite or out-of-range input; braking
  Infeasible,     ///< no admissible command keeps every barrier (e.g. an obstacle appeared
                  ///< inside the braking distance); braking, the best the base can do
  SolverFailed,   ///< the QP solver gave up; braking
  DelayExceeded,  ///< measured command delay above max_actuation_delay: refusing to move
  ScanTooOld,     ///< obstacle data older than max_scan_age: refusing to move
  Stuck,          ///< no progress (0.25 m moved or 0.05 m nearer the goal) for
                  ///< equilibrium_timeout: the command (safe)
                  ///< applies the deadlock rule (docs/controller.md §5)
};
const char* to_string(ControlStatus status);

/// Steering objective in use (paper §II-C: two QP control laws).
enum class SteeringMode : std::uint8_t {
  GoToTarget,  ///< z1, drive to the target pose
  Avoid,       ///< z2, steer to the avoidance heading
};
const char* to_string(SteeringMode mode);

struct ControlInput {
  Pose2 pose;             ///< robot pose (odom or map)
  Twist2 velocity;        ///< measured body velocity (or the last command if unmeasured)
  Pose2 goal;             ///< target pose, same frame as `pose`
  bool final_goal{true};  ///< false: intermediate waypoint, pass it without stopping
  ObstacleSet obstacles;  ///< in base_link at the scan's time stamp (see scan_age)
  /// [s] measured delay from returning a command to the base applying it; negative: use
  /// ControllerParams::actuation_delay.
  double command_delay{-1.0};
  /// [s] age of `obstacles`: time of `pose` minus the scan's time stamp (>= 0).
  double scan_age{0.0};
  /// [s] the laser's own scan period (its PARA/`scan_time`, e.g. SCIP's 60 / SCAN rpm); 0:
  /// unknown. A scan up to max_scan_age_periods of these old is accepted besides max_scan_age.
  double scan_period{0.0};
  /// Commands sent in the last periods, oldest first (back() = one period ago). Empty: the
  /// controller's own outputs since reset(), which is right when each is sent unchanged.
  std::span<const Twist2> sent_commands{};
  /// [m/s] Forward speed limit of this step below max_speed (a speed zone); +inf: none. Must
  /// be >= 0 (NaN or negative is invalid input).
  double speed_limit{INFINITY};
};

struct ControlOutput {
  Twist2 command;  ///< to send to the base
  ControlStatus status{ControlStatus::InvalidInput};
  SteeringMode mode{SteeringMode::GoToTarget};
  QpStatus qp_status{QpStatus::InvalidInput};  ///< InvalidInput also when no QP was solved
  bool aligning{false};                        ///< final in-place turn to the goal heading
  bool in_safe_set{true};                      ///< every barrier h >= 0 at this step
  double r{0.0};                               ///< [m] distance to the goal
  double V1{0.0};                              ///< go-to-target CLF
  double V2{0.0};                              ///< steering CLF of the active mode
  /// [m] min over the obstacle discs as given (radius = point_radius for scan points) of
  /// d - R - radius, at the current pose; +inf if none
  double min_clearance{0.0};
  double speed_bound{0.0};            ///< [m/s] braking-distance bound on the speed command
  double delay{0.0};                  ///< [s] command delay the step predicted over
  Twist2 predicted_velocity{};        ///< at the instant the command takes effect
  bool recovering{false};             ///< outside the safe set: backing out slowly
  double lambda1{0.0}, lambda2{0.0};  ///< CLF slacks
  double alpha1{0.0}, alpha2{0.0};    ///< chosen CLF decay rates (negative)
  int active_rows{0};  ///< barrier rows active at the optimum (incl. the braking bound)
  int qp_iterations{0};
  double solve_time_us{0.0};  ///< [us] wall time of the whole step
};

/// What made the teleop safety filter change the operator's command (the first that applies,
/// the speed before the yaw rate).
enum class FilterLimit : std::uint8_t {
  None,          ///< the command passed unchanged
  BrakingBound,  ///< the braking-distance bound of an obstacle capped the speed
  Barrier,       ///< a barrier row (zeroing or reciprocal CBF) of an obstacle capped the speed
  Recovery,      ///< outside the safe set: recovery_speed caps the speed
  Acceleration,  ///< the base cannot change its speed or yaw rate that fast in one period
  SpeedLimit,    ///< max_speed, a speed zone's limit (or max_reverse_speed > 0) reached
  NoReverse,     ///< backing up asked for, but max_reverse_speed = 0 (the laser sees no rear)
  YawRate,       ///< max_yaw_rate reached
  Infeasible,    ///< no reachable speed keeps the braking distance: braking
  Fault,         ///< invalid input, delay or scan age beyond the limits: stopped
};
const char* to_string(FilterLimit limit);

/// The teleop safety filter's answer: the command to send and why it differs from the asked one.
struct FilterOutput {
  ControlOutput control;  ///< command, status, clearance, speed bound (no CLF terms)
  Twist2 nominal;         ///< the operator's command, as given
  FilterLimit limit{FilterLimit::None};
  /// Index into ControlInput::obstacles of the obstacle behind `limit`, -1 if none.
  int obstacle{-1};
};

/// The CLF-CBF-QP controller (docs/controller.md). Not thread safe: one per control loop.
class Controller {
 public:
  /// Throws std::invalid_argument with every validation message if `params` is invalid.
  explicit Controller(ControllerParams params);

  /// One control period. Never throws; bad input gives InvalidInput and the brake command.
  ControlOutput step(const ControlInput& input);

  /// The teleop safety filter: minimises |u - nominal|^2 over u = (v, omega) subject to the
  /// same barrier rows, braking-distance bound, reachable box and limits as step() (the same
  /// SafetyEnvelope), so an operator's command cannot take the robot into z_safe. `in.goal` is
  /// not used. Never throws; bad input (or a non-finite nominal) gives the zero command.
  FilterOutput filter(const ControlInput& input, const Twist2& nominal);

  /// Replaces the parameters (validated first: throws and keeps the old ones if invalid).
  void set_params(const ControllerParams& params);
  const ControllerParams& params() const { return params_; }

  /// Forgets mode, arrival latch and warm start (new mission, after a stop).
  void reset();

  SteeringMode mode() const { return mode_; }

  /// The QP of the last step that solved one (ControlOutput::qp_status is then not
  /// InvalidInput), exactly as built and handed to the solver. For the qp-bench generator
  /// (tests/controller/qpb_generate.cpp) and diagnostics; stale after a step without a QP.
  const QpProblem& last_problem() const { return problem_; }

 private:
  ControllerParams params_;
  /// Cold starts begin with the two soft CLF rows (rows 0 .. kFirstBarrierRow-1) active: nearly
  /// every optimum has them active (see QpSolverOptions::cold_start_rows).
  QpSolver solver_{QpSolverOptions{.cold_start_rows = kFirstBarrierRow}};
  QpProblem problem_;
  SafetyEnvelope envelope_{};  ///< the last step's or filter's (kept here: 5 kB, off the stack)
  QpSolver filter_solver_{};   ///< the teleop filter's 2-variable QP (its own warm start)
  QpProblem filter_problem_;
  SteeringMode mode_{SteeringMode::GoToTarget};
  int tangent_side_{1};
  /// The obstacle the avoid mode steers around, in the frame of ControlInput::pose, so that
  /// leaving the mode is decided by where it is, not by whether this scan still shows it
  /// (a turn in place moves it to the edge of the field of view and back).
  bool have_avoided_{false};
  Pose2 avoided_{};             ///< its position (yaw unused)
  double avoided_radius_{0.0};  ///< [m]
  bool arrived_{false};
  bool have_goal_{false};
  Pose2 goal_{};
  CommandHistory history_;
  /// Equilibrium monitor: where the robot was, and how near the goal, when it last made
  /// progress, and for how long [s] it has made none since.
  bool have_anchor_{false};
  Pose2 anchor_{};
  double anchor_r_{0.0};
  double at_rest_time_{0.0};
  double best_r_{0.0};            ///< [m] nearest the goal since the last progress
  double no_progress_time_{0.0};  ///< [s] since the goal got stuck_min_progress nearer
  int deadlock_side_{1};          ///< tangent side of the next deadlock escape (alternates)
};

}  // namespace safenav::controller
