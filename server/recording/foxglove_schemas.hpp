#pragma once
// The topics safenav publishes to Foxglove / Lichtblick (live and in MCAP recordings) and the
// JSON Schema ("jsonschema" encoding) of each. The foxglove.* schemas carry the field names,
// types and enums of the Foxglove SDK's published schemas (schemas/jsonschema of
// foxglove/foxglove-sdk), written out here by a small builder; the safenav.* ones describe
// safenav's own numbers so the Plot and Raw Messages panels can read them.

#include <cstdint>
#include <span>
#include <string>

namespace safenav::recording {

enum class Topic : std::uint8_t {
  Map,         ///< /map           foxglove.Grid            (latched: on subscribe and on change)
  Scan,        ///< /scan          foxglove.LaserScan       (frame "laser")
  Tf,          ///< /tf            foxglove.FrameTransforms (map -> odom -> base_link -> laser)
  RobotPose,   ///< /robot_pose    foxglove.PoseInFrame     (base_link in map)
  Goal,        ///< /goal          foxglove.PoseInFrame     (only while a goal is set)
  Scene,       ///< /scene         foxglove.SceneUpdate     (route, obstacles, barriers, rings)
  Controller,  ///< /controller    safenav.Controller       (v, omega, V1, V2, clearance, QP, mode)
  Events,      ///< /events        foxglove.Log
  Commands,    ///< /commands      safenav.Command          (recordings only)
  Params,      ///< /params        safenav.Params           (recordings only)
  Clearance,   ///< /clearance     foxglove.Grid            (the map's clearance field, latched)
};
inline constexpr std::size_t kTopicCount = 11;

struct TopicSpec {
  Topic topic;
  const char* name;         ///< "/scan"
  const char* schema_name;  ///< "foxglove.LaserScan"
  bool live;                ///< advertised on the Foxglove WebSocket endpoint
};

/// Every topic, in Topic order.
std::span<const TopicSpec> topics();
inline const TopicSpec& spec_of(Topic t) { return topics()[static_cast<std::size_t>(t)]; }

/// The JSON Schema text of a topic (built once, then shared).
const std::string& schema_of(Topic topic);

}  // namespace safenav::recording
