#include "server/security/roles.hpp"

#include <algorithm>
#include <array>
#include <stdexcept>

namespace safenav::security {

namespace {

using enum Operation;
constexpr Role kViewer = Role::viewer;
constexpr Role kOperator = Role::operator_;
constexpr Role kTuner = Role::tuner;

// The access policy. Reasoning per row:
//  - watching needs any role: a viewer, operator or tuner can all see the robot;
//  - anything that can start motion needs the operator role AND the lease, so exactly one
//    person drives at a time;
//  - stopping is cheap to grant: any operator may cancel/pause, anyone connected may engage
//    the emergency stop (a stranger can at worst stop the robot, never move it);
//  - releasing the emergency stop is motion-enabling, so it needs the lease holder;
//  - parameter and map changes alter how a moving robot behaves, so a tuner may make them only
//    while nobody else holds the lease.
const std::vector<AccessRule>& table() {
  static const std::vector<AccessRule> rows = {
      {auth, "auth", true, {}, LeaseRule::none, false},
      {watch, "watch", false, {kViewer, kOperator, kTuner}, LeaseRule::none, false},
      {goal, "goal", false, {kOperator}, LeaseRule::holder, false},
      {mission, "mission", false, {kOperator}, LeaseRule::holder, false},
      {cancel, "cancel", false, {kOperator}, LeaseRule::none, true},
      {pause, "pause", false, {kOperator}, LeaseRule::none, true},
      {resume, "resume", false, {kOperator}, LeaseRule::holder, false},
      {set_initial_pose, "set_initial_pose", false, {kOperator}, LeaseRule::holder, false},
      {estop, "estop", true, {}, LeaseRule::none, true},
      {release, "release", false, {kOperator}, LeaseRule::holder, false},
      {set_params, "set_params", false, {kTuner}, LeaseRule::not_held_by_other, false},
      {load_map, "load_map", false, {kTuner}, LeaseRule::not_held_by_other, false},
      {lease_acquire, "lease_acquire", false, {kOperator}, LeaseRule::none, false},
      {lease_release, "lease_release", false, {kOperator}, LeaseRule::holder, false},
      {lease_handover, "lease_handover", false, {kOperator}, LeaseRule::holder, false},
      {lease_accept, "lease_accept", false, {kOperator}, LeaseRule::none, false},
      {lease_decline, "lease_decline", false, {kOperator, kViewer, kTuner}, LeaseRule::none, false},
      // Recording writes files on the robot's disk but never moves it: an operator, no lease.
      {record, "record", false, {kOperator}, LeaseRule::none, false},
      // A trusted estimate resumes a goal paused for localization: motion-affecting, like
      // set_initial_pose.
      {set_pose_estimate, "set_pose_estimate", false, {kOperator}, LeaseRule::holder, false},
      {global_localization, "global_localization", false, {kOperator}, LeaseRule::holder, false},
      {teleop, "teleop", false, {kOperator}, LeaseRule::holder, false},
  };
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (static_cast<std::size_t>(rows[i].op) != i) {
      throw std::logic_error("access table row order does not match enum Operation");
    }
  }
  return rows;
}

}  // namespace

std::span<const AccessRule> access_table() { return table(); }

const AccessRule& rule_for(Operation op) { return table().at(static_cast<std::size_t>(op)); }

bool has_role(const Principal& principal, Role role) {
  return std::find(principal.roles.begin(), principal.roles.end(), role) != principal.roles.end();
}

bool permits(const Principal& principal, Operation op) {
  const AccessRule& rule = rule_for(op);
  if (rule.anyone) return true;
  return std::any_of(rule.roles.begin(), rule.roles.end(),
                     [&](Role r) { return has_role(principal, r); });
}

std::optional<Operation> operation_from_name(std::string_view name) {
  // Read-only API ops all fall under "watch".
  if (name == "subscribe" || name == "get_params") return Operation::watch;
  if (name == "record_start" || name == "record_stop") return Operation::record;
  for (const AccessRule& rule : table()) {
    if (rule.name == name) return rule.op;
  }
  return std::nullopt;
}

std::string_view operation_name(Operation op) { return rule_for(op).name; }

std::string_view role_name(Role role) {
  switch (role) {
    case Role::viewer:
      return "viewer";
    case Role::operator_:
      return "operator";
    case Role::tuner:
      return "tuner";
  }
  return "unknown";
}

std::optional<Role> role_from_name(std::string_view name) {
  for (Role r : {Role::viewer, Role::operator_, Role::tuner}) {
    if (role_name(r) == name) return r;
  }
  return std::nullopt;
}

}  // namespace safenav::security
