#pragma once
// The wire vocabulary of safenav API v1 (docs/api.md): protocol version, op names, message
// types, error codes and limits. Every other server file spells these through this header.

#include <cstddef>
#include <string_view>

namespace safenav::server::protocol {

inline constexpr int kVersion = 1;
inline constexpr std::string_view kServerName = "safenav 0.1.0";
inline constexpr const char* kWsSubprotocol = "safenav.v1";
inline constexpr const char* kWsPath = "/ws";
inline constexpr const char* kApiPrefix = "/api/v1";

/// Largest client message accepted [bytes]; larger ones are refused with too_large.
inline constexpr std::size_t kMaxClientMessageBytes = 64 * 1024;
/// Largest mission (goal count).
inline constexpr std::size_t kMaxMissionGoals = 64;
/// Longest estop reason / map path kept [characters].
inline constexpr std::size_t kMaxReasonLength = 160;
inline constexpr std::size_t kMaxPathLength = 512;
/// set_zones: most masks in one message (Nav2 has one filter per costmap plugin).
inline constexpr std::size_t kMaxZoneFilters = 16;
/// Longest auth token / session id accepted [characters].
inline constexpr std::size_t kMaxTokenLength = 256;
inline constexpr std::size_t kMaxSessionIdLength = 64;
/// Telemetry rate a client may subscribe to [Hz].
inline constexpr double kMinRateHz = 1.0;
inline constexpr double kMaxRateHz = 50.0;
inline constexpr double kDefaultRateHz = 20.0;
/// Largest |coordinate| accepted in a pose [m]: far beyond any map, small enough to be sane.
inline constexpr double kMaxCoordinate = 1.0e5;
/// [rad] Largest |yaw| accepted in a pose (then wrapped to (-pi, pi]).
inline constexpr double kMaxYaw = 100.0;
/// [m] / [rad] Largest standard deviations a set_pose_estimate may give.
inline constexpr double kMaxPoseSigmaXy = 10.0;
inline constexpr double kMaxPoseSigmaYaw = 3.14159265358979323846;
/// Largest |v| [m/s] and |omega| [rad/s] a teleop command may ask for: beyond any base, so a
/// larger number is a client bug (the safety filter clamps to the configured limits anyway).
inline constexpr double kMaxTeleopSpeed = 2.0;
inline constexpr double kMaxTeleopYawRate = 4.0;

namespace op {
inline constexpr std::string_view kGoal = "goal";
inline constexpr std::string_view kMission = "mission";
inline constexpr std::string_view kCancel = "cancel";
inline constexpr std::string_view kPause = "pause";
inline constexpr std::string_view kResume = "resume";
inline constexpr std::string_view kEstop = "estop";
inline constexpr std::string_view kRelease = "release";
inline constexpr std::string_view kSetParams = "set_params";
inline constexpr std::string_view kGetParams = "get_params";
inline constexpr std::string_view kLoadMap = "load_map";
inline constexpr std::string_view kSetZones = "set_zones";
inline constexpr std::string_view kSetInitialPose = "set_initial_pose";
inline constexpr std::string_view kSetPoseEstimate = "set_pose_estimate";
inline constexpr std::string_view kGlobalLocalization = "global_localization";
inline constexpr std::string_view kSubscribe = "subscribe";
inline constexpr std::string_view kAuth = "auth";
inline constexpr std::string_view kHeartbeat = "heartbeat";
inline constexpr std::string_view kLeaseAcquire = "lease_acquire";
inline constexpr std::string_view kLeaseRelease = "lease_release";
inline constexpr std::string_view kLeaseHandover = "lease_handover";
inline constexpr std::string_view kLeaseAccept = "lease_accept";
inline constexpr std::string_view kLeaseDecline = "lease_decline";
inline constexpr std::string_view kLeaseRequest = "lease_request";
inline constexpr std::string_view kRecordStart = "record_start";
inline constexpr std::string_view kRecordStop = "record_stop";
inline constexpr std::string_view kTeleop = "teleop";
}  // namespace op

namespace type {
inline constexpr std::string_view kHello = "hello";
inline constexpr std::string_view kAck = "ack";
inline constexpr std::string_view kError = "error";
inline constexpr std::string_view kState = "state";
inline constexpr std::string_view kParams = "params";
inline constexpr std::string_view kMap = "map";
inline constexpr std::string_view kZones = "zones";
inline constexpr std::string_view kEvent = "event";
}  // namespace type

/// Error codes of API v1.
enum class ErrorCode {
  MalformedJson,
  UnknownOp,
  InvalidField,
  InvalidParam,
  NotAllowed,
  Busy,
  Unavailable,
  RateLimited,
  TooLarge,
};

constexpr std::string_view to_string(ErrorCode code) {
  switch (code) {
    case ErrorCode::MalformedJson:
      return "malformed_json";
    case ErrorCode::UnknownOp:
      return "unknown_op";
    case ErrorCode::InvalidField:
      return "invalid_field";
    case ErrorCode::InvalidParam:
      return "invalid_param";
    case ErrorCode::NotAllowed:
      return "not_allowed";
    case ErrorCode::Busy:
      return "busy";
    case ErrorCode::Unavailable:
      return "unavailable";
    case ErrorCode::RateLimited:
      return "rate_limited";
    case ErrorCode::TooLarge:
      return "too_large";
  }
  return "unknown";
}

}  // namespace safenav::server::protocol
