#pragma once
// The CLF-CBF-QP controller: one call per control period, data in, data out, plus a status
// (style.md habit 1). Pure computation: no I/O, no heap allocation in step().

#include <cstdint>

#include "controller/controller_params.hpp"
#include "controller/obstacles.hpp"
#include "controller/qp_problem.hpp"
#include "controller/qp_solver.hpp"

namespace safenav::controller {

/// Outcome of one step. Anything but Ok/GoalReached means the command is the brake command.
enum class ControlStatus : std::uint8_t {
  Ok,            ///< command from the QP (or the final in-place turn)
  GoalReached,   ///< final goal within both tolerances; braking to a stop
  InvalidInput,  ///< a non-finite or out-of-range input; braking
  Infeasible,    ///< no admissible command keeps every barrier (e.g. an obstacle appeared
                 ///< inside the braking distance); braking, the best the base can do
  SolverFailed,  ///< the QP solver gave up; braking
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
  ObstacleSet obstacles;  ///< in base_link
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
  double min_clearance{0.0};          ///< [m] min over obstacles of h + z_safe; +inf if none
  double speed_bound{0.0};            ///< [m/s] braking-distance bound on the speed command
  double lambda1{0.0}, lambda2{0.0};  ///< CLF slacks
  double alpha1{0.0}, alpha2{0.0};    ///< chosen CLF decay rates (negative)
  int active_rows{0};  ///< barrier rows active at the optimum (incl. the braking bound)
  int qp_iterations{0};
  double solve_time_us{0.0};  ///< [us] wall time of the whole step
};

/// The CLF-CBF-QP controller (docs/controller.md). Not thread safe: one per control loop.
class Controller {
 public:
  /// Throws std::invalid_argument with every validation message if `params` is invalid.
  explicit Controller(ControllerParams params);

  /// One control period. Never throws; bad input gives InvalidInput and the brake command.
  ControlOutput step(const ControlInput& input);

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
};

}  // namespace safenav::controller
