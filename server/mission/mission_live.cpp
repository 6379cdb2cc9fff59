#include "server/mission/mission_live.hpp"

#include <chrono>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>

#include "server/params/format_number.hpp"
#include "server/protocol/protocol.hpp"

namespace safenav::server {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::string format_seconds(double s) { return format_number(s) + " s"; }

json pose_json(const Pose2& p) { return {{"x", p.x}, {"y", p.y}, {"yaw", p.yaw}}; }

/// A finite number at j[key], else nullopt (null, missing, not a number).
std::optional<double> number_at(const json& j, const char* key) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_number()) return std::nullopt;
  const double v = it->get<double>();
  return std::isfinite(v) ? std::optional(v) : std::nullopt;
}

std::optional<Pose2> pose_at(const json& j, const char* key) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_object()) return std::nullopt;
  const auto x = number_at(*it, "x"), y = number_at(*it, "y"), yaw = number_at(*it, "yaw");
  if (!x || !y || !yaw) return std::nullopt;
  return Pose2{*x, *y, *yaw};
}

std::string string_at(const json& j, const char* key) {
  const auto it = j.find(key);
  return it != j.end() && it->is_string() ? it->get<std::string>() : std::string();
}

/// The server echoes goals as parsed doubles: equal within a micrometre means "ours".
bool same_goal(const Pose2& a, const Pose2& b) {
  return std::abs(a.x - b.x) < 1e-6 && std::abs(a.y - b.y) < 1e-6 &&
         std::abs(wrap_angle(a.yaw - b.yaw)) < 1e-6;
}

bool starts_with(const std::string& s, std::string_view prefix) { return s.rfind(prefix, 0) == 0; }

/// What the state stream and the events say about the goal being driven to.
struct GoalTrack {
  bool tracking{false};
  Pose2 goal;
  bool acked{false};   ///< the goal op was acknowledged
  bool active{false};  ///< a frame showed this goal planning/driving/paused
  std::optional<Pose2> last_pose;
  double length{0.0};
  double min_clearance{INFINITY};
  int violations{0};
  bool reached_event{false};
  std::string failure;   ///< from a "goal N failed: ..." event
  std::string terminal;  ///< reached | failed | cancelled | superseded ("" while running)
};

class LiveRun {
 public:
  LiveRun(ApiLink& link, const LiveOptions& options) : link_(link), options_(options) {}

  MissionReport run(const Mission& mission);

 private:
  /// Receives and handles one message (up to timeout [s]); false once the link is closed.
  bool pump(double timeout);
  void on_state(const json& s);
  void on_event(const json& e);
  /// Sends {op, id, fields...}; waits for its ack/error. nullopt: link lost or no reply.
  std::optional<json> request(json message);
  /// Sends the mission's initial_pose as set_pose_estimate (nothing without one).
  bool set_initial_estimate(const Mission& mission);
  bool connection_lost() const { return closed_; }
  void end(MissionEnd end, std::string message) {
    if (report_.end != MissionEnd::Completed) return;  // the first reason stands
    report_.end = end;
    report_.message = std::move(message);
  }
  void lost() {
    end(MissionEnd::ConnectionLost, "connection to the server lost: " + link_.close_reason());
  }
  /// true while the run may continue; records why not otherwise.
  bool healthy();
  bool hello_and_setup();
  bool wait_roadmap();
  void run_goal(const MissionStep& step, double mission_deadline);

  ApiLink& link_;
  const LiveOptions& options_;
  MissionReport report_;
  Clock::time_point t0_{Clock::now()};
  bool closed_{false};
  std::map<int, json> replies_;
  int next_id_{1};
  GoalTrack track_;
  bool estop_{false};
  std::string estop_reason_;
  bool roadmap_ready_{false};
  double z_safe_{NAN};
};

bool LiveRun::pump(double timeout) {
  if (closed_) return false;
  std::string text;
  switch (link_.receive(timeout, &text)) {
    case LinkStatus::Closed:
      closed_ = true;
      return false;
    case LinkStatus::Timeout:
      return true;
    case LinkStatus::Message:
      break;
  }
  const json m = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (!m.is_object()) return true;  // not ours to judge: API v1 servers send objects
  const std::string type = string_at(m, "type");
  if (type == protocol::type::kState) {
    on_state(m);
  } else if (type == protocol::type::kEvent) {
    on_event(m);
  } else if (type == protocol::type::kAck || type == protocol::type::kError) {
    const auto id = m.find("id");
    if (id != m.end() && id->is_number_integer()) replies_[id->get<int>()] = m;
  } else if (type == protocol::type::kHello) {
    replies_[0] = m;
  }
  return true;
}

void LiveRun::on_state(const json& s) {
  if (const auto e = s.find("estop"); e != s.end() && e->is_object()) {
    const auto engaged = e->find("engaged");
    if (engaged != e->end() && engaged->is_boolean() && engaged->get<bool>()) {
      estop_ = true;
      if (estop_reason_.empty()) estop_reason_ = string_at(*e, "reason");
    }
  }
  if (const auto z = number_at(s, "z_safe")) z_safe_ = *z;
  GoalTrack& g = track_;
  if (!g.tracking || !g.acked || !g.terminal.empty()) return;
  const std::string nav = string_at(s, "nav");
  const std::optional<Pose2> goal = pose_at(s, "goal");
  const bool ours = goal && same_goal(*goal, g.goal);
  if (ours && (nav == "planning" || nav == "driving" || nav == "paused")) g.active = true;
  if (!g.active) {
    // Not started yet (frames from before the control loop took the command), unless the
    // goal was reached so fast that no planning/driving frame was seen.
    if (!goal && nav == "reached" && g.reached_event) g.terminal = "reached";
    return;
  }
  if (const auto pose = pose_at(s, "pose")) {
    if (g.last_pose) g.length += std::hypot(pose->x - g.last_pose->x, pose->y - g.last_pose->y);
    g.last_pose = pose;
  }
  if (const auto c = number_at(s, "min_clearance")) {
    g.min_clearance = std::min(g.min_clearance, *c);
    // The Navigator's rule (1 mm tolerance), applied to every frame the client sees.
    if (std::isfinite(z_safe_) && *c < z_safe_ - 1e-3) ++g.violations;
  }
  // The state's goal is the active one: null once the goal ended, another pose if superseded.
  if (goal && !ours) {
    g.terminal = "superseded";
  } else if (nav == "reached") {
    g.terminal = "reached";
  } else if (nav == "failed") {
    g.terminal = "failed";
  } else if (nav == "idle" || nav == "estop") {
    g.terminal = "cancelled";
  }
}

void LiveRun::on_event(const json& e) {
  const std::string message = string_at(e, "message");
  if (starts_with(message, "roadmap ready")) roadmap_ready_ = true;
  if (starts_with(message, "emergency stop:")) {
    estop_ = true;
    estop_reason_ = message.substr(std::string_view("emergency stop:").size());
    if (!estop_reason_.empty() && estop_reason_.front() == ' ') estop_reason_.erase(0, 1);
  }
  if (!track_.tracking || !track_.acked) return;
  if (message == "goal reached") track_.reached_event = true;
  if (starts_with(message, "goal ") && message.find(" failed: ") != std::string::npos)
    track_.failure = message.substr(message.find(" failed: ") + 9);
}

std::optional<json> LiveRun::request(json message) {
  const int id = next_id_++;
  message["id"] = id;
  if (!link_.send(message.dump())) {
    closed_ = true;
    return std::nullopt;
  }
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(options_.reply_timeout));
  while (Clock::now() < deadline) {
    if (auto it = replies_.find(id); it != replies_.end()) {
      json reply = std::move(it->second);
      replies_.erase(it);
      return reply;
    }
    if (!pump(0.05)) return std::nullopt;
  }
  return std::nullopt;
}

bool LiveRun::healthy() {
  if (closed_) {
    lost();
    return false;
  }
  if (estop_) {
    end(MissionEnd::EmergencyStop,
        "emergency stop engaged during the mission" +
            (estop_reason_.empty() ? std::string() : ": " + estop_reason_));
    return false;
  }
  return report_.end == MissionEnd::Completed;
}

/// The error text of a refused reply: "code: message".
std::string refusal(const json& reply) {
  return string_at(reply, "code") + ": " + string_at(reply, "message");
}

bool LiveRun::hello_and_setup() {
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(options_.reply_timeout));
  while (!replies_.count(0) && Clock::now() < deadline && pump(0.05)) {
  }
  if (closed_) {
    lost();
    return false;
  }
  if (!replies_.count(0)) {
    end(MissionEnd::ConnectionLost, "the server sent no hello: is it a safenav API v1 server?");
    return false;
  }
  const json hello = replies_[0];
  replies_.erase(0);
  const auto proto = hello.find("protocol");
  if (proto == hello.end() || !proto->is_number_integer() ||
      proto->get<int>() != protocol::kVersion) {
    end(MissionEnd::Refused, "the server speaks protocol " +
                                 (proto == hello.end() ? std::string("?") : proto->dump()) +
                                 ", this client " + std::to_string(protocol::kVersion));
    return false;
  }
  if (const auto r = hello.find("roadmap_ready"); r != hello.end() && r->is_boolean())
    roadmap_ready_ = r->get<bool>();
  if (const auto a = hello.find("auth_required");
      a != hello.end() && a->is_boolean() && a->get<bool>()) {
    if (options_.token.empty()) {
      end(MissionEnd::Refused, "the server requires authentication: pass --token");
      return false;
    }
    const auto reply = request({{"op", protocol::op::kAuth}, {"token", options_.token}});
    if (!reply) {
      closed_ ? lost() : end(MissionEnd::ConnectionLost, "no reply to auth");
      return false;
    }
    if (string_at(*reply, "type") != protocol::type::kAck) {
      end(MissionEnd::Refused, "auth refused: " + refusal(*reply));
      return false;
    }
    if (const auto r = reply->find("result"); r != reply->end() && r->is_object()) {
      if (const auto rr = r->find("roadmap_ready"); rr != r->end() && rr->is_boolean())
        roadmap_ready_ = roadmap_ready_ || rr->get<bool>();
    }
  }
  const auto sub = request({{"op", protocol::op::kSubscribe}, {"rate_hz", options_.rate_hz}});
  if (!sub || string_at(*sub, "type") != protocol::type::kAck) {
    if (closed_) {
      lost();
    } else {
      end(MissionEnd::Refused, "subscribe refused: " + (sub ? refusal(*sub) : "no reply"));
    }
    return false;
  }
  return true;
}

bool LiveRun::wait_roadmap() {
  const double start = seconds_since(t0_);
  while (!roadmap_ready_ && seconds_since(t0_) - start < options_.roadmap_timeout) {
    if (!pump(0.1) || !healthy()) return healthy();
  }
  if (!roadmap_ready_) {
    end(MissionEnd::Timeout,
        "the server's roadmap was not ready within " + format_seconds(options_.roadmap_timeout));
    return false;
  }
  return true;
}

void LiveRun::run_goal(const MissionStep& step, double mission_deadline) {
  GoalReport g;
  g.goal = step.goal;
  g.min_map_clearance_m = NAN;  // the client cannot see the true map clearance
  track_ = GoalTrack{};
  track_.tracking = true;
  track_.goal = step.goal;
  const double start = seconds_since(t0_);
  auto finish = [&](std::string result, std::string message) {
    g.result = std::move(result);
    g.message = std::move(message);
    g.time_s = seconds_since(t0_) - start;
    g.path_length_m = track_.length;
    // Live the client sees only the perceived clearance: it is also the safety figure.
    g.clearance_source = "perceived";
    g.min_clearance_m = track_.min_clearance;
    g.violations = track_.violations;
    g.perceived_min_clearance_m = track_.min_clearance;
    g.perceived_violations = track_.violations;
    track_.tracking = false;
    report_.goals.push_back(g);
  };
  const auto reply = request({{"op", protocol::op::kGoal}, {"pose", pose_json(step.goal)}});
  if (!reply) {
    if (!closed_) end(MissionEnd::ConnectionLost, "no reply to the goal within the reply timeout");
    healthy();
    finish("failed", report_.message);
    return;
  }
  if (string_at(*reply, "type") != protocol::type::kAck) {
    end(MissionEnd::Refused, "goal refused: " + refusal(*reply));
    finish("failed", report_.message);
    return;
  }
  track_.acked = true;
  while (track_.terminal.empty()) {
    const double now = seconds_since(t0_);
    if (!healthy()) {
      finish("failed", report_.message);
      return;
    }
    if (now - start >= step.timeout || now >= mission_deadline) {
      // Leave the robot stopped, not driving on towards a goal nobody is reporting on.
      request({{"op", protocol::op::kCancel}});
      const bool whole = now >= mission_deadline;
      const std::string why = whole ? "mission timeout " + format_seconds(mission_deadline)
                                    : "not reached within " + format_seconds(step.timeout);
      end(whole ? MissionEnd::Timeout : MissionEnd::GoalFailed, "goal " + why);
      finish("timeout", why);
      return;
    }
    pump(0.05);
  }
  if (track_.terminal == "reached") {
    finish("reached", "");
    return;
  }
  // Goal ended otherwise: the estop check names the cause if that was it.
  const std::string why = track_.terminal == "failed"       ? track_.failure
                          : track_.terminal == "superseded" ? "superseded by another goal"
                                                            : "cancelled on the server";
  if (estop_) {
    healthy();
  } else {
    end(MissionEnd::GoalFailed, "goal failed: " + why);
  }
  finish(track_.terminal == "failed" || estop_ ? "failed" : "cancelled",
         estop_ ? report_.message : why);
}

bool LiveRun::set_initial_estimate(const Mission& mission) {
  // The mission's initial_pose tells the server's localization where the robot is (its goals
  // then wait until the estimate is trusted: docs/localization.md).
  if (!mission.initial_pose) return true;
  const auto reply =
      request({{"op", protocol::op::kSetPoseEstimate}, {"pose", pose_json(*mission.initial_pose)}});
  if (!reply) {
    if (closed_) {
      lost();
    } else {
      end(MissionEnd::ConnectionLost, "no reply to set_pose_estimate");
    }
    return false;
  }
  if (string_at(*reply, "type") != protocol::type::kAck) {
    end(MissionEnd::Refused, "initial_pose: set_pose_estimate refused: " + refusal(*reply));
    return false;
  }
  return true;
}

MissionReport LiveRun::run(const Mission& mission) {
  t0_ = Clock::now();
  if (hello_and_setup() && wait_roadmap() && set_initial_estimate(mission)) {
    const double deadline = seconds_since(t0_) + mission.timeout;
    for (const MissionStep& step : mission.steps) {
      if (!healthy()) break;
      if (step.kind == MissionStep::Kind::Goal) {
        run_goal(step, deadline);
        if (!report_.goals.empty() && report_.goals.back().violations > 0)
          end(MissionEnd::GoalFailed, "clearance below z_safe while driving to a goal");
      } else if (step.kind == MissionStep::Kind::Wait) {
        // The mission timeout bounds waits too.
        const double until = std::min(seconds_since(t0_) + step.wait, deadline);
        while (seconds_since(t0_) < until && pump(std::min(0.05, until - seconds_since(t0_))) &&
               healthy()) {
        }
      } else {
        const auto reply = request({{"op", protocol::op::kSetParams}, {"values", step.values}});
        if (!reply) {
          if (!closed_) end(MissionEnd::ConnectionLost, "no reply to set_params");
          break;
        }
        if (string_at(*reply, "type") != protocol::type::kAck) {
          end(MissionEnd::Refused, "params step refused: " + refusal(*reply));
          break;
        }
        const auto r = reply->find("result");
        if (r != reply->end() && r->is_object() && r->value("roadmap_rebuild", false)) {
          roadmap_ready_ = false;  // the next "roadmap ready" event is the rebuilt one
          if (!wait_roadmap()) break;
        }
      }
    }
    healthy();
  }
  report_.sim_time_s = report_.wall_time_s = seconds_since(t0_);
  int goals = 0;
  for (const auto& s : mission.steps) goals += s.kind == MissionStep::Kind::Goal ? 1 : 0;
  report_.ok =
      report_.end == MissionEnd::Completed && static_cast<int>(report_.goals.size()) == goals;
  if (report_.ok) report_.message = "all goals reached";
  return report_;
}

}  // namespace

MissionReport run_live(const Mission& mission, ApiLink& link, const LiveOptions& options) {
  return LiveRun(link, options).run(mission);
}

}  // namespace safenav::server
