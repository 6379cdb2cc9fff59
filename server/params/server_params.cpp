#include "server/params/server_params.hpp"

#include <array>
#include <cmath>

namespace safenav::server {

std::span<const PlannerParamField> planner_param_fields() {
  static const std::array<PlannerParamField, 5> kFields{{
      {"route_margin", &PlannerParams::route_margin, nullptr, 0.0, 1.0, "m",
       "extra clearance routes keep beyond robot_radius + z_safe (roadmap rebuilt on change)"},
      {"milestones", nullptr, &PlannerParams::milestones, 100, 50000, "",
       "largest PRM roadmap (roadmap rebuilt on change)"},
      {"milestone_density", &PlannerParams::milestone_density, nullptr, 0.1, 1000.0, "1/m^2",
       "PRM milestones per m^2 of the free space that keeps the route clearance, up to "
       "milestones (roadmap rebuilt on change)"},
      {"build_time_limit", &PlannerParams::build_time_limit, nullptr, 0.1, 60.0, "s",
       "time budget of one roadmap construction"},
      {"plan_timeout", &PlannerParams::plan_timeout, nullptr, 0.01, 30.0, "s",
       "time budget of one route query"},
  }};
  return kFields;
}

ParamTable<ServerParams> make_param_table() {
  ParamTable<ServerParams> table;
  const ServerParams defaults;
  controller::visit([&](const controller::ParamField& f) {
    ParamSpec spec{
        f.name, f.unit, f.min, f.max, f.get(defaults.controller), f.doc, f.integer != nullptr};
    table.add(
        spec, [f](const ServerParams& p) { return f.get(p.controller); },
        [f](ServerParams& p, double v) { f.set(p.controller, v); });
  });
  for (const PlannerParamField& f : planner_param_fields()) {
    auto get = [f](const ServerParams& p) {
      return f.real != nullptr ? p.planner.*(f.real) : p.planner.*(f.integer);
    };
    ParamSpec spec{f.name, f.unit, f.min, f.max, get(defaults), f.doc, f.integer != nullptr};
    table.add(spec, get, [f](ServerParams& p, double v) {
      if (f.real != nullptr) {
        p.planner.*(f.real) = v;
      } else {
        p.planner.*(f.integer) = static_cast<int>(std::lround(v));
      }
    });
  }
  table.add_cross_check([](const ServerParams& p) {
    const auto errors = controller::validation_errors(p.controller);
    std::string joined;
    for (const auto& e : errors) joined += (joined.empty() ? "" : "; ") + e;
    return joined;
  });
  return table;
}

bool roadmap_affected(const ServerParams& a, const ServerParams& b) {
  return a.controller.z_safe != b.controller.z_safe ||
         a.controller.robot_radius != b.controller.robot_radius ||
         a.planner.route_margin != b.planner.route_margin ||
         a.planner.milestones != b.planner.milestones ||
         a.planner.milestone_density != b.planner.milestone_density;
}

}  // namespace safenav::server
