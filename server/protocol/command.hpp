#pragma once
// Parsing and validation of client commands (API v1): a pure function from the text of one
// WebSocket message (or an HTTP body mapped to it) to either a typed command or the error
// returned to that client. It never throws and never touches server state (fuzz target
// `api_command`).

#include <cmath>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "controller/pose.hpp"
#include "server/protocol/protocol.hpp"

namespace safenav::server {

enum class Op {
  Goal,
  Mission,
  Cancel,
  Pause,
  Resume,
  Estop,
  Release,
  SetParams,
  GetParams,
  LoadMap,
  SetZones,  ///< keepout / speed zones (Nav2 filter masks): a zones file or masks inline
  SetInitialPose,
  Subscribe,
  Auth,             ///< present a token (server/security/)
  Heartbeat,        ///< "I am still here": renews the control lease of its holder
  LeaseAcquire,     ///< take the control lease
  LeaseRelease,     ///< give it up (the robot stops: nobody is in control)
  LeaseHandover,    ///< offer it to session `target`
  LeaseAccept,      ///< accept an offer
  LeaseDecline,     ///< decline an offer (or, by the holder, a request; by the requester: withdraw)
  LeaseRequest,     ///< ask the holder for control (the holder answers with a handover)
  RecordStart,      ///< start an MCAP recording (`path` = the optional "dir")
  RecordStop,       ///< stop it
  SetPoseEstimate,  ///< localization: "2D pose estimate" (pose + optional std devs)
  GlobalLocalization,  ///< localization: uniform spread over the map's free space
  Teleop,              ///< drive by hand: {v, omega} through the safety filter, valid 0.5 s
};

/// True for the ops the network front end handles with the access controller itself (they
/// never reach the control loop).
bool is_session_op(Op op);

std::string_view to_string(Op op);

/// One filter mask of set_zones, as sent: Nav2 filter info and the mask's map_server YAML and
/// image (decoded from base64; checked as a mask on the planner thread).
struct ZoneFilterCommand {
  int type{0};  ///< 0 keepout, 1 speed limit in %, 2 speed limit in m/s
  double base{0.0};
  double multiplier{1.0};
  std::string yaml;
  std::vector<std::uint8_t> image;
};

/// A syntactically valid command. Only the fields of its op are meaningful.
struct Command {
  Op op{Op::Cancel};
  nlohmann::json id;         ///< null if the client sent none; echoed in the reply
  Pose2 pose;                ///< goal, set_initial_pose [m, rad], yaw wrapped to (-pi, pi]
  std::vector<Pose2> goals;  ///< mission, 1..kMaxMissionGoals
  std::string reason;        ///< estop, at most kMaxReasonLength characters
  nlohmann::json values;     ///< set_params: an object (checked against the table later)
  std::string path;          ///< load_map; set_zones (a zones file), else `zone_filters`;
                             ///< record_start: "dir" ("" = the recording folder)
  std::vector<ZoneFilterCommand> zone_filters;  ///< set_zones without a path (empty: clear)
  std::string token;                            ///< auth (never logged)
  std::string target;                           ///< lease_handover: the receiving session id
  double rate_hz{protocol::kDefaultRateHz};     ///< subscribe, kMinRateHz..kMaxRateHz
  double sigma_xy{NAN};   ///< set_pose_estimate [m] per axis, NaN = the filter's default
  double sigma_yaw{NAN};  ///< set_pose_estimate [rad], NaN = the filter's default
  Twist2 twist;  ///< teleop [m/s, rad/s], |v| <= kMaxTeleopSpeed, |omega| <= kMaxTeleopYawRate
};

/// Why a message was refused; `id` and `op` are echoed when they could be read.
struct CommandError {
  protocol::ErrorCode code{protocol::ErrorCode::MalformedJson};
  std::string message;
  nlohmann::json id;
  std::string op;
};

using ParseResult = std::variant<Command, CommandError>;

/// Parses one client message. Sizes beyond kMaxClientMessageBytes are refused unread.
ParseResult parse_command(std::string_view text);
/// Parses JSON text, refusing a key repeated within one object (RFC 8259 leaves its meaning
/// open: {"op":"cancel","op":"estop"} ran the estop, a proxy or log reader may see cancel).
/// Returns a discarded value on error, with the reason in *why.
nlohmann::json parse_json_strict(std::string_view text, std::string* why);

/// Parses an already decoded JSON value (used by the HTTP API after mapping its routes).
ParseResult parse_command_json(const nlohmann::json& message);

/// Reads a pose object {"x","y","yaw"}; on failure returns false and a message naming the field.
bool parse_pose(const nlohmann::json& value, std::string_view field, Pose2* pose,
                std::string* error);

}  // namespace safenav::server
