#pragma once
// Every live-tunable parameter of the server: the controller's (declared once in
// controller/controller_params.hpp) plus the route planner's. The table the API exposes is
// generated from the two `visit` lists; no parameter name is spelled twice.

#include <span>

#include "controller/controller_params.hpp"
#include "server/params/param_table.hpp"

namespace safenav::server {

/// Route planner settings that are not controller settings. The planner's clearance is the
/// controller's robot_radius + z_safe + this margin.
struct PlannerParams {
  double route_margin{0.05};  ///< [m] extra clearance routes keep beyond robot_radius + z_safe
  int milestones{3000};       ///< [-] PRM roadmap size cap (the size is set by the density)
  double milestone_density{
      4.0};                      ///< [1/m^2] milestones per m^2 of free space keeping the clearance
  double build_time_limit{5.0};  ///< [s] roadmap construction budget
  double plan_timeout{2.0};      ///< [s] one route query budget
  /// [m] Route smoothing: routes kept away from walls up to this clearance where there is room
  /// (maps::PlannerConfig::preferred_clearance). 0 = off, the default: on (1.22 m) it reached
  /// more arrival-benchmark goals but turned depot_long seeds 2 and 18 into stalls
  /// (docs/benchmarks.md "Arrival"). Not in the live parameter table yet.
  double preferred_clearance{0.0};
};

/// One field of PlannerParams (same shape as controller::ParamField).
struct PlannerParamField {
  const char* name;
  double PlannerParams::*real;
  int PlannerParams::*integer;
  double min;
  double max;
  const char* unit;
  const char* doc;
};

std::span<const PlannerParamField> planner_param_fields();

/// [s] Command-to-wheel delay of the RMP 200 path assumed when none is measured: the driver's
/// 50 Hz resend, USB and the FTDI latency timer, the base's 10 ms servo frame and the drives
/// (docs/hardware.md § Simulator, whose worst-case default is the same 50 ms).
inline constexpr double kRmp200ActuationDelay = 0.05;

/// The controller's defaults with the base's actuation delay.
inline controller::ControllerParams server_controller_defaults() {
  controller::ControllerParams p;
  p.actuation_delay = kRmp200ActuationDelay;
  return p;
}

/// The full parameter set the control loop runs with (an immutable snapshot once published).
struct ServerParams {
  controller::ControllerParams controller{server_controller_defaults()};
  PlannerParams planner;
};

/// The table of every field of ServerParams, with cross-field rules from
/// controller::validation_errors.
ParamTable<ServerParams> make_param_table();

/// Whether changing from `before` to `after` needs a new roadmap (clearance or size changed).
bool roadmap_affected(const ServerParams& before, const ServerParams& after);

}  // namespace safenav::server
