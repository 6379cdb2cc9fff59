#include "server/protocol/command.hpp"

#include <cmath>
#include <initializer_list>
#include <set>
#include <string>
#include <vector>

#include "server/params/format_number.hpp"

namespace safenav::server {
namespace {

using nlohmann::json;
using protocol::ErrorCode;

struct OpName {
  std::string_view name;
  Op op;
};

constexpr OpName kOps[] = {
    {protocol::op::kGoal, Op::Goal},
    {protocol::op::kMission, Op::Mission},
    {protocol::op::kCancel, Op::Cancel},
    {protocol::op::kPause, Op::Pause},
    {protocol::op::kResume, Op::Resume},
    {protocol::op::kEstop, Op::Estop},
    {protocol::op::kRelease, Op::Release},
    {protocol::op::kSetParams, Op::SetParams},
    {protocol::op::kGetParams, Op::GetParams},
    {protocol::op::kLoadMap, Op::LoadMap},
    {protocol::op::kSetZones, Op::SetZones},
    {protocol::op::kSetInitialPose, Op::SetInitialPose},
    {protocol::op::kSubscribe, Op::Subscribe},
    {protocol::op::kAuth, Op::Auth},
    {protocol::op::kHeartbeat, Op::Heartbeat},
    {protocol::op::kLeaseAcquire, Op::LeaseAcquire},
    {protocol::op::kLeaseRelease, Op::LeaseRelease},
    {protocol::op::kLeaseHandover, Op::LeaseHandover},
    {protocol::op::kLeaseAccept, Op::LeaseAccept},
    {protocol::op::kLeaseDecline, Op::LeaseDecline},
    {protocol::op::kLeaseRequest, Op::LeaseRequest},
    {protocol::op::kRecordStart, Op::RecordStart},
    {protocol::op::kRecordStop, Op::RecordStop},
    {protocol::op::kSetPoseEstimate, Op::SetPoseEstimate},
    {protocol::op::kGlobalLocalization, Op::GlobalLocalization},
    {protocol::op::kTeleop, Op::Teleop},
};

CommandError error(ErrorCode code, std::string message, const json& id = nullptr,
                   std::string op = {}) {
  return CommandError{code, std::move(message), id, std::move(op)};
}

/// Standard base64 (RFC 4648, padding required); false on any other character or length.
bool decode_base64(std::string_view text, std::vector<std::uint8_t>* out) {
  auto value = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  };
  if (text.size() % 4 != 0) return false;
  out->clear();
  out->reserve(text.size() / 4 * 3);
  for (std::size_t i = 0; i < text.size(); i += 4) {
    int v[4];
    int pad = 0;
    for (int k = 0; k < 4; ++k) {
      const char c = text[i + static_cast<std::size_t>(k)];
      if (c == '=' && i + 4 == text.size() && k >= 2) {
        v[k] = 0;
        ++pad;
      } else if (pad > 0 || (v[k] = value(c)) < 0) {
        return false;
      }
    }
    const std::uint32_t n =
        (static_cast<std::uint32_t>(v[0]) << 18) | (static_cast<std::uint32_t>(v[1]) << 12) |
        (static_cast<std::uint32_t>(v[2]) << 6) | static_cast<std::uint32_t>(v[3]);
    out->push_back(static_cast<std::uint8_t>(n >> 16));
    if (pad < 2) out->push_back(static_cast<std::uint8_t>(n >> 8));
    if (pad < 1) out->push_back(static_cast<std::uint8_t>(n));
  }
  return true;
}

std::string shorten(std::string s) {
  constexpr std::size_t kMax = 48;
  if (s.size() > kMax) s = s.substr(0, kMax) + "...";
  return s;
}

// Refuses keys the op does not define: a typo ("pos") must not silently become a default.
bool only_keys(const json& object, std::initializer_list<std::string_view> allowed,
               std::string* bad) {
  for (const auto& item : object.items()) {
    bool known = false;
    for (auto key : allowed) known = known || item.key() == key;
    if (!known) {
      *bad = item.key();
      return false;
    }
  }
  return true;
}

bool read_number(const json& object, std::string_view field, std::string_view prefix, double* out,
                 std::string* message) {
  const auto it = object.find(std::string(field));
  const std::string name = std::string(prefix) + std::string(field);
  if (it == object.end()) {
    *message = name + " is missing";
    return false;
  }
  if (!it->is_number()) {
    *message = name + " must be a number, got " + shorten(it->dump());
    return false;
  }
  const double v = it->get<double>();
  if (!std::isfinite(v)) {
    *message = name + " must be finite";
    return false;
  }
  *out = v;
  return true;
}

}  // namespace

std::string_view to_string(Op op) {
  for (const auto& entry : kOps) {
    if (entry.op == op) return entry.name;
  }
  return "unknown";
}

bool is_session_op(Op op) {
  switch (op) {
    case Op::Auth:
    case Op::Heartbeat:
    case Op::LeaseAcquire:
    case Op::LeaseRelease:
    case Op::LeaseHandover:
    case Op::LeaseAccept:
    case Op::LeaseDecline:
    case Op::LeaseRequest:
      return true;
    default:
      return false;
  }
}

bool parse_pose(const json& value, std::string_view field, Pose2* pose, std::string* message) {
  const std::string prefix = std::string(field) + ".";
  if (!value.is_object()) {
    *message = std::string(field) + " must be an object {\"x\",\"y\",\"yaw\"}";
    return false;
  }
  std::string bad;
  if (!only_keys(value, {"x", "y", "yaw"}, &bad)) {
    *message = prefix + shorten(bad) + " is not a pose field (x, y, yaw)";
    return false;
  }
  Pose2 p;
  if (!read_number(value, "x", prefix, &p.x, message) ||
      !read_number(value, "y", prefix, &p.y, message) ||
      !read_number(value, "yaw", prefix, &p.yaw, message)) {
    return false;
  }
  for (auto [name, v] : {std::pair{"x", p.x}, std::pair{"y", p.y}}) {
    if (std::abs(v) > protocol::kMaxCoordinate) {
      *message = prefix + name + " = " + format_number(v) + " m is invalid: must be within +-" +
                 std::to_string(static_cast<int>(protocol::kMaxCoordinate)) + " m";
      return false;
    }
  }
  // yaw = 1e308 was accepted and wrapped to whatever fmod gave: a heading is within a few
  // turns, anything beyond is a client bug, not an angle.
  if (std::abs(p.yaw) > protocol::kMaxYaw) {
    *message = prefix + "yaw = " + format_number(p.yaw) + " rad is invalid: must be within +-" +
               std::to_string(static_cast<int>(protocol::kMaxYaw)) + " rad";
    return false;
  }
  for (auto [name, v] : {std::pair{"x", p.x}, std::pair{"y", p.y}, std::pair{"yaw", p.yaw}}) {
    if (std::fpclassify(v) == FP_SUBNORMAL || (v == 0.0 && std::signbit(v))) {
      *message = prefix + name + " = " + format_number(v) +
                 " is invalid: subnormal numbers and -0 are not physical values";
      return false;
    }
  }
  p.yaw = wrap_angle(p.yaw);
  *pose = p;
  return true;
}

ParseResult parse_command(std::string_view text) {
  if (text.size() > protocol::kMaxClientMessageBytes) {
    return error(ErrorCode::TooLarge, "message of " + std::to_string(text.size()) +
                                          " bytes is too large: limit is " +
                                          std::to_string(protocol::kMaxClientMessageBytes));
  }
  std::string why;
  json message = parse_json_strict(text, &why);
  if (message.is_discarded()) return error(ErrorCode::MalformedJson, why);
  return parse_command_json(message);
}

json parse_json_strict(std::string_view text, std::string* why) {
  // The keys of each open object (bounded by the message size, itself bounded).
  std::vector<std::set<std::string>> keys;
  std::string duplicate;
  const json::parser_callback_t check = [&](int /*depth*/, json::parse_event_t event,
                                            json& parsed) {
    switch (event) {
      case json::parse_event_t::object_start:
        keys.emplace_back();
        break;
      case json::parse_event_t::object_end:
        if (!keys.empty()) keys.pop_back();
        break;
      case json::parse_event_t::key:
        if (!keys.empty() && duplicate.empty()) {
          const auto& name = parsed.get_ref<const std::string&>();
          if (!keys.back().insert(name).second) duplicate = name;
        }
        break;
      default:
        break;
    }
    return true;
  };
  json value = json::parse(text, check, /*allow_exceptions=*/false);
  if (value.is_discarded()) {
    *why = "message is not valid JSON";
  } else if (!duplicate.empty()) {
    *why = "key \"" + shorten(duplicate) + "\" appears twice in one object: send it once";
    value = json(json::value_t::discarded);
  }
  return value;
}

ParseResult parse_command_json(const json& message) {
  if (!message.is_object()) {
    return error(ErrorCode::MalformedJson, "message must be a JSON object with an \"op\"");
  }
  json id = nullptr;
  if (const auto it = message.find("id"); it != message.end()) {
    if (!it->is_number() && !it->is_string()) {
      return error(ErrorCode::InvalidField, "id must be a number or a string");
    }
    if (it->is_string() && it->get_ref<const std::string&>().size() > 64) {
      return error(ErrorCode::InvalidField, "id must be at most 64 characters");
    }
    if (it->is_number_float() && !std::isfinite(it->get<double>())) {
      return error(ErrorCode::InvalidField, "id must be finite");
    }
    id = *it;
  }
  const auto op_it = message.find("op");
  if (op_it == message.end()) return error(ErrorCode::InvalidField, "op is missing", id);
  if (!op_it->is_string()) return error(ErrorCode::InvalidField, "op must be a string", id);
  const std::string& op_name = op_it->get_ref<const std::string&>();
  const OpName* found = nullptr;
  for (const auto& entry : kOps) {
    if (entry.name == op_name) found = &entry;
  }
  if (found == nullptr) {
    return error(ErrorCode::UnknownOp, "unknown op '" + shorten(op_name) + "'", id,
                 shorten(op_name));
  }

  Command cmd;
  cmd.op = found->op;
  cmd.id = id;
  const std::string op(found->name);
  auto invalid = [&](std::string why) { return error(ErrorCode::InvalidField, why, id, op); };
  std::string bad;
  auto check_keys = [&](std::initializer_list<std::string_view> extra) {
    for (const auto& item : message.items()) {
      if (item.key() == "op" || item.key() == "id") continue;
      bool known = false;
      for (auto key : extra) known = known || item.key() == key;
      if (!known) {
        bad = item.key();
        return false;
      }
    }
    return true;
  };
  std::string why;

  switch (cmd.op) {
    case Op::Goal:
    case Op::SetInitialPose: {
      if (!check_keys({"pose"})) return invalid("unknown field '" + shorten(bad) + "'");
      const auto it = message.find("pose");
      if (it == message.end()) return invalid("pose is missing");
      if (!parse_pose(*it, "pose", &cmd.pose, &why)) return invalid(why);
      break;
    }
    case Op::SetPoseEstimate: {
      if (!check_keys({"pose", "sigma_xy", "sigma_yaw"})) {
        return invalid("unknown field '" + shorten(bad) + "'");
      }
      const auto it = message.find("pose");
      if (it == message.end()) return invalid("pose is missing");
      if (!parse_pose(*it, "pose", &cmd.pose, &why)) return invalid(why);
      const struct {
        const char* name;
        double* out;
        double max;
        const char* unit;
      } sigmas[] = {{"sigma_xy", &cmd.sigma_xy, protocol::kMaxPoseSigmaXy, "m"},
                    {"sigma_yaw", &cmd.sigma_yaw, protocol::kMaxPoseSigmaYaw, "rad"}};
      for (const auto& s : sigmas) {
        if (!message.contains(s.name)) continue;
        if (!read_number(message, s.name, "", s.out, &why)) return invalid(why);
        if (*s.out < 0.0 || *s.out > s.max) {
          return invalid(std::string(s.name) + " = " + format_number(*s.out) + " " + s.unit +
                         " is invalid: must be in [0, " + format_number(s.max) + "]");
        }
      }
      break;
    }
    case Op::Mission: {
      if (!check_keys({"goals"})) return invalid("unknown field '" + shorten(bad) + "'");
      const auto it = message.find("goals");
      if (it == message.end()) return invalid("goals is missing");
      if (!it->is_array() || it->empty())
        return invalid("goals must be a non-empty array of poses");
      if (it->size() > protocol::kMaxMissionGoals) {
        return invalid("goals has " + std::to_string(it->size()) + " entries: at most " +
                       std::to_string(protocol::kMaxMissionGoals) + " allowed");
      }
      for (std::size_t i = 0; i < it->size(); ++i) {
        Pose2 p;
        if (!parse_pose((*it)[i], "goals[" + std::to_string(i) + "]", &p, &why)) {
          return invalid(why);
        }
        cmd.goals.push_back(p);
      }
      break;
    }
    case Op::Estop: {
      if (!check_keys({"reason"})) return invalid("unknown field '" + shorten(bad) + "'");
      if (const auto it = message.find("reason"); it != message.end()) {
        if (!it->is_string()) return invalid("reason must be a string");
        cmd.reason = it->get<std::string>();
        if (cmd.reason.size() > protocol::kMaxReasonLength) {
          return invalid("reason is " + std::to_string(cmd.reason.size()) +
                         " characters: at most " + std::to_string(protocol::kMaxReasonLength));
        }
      }
      if (cmd.reason.empty()) cmd.reason = "operator";
      break;
    }
    case Op::SetParams: {
      if (!check_keys({"values"})) return invalid("unknown field '" + shorten(bad) + "'");
      const auto it = message.find("values");
      if (it == message.end()) return invalid("values is missing");
      if (!it->is_object() || it->empty()) {
        return invalid("values must be a non-empty object {name: number}");
      }
      cmd.values = *it;
      break;
    }
    case Op::LoadMap: {
      if (!check_keys({"path"})) return invalid("unknown field '" + shorten(bad) + "'");
      const auto it = message.find("path");
      if (it == message.end()) return invalid("path is missing");
      if (!it->is_string() || it->get_ref<const std::string&>().empty()) {
        return invalid("path must be a non-empty string");
      }
      cmd.path = it->get<std::string>();
      if (cmd.path.size() > protocol::kMaxPathLength) return invalid("path is too long");
      if (cmd.path.find('\0') != std::string::npos) return invalid("path contains a NUL");
      break;
    }
    case Op::SetZones: {
      if (!check_keys({"path", "filters"})) return invalid("unknown field '" + shorten(bad) + "'");
      const auto path = message.find("path");
      const auto filters = message.find("filters");
      if ((path == message.end()) == (filters == message.end())) {
        return invalid("give either path (a zones file) or filters (a list of masks)");
      }
      if (path != message.end()) {
        if (!path->is_string() || path->get_ref<const std::string&>().empty()) {
          return invalid("path must be a non-empty string");
        }
        cmd.path = path->get<std::string>();
        if (cmd.path.size() > protocol::kMaxPathLength) return invalid("path is too long");
        if (cmd.path.find('\0') != std::string::npos) return invalid("path contains a NUL");
        break;
      }
      if (!filters->is_array() || filters->size() > protocol::kMaxZoneFilters) {
        return invalid("filters must be a list of at most " +
                       std::to_string(protocol::kMaxZoneFilters) + " masks");
      }
      for (std::size_t i = 0; i < filters->size(); ++i) {
        const json& f = (*filters)[i];
        const std::string which = "filters[" + std::to_string(i) + "]";
        if (!f.is_object()) return invalid(which + " must be an object");
        if (!only_keys(f, {"type", "base", "multiplier", "yaml", "image"}, &bad)) {
          return invalid(which + ": unknown field '" + shorten(bad) + "'");
        }
        ZoneFilterCommand z;
        const auto type = f.find("type");
        if (type == f.end() || !type->is_number_integer() || type->get<int>() < 0 ||
            type->get<int>() > 2) {
          return invalid(which + ".type must be 0 (keepout), 1 (speed %) or 2 (speed m/s)");
        }
        z.type = type->get<int>();
        // base and multiplier default to 0 and 1 (Nav2's speed filter defaults).
        if (f.contains("base") && !read_number(f, "base", which + ".", &z.base, &why))
          return invalid(why);
        if (f.contains("multiplier") &&
            !read_number(f, "multiplier", which + ".", &z.multiplier, &why))
          return invalid(why);
        const auto yaml = f.find("yaml");
        const auto image = f.find("image");
        if (yaml == f.end() || !yaml->is_string() || yaml->get_ref<const std::string&>().empty()) {
          return invalid(which + ".yaml (the mask's map_server YAML text) is missing");
        }
        z.yaml = yaml->get<std::string>();
        if (image == f.end() || !image->is_string() ||
            !decode_base64(image->get_ref<const std::string&>(), &z.image) || z.image.empty()) {
          return invalid(which + ".image must be the mask image file in base64");
        }
        cmd.zone_filters.push_back(std::move(z));
      }
      break;
    }
    case Op::Subscribe: {
      if (!check_keys({"rate_hz"})) return invalid("unknown field '" + shorten(bad) + "'");
      if (!read_number(message, "rate_hz", "", &cmd.rate_hz, &why)) return invalid(why);
      if (cmd.rate_hz < protocol::kMinRateHz || cmd.rate_hz > protocol::kMaxRateHz) {
        return invalid("rate_hz = " + format_number(cmd.rate_hz) + " Hz is invalid: must be in [" +
                       std::to_string(static_cast<int>(protocol::kMinRateHz)) + ", " +
                       std::to_string(static_cast<int>(protocol::kMaxRateHz)) + "]");
      }
      break;
    }
    case Op::Auth: {
      if (!check_keys({"token"})) return invalid("unknown field '" + shorten(bad) + "'");
      const auto it = message.find("token");
      if (it == message.end()) return invalid("token is missing");
      if (!it->is_string() || it->get_ref<const std::string&>().empty()) {
        return invalid("token must be a non-empty string");
      }
      cmd.token = it->get<std::string>();
      if (cmd.token.size() > protocol::kMaxTokenLength) return invalid("token is too long");
      break;
    }
    case Op::LeaseHandover: {
      if (!check_keys({"to"})) return invalid("unknown field '" + shorten(bad) + "'");
      const auto it = message.find("to");
      if (it == message.end()) return invalid("to is missing (the receiving session id)");
      if (!it->is_string() || it->get_ref<const std::string&>().empty()) {
        return invalid("to must be a non-empty session id string");
      }
      cmd.target = it->get<std::string>();
      if (cmd.target.size() > protocol::kMaxSessionIdLength) return invalid("to is too long");
      break;
    }
    case Op::Teleop: {
      if (!check_keys({"v", "omega"})) {
        return invalid("unknown field '" + shorten(bad) +
                       "' (teleop takes v [m/s], omega [rad/s])");
      }
      if (!read_number(message, "v", "", &cmd.twist.v, &why) ||
          !read_number(message, "omega", "", &cmd.twist.omega, &why)) {
        return invalid(why);
      }
      if (std::abs(cmd.twist.v) > protocol::kMaxTeleopSpeed) {
        return invalid("v = " + format_number(cmd.twist.v) + " m/s is invalid: must be within +-" +
                       format_number(protocol::kMaxTeleopSpeed) + " m/s");
      }
      if (std::abs(cmd.twist.omega) > protocol::kMaxTeleopYawRate) {
        return invalid("omega = " + format_number(cmd.twist.omega) +
                       " rad/s is invalid: must be within +-" +
                       format_number(protocol::kMaxTeleopYawRate) + " rad/s");
      }
      break;
    }
    case Op::RecordStart: {
      if (!check_keys({"dir"})) return invalid("unknown field '" + shorten(bad) + "'");
      if (const auto it = message.find("dir"); it != message.end()) {
        if (!it->is_string()) return invalid("dir must be a string (a folder name)");
        cmd.path = it->get<std::string>();
        if (cmd.path.size() > protocol::kMaxPathLength) return invalid("dir is too long");
      }
      break;
    }
    case Op::RecordStop:
    case Op::Heartbeat:
    case Op::LeaseAcquire:
    case Op::LeaseRelease:
    case Op::LeaseAccept:
    case Op::LeaseDecline:
    case Op::LeaseRequest:
    case Op::Cancel:
    case Op::Pause:
    case Op::Resume:
    case Op::Release:
    case Op::GetParams:
    case Op::GlobalLocalization:
      if (!check_keys({})) return invalid("unknown field '" + shorten(bad) + "'");
      break;
  }
  return cmd;
}

}  // namespace safenav::server
