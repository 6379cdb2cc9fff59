// The live mission runner against a scripted server (a fake ApiLink that answers every command
// as docs/api.md says and plays state frames), and the URL parser. The real server is
// exercised by test_mission_live.py; here the cases are exact: path length = the sum of the
// pose steps the frames show, violations = frames under z_safe - 1 mm.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <deque>
#include <nlohmann/json.hpp>

#include "server/mission/api_client.hpp"
#include "server/mission/mission_live.hpp"

namespace safenav::server {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;

/// Answers like a safenav server: hello on connect, an ack for every command (or the error in
/// `refuse_op`), and after a goal's ack the frames `script(goal)` returns. `close_after_ack`
/// drops the connection right after acknowledging the first goal.
class ScriptedServer final : public ApiLink {
 public:
  std::function<std::vector<json>(const json& goal)> script;
  std::string refuse_op;
  bool close_after_ack{false};
  std::vector<json> sent;

  ScriptedServer() {
    inbox_.push_back(json{{"type", "hello"}, {"protocol", 1}, {"roadmap_ready", true}}.dump());
  }
  bool send(const std::string& text) override {
    if (closed_) return false;
    const json m = json::parse(text);
    sent.push_back(m);
    const std::string op = m["op"];
    if (op == refuse_op) {
      inbox_.push_back(json{{"type", "error"},
                            {"id", m["id"]},
                            {"op", op},
                            {"code", "not_allowed"},
                            {"message", "emergency stop engaged: release it first"}}
                           .dump());
      return true;
    }
    inbox_.push_back(
        json{{"type", "ack"}, {"id", m["id"]}, {"op", op}, {"result", json::object()}}.dump());
    if (op == "goal") {
      if (close_after_ack) {
        closing_ = true;
        return true;
      }
      for (const json& f : script(m["pose"])) inbox_.push_back(f.dump());
    }
    return true;
  }
  LinkStatus receive(double, std::string* out) override {
    if (!inbox_.empty()) {
      *out = inbox_.front();
      inbox_.pop_front();
      return LinkStatus::Message;
    }
    if (closing_) closed_ = true;
    return closed_ ? LinkStatus::Closed : LinkStatus::Timeout;
  }
  std::string close_reason() const override { return closed_ ? "connection reset" : ""; }

 private:
  std::deque<std::string> inbox_;
  bool closed_{false};
  bool closing_{false};
};

json frame(const std::string& nav, const json& goal, double x, double y, json clearance,
           bool estop = false) {
  return {{"type", "state"},
          {"nav", nav},
          {"goal", goal},
          {"pose", {{"x", x}, {"y", y}, {"yaw", 0.0}}},
          {"min_clearance", clearance},
          {"z_safe", 0.3},
          {"estop", {{"engaged", estop}, {"reason", estop ? "hand on the button" : ""}}}};
}

Mission two_goals() {
  Mission m;
  for (double x : {1.0, 2.0}) {
    MissionStep s;
    s.goal = {x, 0.0, 0.0};
    s.timeout = 5.0;
    m.steps.push_back(s);
  }
  return m;
}

TEST(LiveMission, ReportsEachGoalFromTheStateFrames) {
  ScriptedServer server;
  // Driving along x from goal - 1 to the goal in 0.25 m steps, clearance dipping once below
  // z_safe - 1 mm (0.298 < 0.299) on the second goal; then the goal ends (goal: null).
  server.script = [](const json& g) {
    const double x1 = g["x"];
    std::vector<json> f{frame("reached", nullptr, x1 - 1.0, 0.0, nullptr)};  // stale: before
    for (int i = 0; i <= 4; ++i) {
      const double c = (x1 == 2.0 && i == 2) ? 0.298 : 0.5 + i;
      f.push_back(frame(i == 0 ? "planning" : "driving", g, x1 - 1.0 + 0.25 * i, 0.0, c));
    }
    f.push_back(frame("reached", nullptr, x1, 0.0, 0.9));
    return f;
  };
  const MissionReport r = run_live(two_goals(), server, LiveOptions{});
  // The second goal had a violation: the mission fails, but both goals are reported.
  ASSERT_EQ(r.goals.size(), 2u);
  EXPECT_EQ(r.goals[0].result, "reached");
  EXPECT_NEAR(r.goals[0].path_length_m, 1.0, 1e-12);  // 4 steps of 0.25 m (+ 0 at the end)
  EXPECT_NEAR(r.goals[0].min_clearance_m, 0.5, 1e-12);
  EXPECT_EQ(r.goals[0].violations, 0);
  EXPECT_EQ(r.goals[1].result, "reached");
  EXPECT_NEAR(r.goals[1].min_clearance_m, 0.298, 1e-12);
  EXPECT_EQ(r.goals[1].violations, 1);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.end, MissionEnd::GoalFailed);
  EXPECT_THAT(r.message, HasSubstr("clearance below z_safe"));
  // What went over the wire: subscribe at the full rate, then one goal op per goal step.
  ASSERT_GE(server.sent.size(), 3u);
  EXPECT_EQ(server.sent[0]["op"], "subscribe");
  EXPECT_EQ(server.sent[1]["op"], "goal");
  EXPECT_EQ(server.sent[1]["pose"]["x"], 1.0);
  EXPECT_EQ(server.sent[2]["op"], "goal");
  EXPECT_EQ(exit_code(r.end), 1);
}

TEST(LiveMission, EmergencyStopDuringAGoalEndsTheMission) {
  ScriptedServer server;
  server.script = [](const json& g) {
    return std::vector<json>{frame("driving", g, 0.0, 0.0, 1.0),
                             frame("estop", nullptr, 0.1, 0.0, 1.0, /*estop=*/true)};
  };
  const MissionReport r = run_live(two_goals(), server, LiveOptions{});
  ASSERT_EQ(r.goals.size(), 1u);
  EXPECT_EQ(r.goals[0].result, "failed");
  EXPECT_EQ(r.end, MissionEnd::EmergencyStop);
  EXPECT_THAT(r.message, HasSubstr("hand on the button"));
  EXPECT_EQ(exit_code(r.end), 1);
}

TEST(LiveMission, RefusedGoalCarriesTheServersReason) {
  ScriptedServer server;
  server.refuse_op = "goal";
  const MissionReport r = run_live(two_goals(), server, LiveOptions{});
  EXPECT_EQ(r.end, MissionEnd::Refused);
  EXPECT_THAT(r.message, HasSubstr("not_allowed: emergency stop engaged"));
  ASSERT_EQ(r.goals.size(), 1u);
  EXPECT_FALSE(r.ok);
}

TEST(LiveMission, LostConnectionIsExitCode3) {
  ScriptedServer server;
  server.close_after_ack = true;
  const MissionReport r = run_live(two_goals(), server, LiveOptions{});
  EXPECT_EQ(r.end, MissionEnd::ConnectionLost);
  EXPECT_THAT(r.message, HasSubstr("connection reset"));
  ASSERT_EQ(r.goals.size(), 1u);
  EXPECT_EQ(r.goals[0].result, "failed");
  EXPECT_EQ(exit_code(r.end), 3);
}

TEST(ApiEndpoint, ParsesTheForms) {
  const ApiEndpoint a = parse_endpoint("http://127.0.0.1:8080/");
  EXPECT_EQ(a.url(), "ws://127.0.0.1:8080/ws");
  EXPECT_EQ(parse_endpoint("wss://robot.local:8443").url(), "wss://robot.local:8443/ws");
  EXPECT_EQ(parse_endpoint("ws://[::1]:9000/ws").host, "::1");
  EXPECT_EQ(parse_endpoint("ws://host").port, 80);
  EXPECT_EQ(parse_endpoint("https://host").port, 443);
  EXPECT_EQ(parse_endpoint("ws://h:1/custom").path, "/custom");
  for (const char* bad : {"127.0.0.1:8080", "ws://", "ws://h:0", "ws://h:65536", "ws://h:8o",
                          "ftp://h:1", "ws://[::1"}) {
    EXPECT_THROW(parse_endpoint(bad), std::invalid_argument) << bad;
  }
  try {
    parse_endpoint("ws://h:70000");
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("1..65535"));
  }
}

}  // namespace
}  // namespace safenav::server
