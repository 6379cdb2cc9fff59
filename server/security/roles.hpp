#pragma once
// Who may do what: roles, the operations the API exposes, and the one table that joins them.
// Every command the server applies is checked against this table (see access.hpp), so the
// policy can be read, reviewed and tested in one place.

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace safenav::security {

/// A role a principal can hold; a principal may hold several.
enum class Role : std::uint8_t {
  viewer,     ///< watches: state stream, parameters, map, health
  operator_,  ///< drives: goals, missions, cancel, pause, resume, initial pose, control lease
  tuner,      ///< changes behaviour: parameters, maps
};

/// Every operation a client can request (WebSocket "op" or HTTP endpoint).
enum class Operation : std::uint8_t {
  auth,                 ///< present a token
  watch,                ///< subscribe, get_params, GET state/health/map
  goal,                 ///< drive to a pose
  mission,              ///< drive through a list of poses
  cancel,               ///< drop the current goal/mission (stops the robot)
  pause,                ///< hold position (stops the robot)
  resume,               ///< continue a paused goal/mission
  set_initial_pose,     ///< relocalise
  estop,                ///< engage the emergency stop
  release,              ///< release the emergency stop
  set_params,           ///< change controller/planner parameters
  load_map,             ///< switch map
  lease_acquire,        ///< take the control lease
  lease_release,        ///< give the control lease up
  lease_handover,       ///< offer the control lease to another session
  lease_accept,         ///< accept an offered control lease
  lease_decline,        ///< decline an offered control lease
  record,               ///< start or stop the MCAP recording of the run
  set_pose_estimate,    ///< localization: a pose estimate (can start motion: resumes a goal)
  global_localization,  ///< localization: spread the particles over the whole map
  teleop,               ///< drive by hand through the safety filter (a velocity command)
};

/// What the control lease must look like for an operation to go ahead.
enum class LeaseRule : std::uint8_t {
  none,               ///< the lease does not matter
  holder,             ///< the caller must hold the lease
  not_held_by_other,  ///< the lease must be free or held by the caller
};

/// One row of the access table.
struct AccessRule {
  Operation op;
  std::string_view name;    ///< the API spelling ("goal", "set_params", ...)
  bool anyone;              ///< allowed to every connected session, even unauthenticated
  std::vector<Role> roles;  ///< otherwise: holding any one of these roles suffices
  LeaseRule lease;          ///< additional lease requirement
  bool stops_or_holds;      ///< makes the robot stop/hold (never starts motion)
};

/// An authenticated identity: name from the token file and the roles granted there.
struct Principal {
  std::string name;
  std::vector<Role> roles;
};

/// The whole table, one row per Operation, in enum order.
std::span<const AccessRule> access_table();

/// The row for `op`.
const AccessRule& rule_for(Operation op);

/// True if `principal` holds `role`.
bool has_role(const Principal& principal, Role role);

/// True if the roles of `principal` allow `op` (the lease rule is checked separately).
bool permits(const Principal& principal, Operation op);

/// The operation named by an API op string ("subscribe" and "get_params" are "watch"),
/// or nullopt if unknown.
std::optional<Operation> operation_from_name(std::string_view name);

/// The API spelling of `op`.
std::string_view operation_name(Operation op);

/// "viewer", "operator", "tuner".
std::string_view role_name(Role role);

/// The role named `name`, or nullopt.
std::optional<Role> role_from_name(std::string_view name);

}  // namespace safenav::security
