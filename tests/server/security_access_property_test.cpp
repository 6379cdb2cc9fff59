// A property test of the access state machine (issue #16): WebSocket sessions connecting,
// authenticating and re-authenticating, HTTP requests (a pseudo-session opened and closed per
// request, as AccessGate does), leases taken, renewed, handed over, released and expiring,
// emergency stops engaged and released, all interleaved at random against a simple reference
// model. The harness drives the AccessController exactly the way AccessGate does and stops the
// "robot" only when the controller says so (an expiry returned by close/poll/principal_changed,
// or a release's stop_robot). The property: the robot moves only while a live holder exists
// and no stop is pending.
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <filesystem>
#include <fstream>
#include <optional>
#include <random>
#include <string>

#include "server/security/access_controller.hpp"
#include "server/security/token_hash.hpp"

namespace safenav::security {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

struct Actor {
  std::string session;  // current session id ("" while disconnected)
  int generation{0};
};

class AccessProperty : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = fs::temp_directory_path() / ("safenav_access_property_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    std::ofstream(dir / "tokens.yaml")
        << "tokens:\n"
        << "  - {name: alice, roles: [operator], token_sha256: " << to_hex(sha256("tok-alice"))
        << "}\n"
        << "  - {name: bob, roles: [operator], token_sha256: " << to_hex(sha256("tok-bob")) << "}\n"
        << "  - {name: val, roles: [viewer], token_sha256: " << to_hex(sha256("tok-val")) << "}\n";
  }
  void TearDown() override { fs::remove_all(dir); }
  fs::path dir;
};

TEST_F(AccessProperty, TheRobotMovesOnlyWithALiveHolderAndNoPendingStop) {
  SecurityConfig config;
  config.tokens_file = (dir / "tokens.yaml").string();
  config.rate_limit = {1e6, 1e6};  // the rate limit is not what this test is about
  config.lease = LeaseConfig{2s, 5s};
  const std::array<const char*, 4> tokens = {"tok-alice", "tok-bob", "tok-val", "wrong"};
  const std::array<const char*, 4> names = {"alice", "bob", "val", ""};
  int moves = 0, stops_by_expiry = 0, http_requests = 0, reauth_stops = 0, handovers = 0;
  for (unsigned seed = 1; seed <= 60; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937 rng(seed);
    auto pick = [&](int n) { return std::uniform_int_distribution<int>(0, n - 1)(rng); };
    AccessController acl(config, "127.0.0.1", 8080);
    LeaseTime now{std::chrono::hours(1)};
    std::array<Actor, 4> actors;
    std::array<int, 4> principal_of{-1, -1, -1, -1};  // model: index into names, -1 none
    int next_id = 1;
    // The robot and the reference model.
    bool moving = false;
    bool estop = false;
    std::optional<std::size_t> holder;  // actor index
    LeaseTime holder_last{};
    auto stop = [&] { moving = false; };
    auto is_operator = [&](std::size_t a) { return principal_of[a] == 0 || principal_of[a] == 1; };

    for (int step = 0; step < 600; ++step) {
      SCOPED_TRACE("step " + std::to_string(step));
      now += std::chrono::milliseconds(pick(900));
      // Model: a holder silent longer than the timeout has lost the lease.
      if (holder && now - holder_last > config.lease.heartbeat_timeout) holder.reset();
      const std::size_t a = static_cast<std::size_t>(pick(4));
      Actor& me = actors[a];
      const bool connected = !me.session.empty();
      const int action = pick(11);
      if (!connected || action == 0) {
        if (connected) {  // disconnect
          if (auto e = acl.close(me.session, now)) stop();
          if (holder == a) holder.reset();
          me.session.clear();
          principal_of[a] = -1;
        } else {  // connect as a fresh session
          me.session = "s" + std::to_string(next_id++);
          acl.open(me.session, "10.0.0." + std::to_string(a), now);
        }
      } else if (action == 1) {  // (re-)authenticate with a random token
        const int t = pick(4);
        if (acl.authenticate(me.session, tokens[static_cast<std::size_t>(t)]).allowed) {
          const bool same = principal_of[a] == t;
          principal_of[a] = t;
          if (auto e = acl.principal_changed(me.session)) {
            stop();
            ++reauth_stops;
          }
          if (holder == a && (!same || !is_operator(a))) holder.reset();
        }
      } else if (action == 2) {  // lease_acquire
        const bool was_free = !holder;
        if (acl.admit(me.session, Operation::lease_acquire, now).allowed &&
            acl.lease_request(me.session, Operation::lease_acquire, "", now).status ==
                LeaseStatus::ok) {
          ASSERT_TRUE(was_free || holder == a);
          holder = a;
          holder_last = now;
        } else if (holder == a) {
          holder_last = now;  // admit() renewed it even if the op was refused
        }
      } else if (action == 3 || action == 4) {  // a motion command (goal or resume), as the gate
        bool took = false;
        if (!acl.lease().holder() && is_operator(a)) {
          took = acl.lease_request(me.session, Operation::lease_acquire, "", now).status ==
                 LeaseStatus::ok;
          if (took) {
            holder = a;
            holder_last = now;
          }
        }
        const bool admitted = acl.admit(me.session, Operation::goal, now).allowed;
        if (holder == a) holder_last = now;
        if (admitted && !estop) {
          ASSERT_EQ(holder, a) << "a motion command was admitted from a non-holder";
          moving = true;
          ++moves;
        } else if (took) {
          (void)acl.lease_request(me.session, Operation::lease_release, "", now);
          holder.reset();
        }
      } else if (action == 5) {  // a heartbeat / pong
        (void)acl.admit(me.session, Operation::watch, now);
        if (holder == a) holder_last = now;
      } else if (action == 6) {  // lease_release
        const auto out = acl.lease_request(me.session, Operation::lease_release, "", now);
        if (out.status == LeaseStatus::ok) {
          if (out.stop_robot) stop();
          holder.reset();
        }
      } else if (action == 7) {  // emergency stop (anyone), or its release (holder)
        if (pick(4) == 0) {      // (rarer than releases: the robot must get to move too)
          acl.engage_estop(me.session, "property");
          estop = true;
          stop();
        } else if (acl.release_estop(me.session).status == LeaseStatus::ok) {
          estop = false;
        }
      } else if (action == 8) {  // handover to another operator, accepted at once
        const std::size_t to = (a + 1 + static_cast<std::size_t>(pick(3))) % 4;
        if (!actors[to].session.empty() &&
            acl.lease_request(me.session, Operation::lease_handover, actors[to].session, now)
                    .status == LeaseStatus::ok) {
          holder_last = now;
          if (acl.lease_request(actors[to].session, Operation::lease_accept, "", now).status ==
              LeaseStatus::ok) {
            holder = to;
            holder_last = now;
            ++handovers;
          }
        }
      } else {  // HTTP requests: a pseudo-session per request, with or without a token
        for (int i = pick(4); i >= 0; --i) {
          acl.open("http", "10.0.0.9", now);
          if (pick(2) == 0)
            (void)acl.authenticate("http", tokens[static_cast<std::size_t>(pick(4))]);
          // AccessGate ignored what closing an HTTP request returned (it can hold no lease):
          // returning, and so consuming, a holder's pending expiry there lost the stop.
          ASSERT_FALSE(acl.close("http", now)) << "an HTTP request consumed a lease expiry";
          ++http_requests;
        }
      }
      // The network thread polls every cycle.
      if (const auto e = acl.poll(now)) {
        stop();
        ++stops_by_expiry;
      }
      // The property, and the controller agreeing with the model about who holds control.
      ASSERT_EQ(acl.lease().holder().has_value(), holder.has_value());
      if (holder) {
        ASSERT_EQ(acl.lease().holder()->session, actors[*holder].session);
        ASSERT_EQ(acl.lease().holder()->name,
                  names[static_cast<std::size_t>(principal_of[*holder])]);
      }
      if (moving) {
        ASSERT_TRUE(holder.has_value()) << "the robot moves with nobody in control";
        ASSERT_FALSE(estop) << "the robot moves during an emergency stop";
        ASSERT_LE(now - holder_last, config.lease.heartbeat_timeout);
      }
    }
  }
  // Every path the property depends on was exercised.
  EXPECT_GT(moves, 100);
  EXPECT_GT(stops_by_expiry, 100);
  EXPECT_GT(http_requests, 3000);
  EXPECT_GT(reauth_stops, 20);
  EXPECT_GT(handovers, 10);
}

}  // namespace
}  // namespace safenav::security
