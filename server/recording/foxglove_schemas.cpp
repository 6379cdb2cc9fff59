#include "server/recording/foxglove_schemas.hpp"

#include <array>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <utility>

namespace safenav::recording {
namespace {

using nlohmann::json;

constexpr std::array<TopicSpec, kTopicCount> kTopics{{
    {Topic::Map, "/map", "foxglove.Grid", true},
    {Topic::Scan, "/scan", "foxglove.LaserScan", true},
    {Topic::Tf, "/tf", "foxglove.FrameTransforms", true},
    {Topic::RobotPose, "/robot_pose", "foxglove.PoseInFrame", true},
    {Topic::Goal, "/goal", "foxglove.PoseInFrame", true},
    {Topic::Scene, "/scene", "foxglove.SceneUpdate", true},
    {Topic::Controller, "/controller", "safenav.Controller", true},
    {Topic::Events, "/events", "foxglove.Log", true},
    {Topic::Commands, "/commands", "safenav.Command", false},
    {Topic::Params, "/params", "safenav.Params", false},
    {Topic::Clearance, "/clearance", "foxglove.Grid", true},
}};

// A tiny JSON Schema builder: every listed property is required, as in the SDK's schemas.
json number() { return {{"type", "number"}}; }
json integer(int min = 0) { return {{"type", "integer"}, {"minimum", min}}; }
json string() { return {{"type", "string"}}; }
json boolean() { return {{"type", "boolean"}}; }
json array(json items) { return {{"type", "array"}, {"items", std::move(items)}}; }
json object(const char* title, std::initializer_list<std::pair<const char*, json>> props) {
  json p = json::object();
  json required = json::array();
  for (const auto& [name, schema] : props) {
    p[name] = schema;
    required.push_back(name);
  }
  json o = {{"type", "object"}, {"properties", p}, {"required", required}};
  if (title != nullptr) o["title"] = title;
  return o;
}
json one_of(const char* title, std::initializer_list<std::pair<const char*, int>> values) {
  json alts = json::array();
  for (const auto& [name, v] : values) alts.push_back({{"title", name}, {"const", v}});
  return {{"title", title}, {"oneOf", alts}};
}
json time_type() {
  json t = object("time", {{"sec", integer()}, {"nsec", integer()}});
  t["properties"]["nsec"]["maximum"] = 999999999;
  return t;
}
json duration_type() {
  json t = object("duration", {{"sec", {{"type", "integer"}}}, {"nsec", integer()}});
  t["properties"]["nsec"]["maximum"] = 999999999;
  return t;
}
json vector2() { return object("foxglove.Vector2", {{"x", number()}, {"y", number()}}); }
json vector3() {
  return object("foxglove.Vector3", {{"x", number()}, {"y", number()}, {"z", number()}});
}
json point3() {
  return object("foxglove.Point3", {{"x", number()}, {"y", number()}, {"z", number()}});
}
json quaternion() {
  return object("foxglove.Quaternion",
                {{"x", number()}, {"y", number()}, {"z", number()}, {"w", number()}});
}
json pose() {
  return object("foxglove.Pose", {{"position", vector3()}, {"orientation", quaternion()}});
}
json color() {
  return object("foxglove.Color",
                {{"r", number()}, {"g", number()}, {"b", number()}, {"a", number()}});
}
json bytes() { return {{"type", "string"}, {"contentEncoding", "base64"}}; }

json laser_scan() {
  return object("foxglove.LaserScan", {{"timestamp", time_type()},
                                       {"frame_id", string()},
                                       {"pose", pose()},
                                       {"start_angle", number()},
                                       {"end_angle", number()},
                                       {"ranges", array(number())},
                                       {"intensities", array(number())}});
}

json grid() {
  json numeric = one_of("foxglove.NumericType", {{"UNKNOWN", 0},
                                                 {"UINT8", 1},
                                                 {"INT8", 2},
                                                 {"UINT16", 3},
                                                 {"INT16", 4},
                                                 {"UINT32", 5},
                                                 {"INT32", 6},
                                                 {"FLOAT32", 7},
                                                 {"FLOAT64", 8}});
  return object(
      "foxglove.Grid",
      {{"timestamp", time_type()},
       {"frame_id", string()},
       {"pose", pose()},
       {"column_count", integer()},
       {"cell_size", vector2()},
       {"row_stride", integer()},
       {"cell_stride", integer()},
       {"fields", array(object("foxglove.PackedElementField",
                               {{"name", string()}, {"offset", integer()}, {"type", numeric}}))},
       {"data", bytes()}});
}

json frame_transforms() {
  return object(
      "foxglove.FrameTransforms",
      {{"transforms", array(object("foxglove.FrameTransform", {{"timestamp", time_type()},
                                                               {"parent_frame_id", string()},
                                                               {"child_frame_id", string()},
                                                               {"translation", vector3()},
                                                               {"rotation", quaternion()}}))}});
}

json pose_in_frame() {
  return object("foxglove.PoseInFrame",
                {{"timestamp", time_type()}, {"frame_id", string()}, {"pose", pose()}});
}

json scene_update() {
  json line_type =
      one_of("foxglove.LineType", {{"LINE_STRIP", 0}, {"LINE_LOOP", 1}, {"LINE_LIST", 2}});
  json deletion_type = one_of("foxglove.SceneEntityDeletionType", {{"MATCHING_ID", 0}, {"ALL", 1}});
  json entity = object(
      "foxglove.SceneEntity",
      {{"timestamp", time_type()},
       {"frame_id", string()},
       {"id", string()},
       {"lifetime", duration_type()},
       {"frame_locked", boolean()},
       {"metadata",
        array(object("foxglove.KeyValuePair", {{"key", string()}, {"value", string()}}))},
       {"arrows", array(object("foxglove.ArrowPrimitive", {{"pose", pose()},
                                                           {"shaft_length", number()},
                                                           {"shaft_diameter", number()},
                                                           {"head_length", number()},
                                                           {"head_diameter", number()},
                                                           {"color", color()}}))},
       {"cubes", array(object("foxglove.CubePrimitive",
                              {{"pose", pose()}, {"size", vector3()}, {"color", color()}}))},
       {"spheres", array(object("foxglove.SpherePrimitive",
                                {{"pose", pose()}, {"size", vector3()}, {"color", color()}}))},
       {"cylinders", array(object("foxglove.CylinderPrimitive", {{"pose", pose()},
                                                                 {"size", vector3()},
                                                                 {"bottom_scale", number()},
                                                                 {"top_scale", number()},
                                                                 {"color", color()}}))},
       {"lines", array(object("foxglove.LinePrimitive", {{"type", line_type},
                                                         {"pose", pose()},
                                                         {"thickness", number()},
                                                         {"scale_invariant", boolean()},
                                                         {"points", array(point3())},
                                                         {"color", color()},
                                                         {"colors", array(color())},
                                                         {"indices", array(integer())}}))},
       {"triangles",
        array(object("foxglove.TriangleListPrimitive", {{"pose", pose()},
                                                        {"points", array(point3())},
                                                        {"color", color()},
                                                        {"colors", array(color())},
                                                        {"indices", array(integer())}}))},
       {"texts", array(object("foxglove.TextPrimitive", {{"pose", pose()},
                                                         {"billboard", boolean()},
                                                         {"font_size", number()},
                                                         {"scale_invariant", boolean()},
                                                         {"color", color()},
                                                         {"text", string()}}))},
       {"models", array(object("foxglove.ModelPrimitive", {{"pose", pose()},
                                                           {"scale", vector3()},
                                                           {"color", color()},
                                                           {"override_color", boolean()},
                                                           {"url", string()},
                                                           {"media_type", string()},
                                                           {"data", bytes()}}))}});
  return object(
      "foxglove.SceneUpdate",
      {{"deletions",
        array(object("foxglove.SceneEntityDeletion",
                     {{"timestamp", time_type()}, {"type", deletion_type}, {"id", string()}}))},
       {"entities", array(entity)}});
}

json log() {
  return object("foxglove.Log", {{"timestamp", time_type()},
                                 {"level", one_of("foxglove.LogLevel", {{"UNKNOWN", 0},
                                                                        {"DEBUG", 1},
                                                                        {"INFO", 2},
                                                                        {"WARNING", 3},
                                                                        {"ERROR", 4},
                                                                        {"FATAL", 5}})},
                                 {"message", string()},
                                 {"name", string()},
                                 {"file", string()},
                                 {"line", integer()}});
}

json nullable_number() { return {{"type", {"number", "null"}}}; }

json controller() {
  return object("safenav.Controller", {{"timestamp", time_type()},
                                       {"seq", integer()},
                                       {"v", number()},
                                       {"omega", number()},
                                       {"cmd_v", number()},
                                       {"cmd_omega", number()},
                                       {"V1", nullable_number()},
                                       {"V2", nullable_number()},
                                       {"clearance", nullable_number()},
                                       {"z_safe", number()},
                                       {"qp_solve_us", number()},
                                       {"qp_status", string()},
                                       {"control_status", string()},
                                       {"mode", {{"type", "string"}, {"enum", {"z1", "z2"}}}},
                                       {"nav", string()},
                                       {"estop", boolean()},
                                       {"cycle_ms", number()},
                                       {"overruns", integer()}});
}

json command() {
  json any = json::object();  // the command exactly as accepted (docs/api.md)
  return object("safenav.Command", {{"timestamp", time_type()},
                                    {"session", string()},
                                    {"role", string()},
                                    {"op", string()},
                                    {"ok", boolean()},
                                    {"message", string()},
                                    {"command", any}});
}

json params() {
  return object("safenav.Params",
                {{"timestamp", time_type()},
                 {"values", {{"type", "object"}, {"additionalProperties", number()}}}});
}

json build(Topic t) {
  switch (t) {
    case Topic::Map:
    case Topic::Clearance:
      return grid();
    case Topic::Scan:
      return laser_scan();
    case Topic::Tf:
      return frame_transforms();
    case Topic::RobotPose:
    case Topic::Goal:
      return pose_in_frame();
    case Topic::Scene:
      return scene_update();
    case Topic::Controller:
      return controller();
    case Topic::Events:
      return log();
    case Topic::Commands:
      return command();
    case Topic::Params:
      return params();
  }
  return json::object();
}

}  // namespace

std::span<const TopicSpec> topics() { return kTopics; }

const std::string& schema_of(Topic topic) {
  // Built on first use; function-local statics are initialised thread-safely.
  static const std::array<std::string, kTopicCount> kSchemas = [] {
    std::array<std::string, kTopicCount> out;
    for (const auto& t : kTopics) out[static_cast<std::size_t>(t.topic)] = build(t.topic).dump();
    return out;
  }();
  return kSchemas[static_cast<std::size_t>(topic)];
}

}  // namespace safenav::recording
