// parse_command against the API v1 document (docs/api.md): every op, every bad-input class.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>
#include <numbers>

#include "server/protocol/command.hpp"

namespace safenav::server {
namespace {

using protocol::ErrorCode;
using ::testing::HasSubstr;

Command ok(std::string_view text) {
  ParseResult r = parse_command(text);
  if (auto* e = std::get_if<CommandError>(&r)) {
    ADD_FAILURE() << text << " refused: " << e->message;
    return {};
  }
  return std::get<Command>(r);
}

CommandError bad(std::string_view text) {
  ParseResult r = parse_command(text);
  if (std::holds_alternative<Command>(r)) {
    ADD_FAILURE() << text << " was accepted";
    return {};
  }
  return std::get<CommandError>(r);
}

TEST(Command, GoalWithIdAndPose) {
  const Command c = ok(R"({"op":"goal","id":1,"pose":{"x":1,"y":2,"yaw":0.5}})");
  EXPECT_EQ(c.op, Op::Goal);
  EXPECT_EQ(c.id, 1);
  EXPECT_DOUBLE_EQ(c.pose.x, 1.0);
  EXPECT_DOUBLE_EQ(c.pose.y, 2.0);
  EXPECT_DOUBLE_EQ(c.pose.yaw, 0.5);
}

TEST(Command, StringIdIsEchoedAndYawIsWrapped) {
  const Command c = ok(R"({"op":"goal","id":"abc","pose":{"x":0,"y":0,"yaw":7}})");
  EXPECT_EQ(c.id, "abc");
  EXPECT_NEAR(c.pose.yaw, 7.0 - 2.0 * std::numbers::pi, 1e-12);
}

// Issue #16 (defect 12): {"op":"cancel","op":"estop"} ran the estop (the last key won).
TEST(Command, DuplicateKeysAreRefusedAtAnyDepth) {
  EXPECT_EQ(bad(R"({"op":"cancel","op":"estop"})").code, ErrorCode::MalformedJson);
  EXPECT_THAT(bad(R"({"op":"cancel","op":"estop"})").message, HasSubstr("\"op\" appears twice"));
  EXPECT_EQ(bad(R"({"op":"goal","pose":{"x":1,"y":0,"yaw":0,"x":5}})").code,
            ErrorCode::MalformedJson);
  // The same key in different objects is fine.
  ok(R"({"op":"mission","goals":[{"x":1,"y":0,"yaw":0},{"x":2,"y":0,"yaw":0}]})");
  std::string why;
  EXPECT_TRUE(parse_json_strict(R"({"a":{"a":1},"b":[{"a":1},{"a":2}]})", &why).is_object());
}

// Issue #16 (defect 12): yaw = 1e308 was wrapped into some angle; subnormals and -0 are no
// physical values either.
TEST(Command, NonPhysicalPoseValuesAreRefused) {
  EXPECT_THAT(bad(R"({"op":"goal","pose":{"x":0,"y":0,"yaw":1e308}})").message, HasSubstr("yaw"));
  EXPECT_THAT(bad(R"({"op":"goal","pose":{"x":0,"y":0,"yaw":101}})").message, HasSubstr("yaw"));
  EXPECT_THAT(bad(R"({"op":"goal","pose":{"x":1e-320,"y":0,"yaw":0}})").message,
              HasSubstr("not physical"));
  EXPECT_THAT(bad(R"({"op":"goal","pose":{"x":-0.0,"y":0,"yaw":0}})").message,
              HasSubstr("not physical"));
  ok(R"({"op":"goal","pose":{"x":0,"y":0,"yaw":-99}})");
}

TEST(Command, EveryOpOfTheProtocolParses) {
  EXPECT_EQ(
      ok(R"({"op":"mission","goals":[{"x":1,"y":2,"yaw":0},{"x":3,"y":4,"yaw":1}]})").goals.size(),
      2u);
  EXPECT_EQ(ok(R"({"op":"cancel"})").op, Op::Cancel);
  EXPECT_EQ(ok(R"({"op":"pause"})").op, Op::Pause);
  EXPECT_EQ(ok(R"({"op":"resume"})").op, Op::Resume);
  EXPECT_EQ(ok(R"({"op":"estop","reason":"person"})").reason, "person");
  EXPECT_EQ(ok(R"({"op":"estop"})").reason, "operator");
  EXPECT_EQ(ok(R"({"op":"release"})").op, Op::Release);
  EXPECT_EQ(ok(R"({"op":"set_params","values":{"z_safe":0.4,"k1":1.2}})").values["k1"], 1.2);
  EXPECT_EQ(ok(R"({"op":"get_params"})").op, Op::GetParams);
  EXPECT_EQ(ok(R"({"op":"load_map","path":"maps/default/map.yaml"})").path,
            "maps/default/map.yaml");
  EXPECT_EQ(ok(R"({"op":"set_initial_pose","pose":{"x":1,"y":1,"yaw":0}})").op, Op::SetInitialPose);
  EXPECT_DOUBLE_EQ(ok(R"({"op":"subscribe","rate_hz":5})").rate_hz, 5.0);
  EXPECT_EQ(ok(R"({"op":"lease_request"})").op, Op::LeaseRequest);
  EXPECT_TRUE(is_session_op(Op::LeaseRequest));
  EXPECT_EQ(to_string(Op::LeaseRequest), "lease_request");
}

TEST(Command, RecordStartTakesAnOptionalDirAndRecordStopNothing) {
  const Command start = ok(R"({"op":"record_start"})");
  EXPECT_EQ(start.op, Op::RecordStart);
  EXPECT_EQ(start.path, "");
  EXPECT_EQ(ok(R"({"op":"record_start","dir":"runs/today"})").path, "runs/today");
  EXPECT_EQ(ok(R"({"op":"record_stop"})").op, Op::RecordStop);
  EXPECT_FALSE(is_session_op(Op::RecordStart));
  EXPECT_EQ(to_string(Op::RecordStop), "record_stop");
  EXPECT_THAT(bad(R"({"op":"record_start","dir":3})").message, HasSubstr("dir must be a string"));
  EXPECT_THAT(bad(R"({"op":"record_start","file":"x"})").message,
              HasSubstr("unknown field 'file'"));
  EXPECT_THAT(bad(R"({"op":"record_stop","dir":"x"})").message, HasSubstr("unknown field 'dir'"));
  EXPECT_THAT(bad(R"({"op":"record_start","dir":")" + std::string(600, 'a') + R"("})").message,
              HasSubstr("too long"));
}

TEST(Command, TeleopTakesVAndOmegaWithinSaneBounds) {
  const Command c = ok(R"({"op":"teleop","v":0.4,"omega":-0.3})");
  EXPECT_EQ(c.op, Op::Teleop);
  EXPECT_DOUBLE_EQ(c.twist.v, 0.4);
  EXPECT_DOUBLE_EQ(c.twist.omega, -0.3);
  EXPECT_FALSE(is_session_op(Op::Teleop));
  EXPECT_THAT(bad(R"({"op":"teleop","v":0.4})").message, HasSubstr("omega is missing"));
  EXPECT_THAT(bad(R"({"op":"teleop","v":"fast","omega":0})").message,
              HasSubstr("v must be a number"));
  EXPECT_THAT(bad(R"({"op":"teleop","v":2.5,"omega":0})").message, HasSubstr("v = 2.5 m/s"));
  EXPECT_THAT(bad(R"({"op":"teleop","v":0,"omega":-9})").message, HasSubstr("omega = -9"));
  EXPECT_THAT(bad(R"({"op":"teleop","v":0,"w":0})").message, HasSubstr("unknown field 'w'"));
  (void)bad(R"({"op":"teleop","v":1e999,"omega":0})");  // infinite: refused either way
}

TEST(Command, LeaseRequestTakesNoFields) {
  const CommandError e = bad(R"({"op":"lease_request","to":"s1"})");
  EXPECT_EQ(e.code, ErrorCode::InvalidField);
  EXPECT_THAT(e.message, HasSubstr("unknown field 'to'"));
}

TEST(Command, MalformedJson) {
  EXPECT_EQ(bad("{\"op\":").code, ErrorCode::MalformedJson);
  EXPECT_EQ(bad("").code, ErrorCode::MalformedJson);
  EXPECT_EQ(bad("[1,2]").code, ErrorCode::MalformedJson);
  EXPECT_EQ(bad("\"goal\"").code, ErrorCode::MalformedJson);
  EXPECT_EQ(bad("{\"op\":\"cancel\"} trailing").code, ErrorCode::MalformedJson);
}

TEST(Command, MissingOrUnknownOp) {
  EXPECT_THAT(bad(R"({"id":3})").message, HasSubstr("op is missing"));
  EXPECT_EQ(bad(R"({"op":7})").code, ErrorCode::InvalidField);
  const CommandError e = bad(R"({"op":"fly","id":9})");
  EXPECT_EQ(e.code, ErrorCode::UnknownOp);
  EXPECT_THAT(e.message, HasSubstr("fly"));
  EXPECT_EQ(e.id, 9);
}

TEST(Command, WrongTypesNameTheField) {
  CommandError e = bad(R"({"op":"goal","id":2,"pose":{"x":"1","y":2,"yaw":0}})");
  EXPECT_EQ(e.code, ErrorCode::InvalidField);
  EXPECT_THAT(e.message, HasSubstr("pose.x"));
  EXPECT_EQ(e.id, 2);
  EXPECT_EQ(e.op, "goal");
  EXPECT_THAT(bad(R"({"op":"goal","pose":[1,2,3]})").message, HasSubstr("pose"));
  EXPECT_THAT(bad(R"({"op":"goal","pose":{"x":1,"y":2}})").message,
              HasSubstr("pose.yaw is missing"));
  EXPECT_THAT(bad(R"({"op":"goal"})").message, HasSubstr("pose is missing"));
  EXPECT_THAT(bad(R"({"op":"estop","reason":5})").message, HasSubstr("reason"));
  EXPECT_THAT(bad(R"({"op":"set_params","values":[1]})").message, HasSubstr("values"));
  EXPECT_THAT(bad(R"({"op":"load_map","path":3})").message, HasSubstr("path"));
  EXPECT_THAT(bad(R"({"op":"subscribe","rate_hz":"fast"})").message, HasSubstr("rate_hz"));
  EXPECT_THAT(bad(R"({"op":"goal","id":{"a":1},"pose":{"x":1,"y":2,"yaw":0}})").message,
              HasSubstr("id"));
}

TEST(Command, NonFiniteNumbersAreRefused) {
  // JSON text cannot carry NaN or infinity: NaN is no literal and nlohmann-json refuses an
  // overflowing literal. Both are refused as malformed.
  EXPECT_EQ(bad(R"({"op":"goal","pose":{"x":1e400,"y":2,"yaw":0}})").code,
            ErrorCode::MalformedJson);
  EXPECT_EQ(bad(R"({"op":"goal","pose":{"x":NaN,"y":0,"yaw":0}})").code, ErrorCode::MalformedJson);
  // A decoded value (the HTTP routes build one) can: it is refused naming the field.
  for (double v :
       {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    nlohmann::json m = {{"op", "goal"}, {"pose", {{"x", 0.0}, {"y", 0.0}, {"yaw", v}}}};
    ParseResult r = parse_command_json(m);
    ASSERT_TRUE(std::holds_alternative<CommandError>(r));
    EXPECT_EQ(std::get<CommandError>(r).code, ErrorCode::InvalidField);
    EXPECT_THAT(std::get<CommandError>(r).message, HasSubstr("pose.yaw must be finite"));
  }
  nlohmann::json m = {{"op", "subscribe"}, {"rate_hz", std::numeric_limits<double>::quiet_NaN()}};
  EXPECT_TRUE(std::holds_alternative<CommandError>(parse_command_json(m)));
}

TEST(Command, OutOfRangeValues) {
  EXPECT_THAT(bad(R"({"op":"goal","pose":{"x":2e5,"y":0,"yaw":0}})").message, HasSubstr("pose.x"));
  EXPECT_THAT(bad(R"({"op":"subscribe","rate_hz":0})").message,
              HasSubstr("rate_hz = 0 Hz is invalid"));
  EXPECT_THAT(bad(R"({"op":"subscribe","rate_hz":51})").message, HasSubstr("[1, 50]"));
  EXPECT_THAT(bad(R"({"op":"mission","goals":[]})").message, HasSubstr("non-empty"));
  std::string many = R"({"op":"mission","goals":[)";
  for (std::size_t i = 0; i <= protocol::kMaxMissionGoals; ++i) {
    many += (i ? "," : "") + std::string(R"({"x":0,"y":0,"yaw":0})");
  }
  many += "]}";
  EXPECT_THAT(bad(many).message,
              HasSubstr("at most " + std::to_string(protocol::kMaxMissionGoals)));
  const std::string reason(protocol::kMaxReasonLength + 1, 'r');
  EXPECT_THAT(bad(R"({"op":"estop","reason":")" + reason + "\"}").message, HasSubstr("reason"));
  EXPECT_THAT(
      bad(R"({"op":"mission","goals":[{"x":0,"y":0,"yaw":0},{"x":"a","y":0,"yaw":0}]})").message,
      HasSubstr("goals[1].x"));
}

TEST(Command, UnknownFieldsAreRefusedNotIgnored) {
  EXPECT_THAT(bad(R"({"op":"goal","pos":{"x":1,"y":2,"yaw":0}})").message, HasSubstr("pos"));
  EXPECT_THAT(bad(R"({"op":"goal","pose":{"x":1,"y":2,"yaw":0,"z":1}})").message, HasSubstr("z"));
  EXPECT_THAT(bad(R"({"op":"cancel","now":true})").message, HasSubstr("now"));
}

TEST(Command, OversizedMessageIsRefusedUnread) {
  std::string huge =
      R"({"op":"estop","reason":")" + std::string(protocol::kMaxClientMessageBytes, 'x') + "\"}";
  const CommandError e = bad(huge);
  EXPECT_EQ(e.code, ErrorCode::TooLarge);
  EXPECT_THAT(e.message, HasSubstr(std::to_string(protocol::kMaxClientMessageBytes)));
}

}  // namespace
}  // namespace safenav::server

namespace safenav::server {
namespace {

// set_zones (docs/api.md): a zones file or masks inline (base64 image), nothing half parsed.
TEST(Command, SetZonesTakesAPathOrMasks) {
  EXPECT_EQ(ok(R"({"op":"set_zones","path":"default/zones/depot_zones.yaml"})").path,
            "default/zones/depot_zones.yaml");
  // "UDUK" is base64 of "P5\n" (3 bytes), "UDU=" of "P5" (2 bytes, one pad).
  const Command c = ok(
      R"({"op":"set_zones","filters":[{"type":2,"multiplier":0.01,"yaml":"image: m.png\n","image":"UDUK"},
                                       {"type":0,"yaml":"x","image":"UDU="}]})");
  ASSERT_EQ(c.zone_filters.size(), 2u);
  EXPECT_EQ(c.zone_filters[0].type, 2);
  EXPECT_DOUBLE_EQ(c.zone_filters[0].base, 0.0);
  EXPECT_DOUBLE_EQ(c.zone_filters[0].multiplier, 0.01);
  EXPECT_EQ(c.zone_filters[0].image, (std::vector<std::uint8_t>{'P', '5', '\n'}));
  EXPECT_EQ(c.zone_filters[1].image, (std::vector<std::uint8_t>{'P', '5'}));
  EXPECT_DOUBLE_EQ(c.zone_filters[1].multiplier, 1.0);
  EXPECT_TRUE(ok(R"({"op":"set_zones","filters":[]})").zone_filters.empty());

  EXPECT_THAT(bad(R"({"op":"set_zones"})").message, HasSubstr("either path"));
  EXPECT_THAT(bad(R"({"op":"set_zones","path":"a.yaml","filters":[]})").message,
              HasSubstr("either path"));
  EXPECT_THAT(bad(R"({"op":"set_zones","filters":[{"type":3,"yaml":"x","image":"UDU="}]})").message,
              HasSubstr("type must be 0"));
  EXPECT_THAT(
      bad(R"({"op":"set_zones","filters":[{"type":0.5,"yaml":"x","image":"UDU="}]})").message,
      HasSubstr("type must be 0"));
  EXPECT_THAT(bad(R"({"op":"set_zones","filters":[{"type":0,"yaml":"x","image":"UDU"}]})").message,
              HasSubstr("base64"));
  EXPECT_THAT(bad(R"({"op":"set_zones","filters":[{"type":0,"yaml":"x","image":"U=DU"}]})").message,
              HasSubstr("base64"));
  EXPECT_THAT(bad(R"({"op":"set_zones","filters":[{"type":0,"yaml":"x","image":"UD!U"}]})").message,
              HasSubstr("base64"));
  EXPECT_THAT(bad(R"({"op":"set_zones","filters":[{"type":0,"image":"UDU="}]})").message,
              HasSubstr("yaml"));
  EXPECT_THAT(bad(R"({"op":"set_zones","filters":[{"type":0,"yaml":"x","image":"UDU=","mult":1}]})")
                  .message,
              HasSubstr("unknown field 'mult'"));
  EXPECT_THAT(
      bad(R"({"op":"set_zones","filters":[{"type":1,"base":"a","yaml":"x","image":"UDU="}]})")
          .message,
      HasSubstr("base"));
  std::string many = R"({"op":"set_zones","filters":[)";
  for (int i = 0; i < 17; ++i)
    many += std::string(i ? "," : "") + R"({"type":0,"yaml":"x","image":"UDU="})";
  EXPECT_THAT(bad(many + "]}").message, HasSubstr("at most 16"));
}

TEST(Command, SetPoseEstimateWithAndWithoutSpread) {
  const Command a = ok(R"({"op":"set_pose_estimate","pose":{"x":1,"y":2,"yaw":0.5}})");
  EXPECT_EQ(a.op, Op::SetPoseEstimate);
  EXPECT_DOUBLE_EQ(a.pose.x, 1.0);
  EXPECT_TRUE(std::isnan(a.sigma_xy));  // the filter's default
  EXPECT_TRUE(std::isnan(a.sigma_yaw));
  const Command b = ok(
      R"({"op":"set_pose_estimate","pose":{"x":1,"y":2,"yaw":0},"sigma_xy":0.2,"sigma_yaw":0.1})");
  EXPECT_DOUBLE_EQ(b.sigma_xy, 0.2);
  EXPECT_DOUBLE_EQ(b.sigma_yaw, 0.1);
  EXPECT_EQ(ok(R"({"op":"global_localization"})").op, Op::GlobalLocalization);
}

TEST(Command, SetPoseEstimateRefusesBadSpreadsAndFields) {
  EXPECT_THAT(
      bad(R"({"op":"set_pose_estimate","pose":{"x":1,"y":2,"yaw":0},"sigma_xy":-0.1})").message,
      ::testing::HasSubstr("sigma_xy = -0.1 m is invalid: must be in [0, 10]"));
  EXPECT_THAT(
      bad(R"({"op":"set_pose_estimate","pose":{"x":1,"y":2,"yaw":0},"sigma_yaw":4})").message,
      ::testing::HasSubstr("sigma_yaw = 4 rad is invalid"));
  EXPECT_THAT(
      bad(R"({"op":"set_pose_estimate","pose":{"x":1,"y":2,"yaw":0},"sigma_xy":"wide"})").message,
      ::testing::HasSubstr("sigma_xy must be a number"));
  EXPECT_THAT(bad(R"({"op":"set_pose_estimate","sigma_xy":0.1})").message,
              ::testing::HasSubstr("pose is missing"));
  EXPECT_THAT(bad(R"({"op":"set_pose_estimate","pose":{"x":1,"y":2,"yaw":0},"sigma":1})").message,
              ::testing::HasSubstr("unknown field 'sigma'"));
  EXPECT_THAT(bad(R"({"op":"global_localization","pose":{"x":1,"y":2,"yaw":0}})").message,
              ::testing::HasSubstr("unknown field 'pose'"));
}

}  // namespace
}  // namespace safenav::server
