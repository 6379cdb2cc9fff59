#pragma once
// The Monte-Carlo's baseline (docs/controller.md §9): the Park-Kuipers graceful law (eq. 10,
// what Nav2's graceful controller implements) with a collision check as Nav2 runs it: the
// command's arc is simulated over the stopping time and the speed scaled down until the swept
// disc keeps z_safe from every scan point. No barrier, no prediction over the delay.

#include "controller/controller.hpp"

namespace safenav::controller::sim {

class Baseline {
 public:
  explicit Baseline(const ControllerParams& params) : p_(params) {}
  /// Same interface as Controller::step (statuses Ok, GoalReached, Infeasible when no scaled
  /// speed passes the check and the robot stops).
  ControlOutput step(const ControlInput& in);

 private:
  ControllerParams p_;
  bool arrived_{false};
};

}  // namespace safenav::controller::sim
