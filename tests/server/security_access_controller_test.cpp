// The access controller end to end, the way the network thread drives it: construction checks,
// handshake origin, sessions authenticating, the lease, rate limits (estop exempt), expiry.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "server/security/access_controller.hpp"

namespace safenav::security {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;
using namespace std::chrono_literals;

class AccessControllerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = fs::temp_directory_path() /
          ("safenav_acl_" + std::to_string(::getpid()) + "_" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir);
    std::ofstream(dir / "tokens.yaml")
        << "tokens:\n"
        << "  - {name: alice, roles: [operator], token_sha256: " << to_hex(sha256("tok-alice"))
        << "}\n"
        << "  - {name: bob, roles: [operator, tuner], token_sha256: " << to_hex(sha256("tok-bob"))
        << "}\n"
        << "  - {name: val, roles: [viewer], token_sha256: " << to_hex(sha256("tok-val")) << "}\n";
  }
  void TearDown() override { fs::remove_all(dir); }

  SecurityConfig with_tokens() const {
    SecurityConfig c;
    c.tokens_file = (dir / "tokens.yaml").string();
    c.rate_limit = {10.0, 5.0};
    return c;
  }

  fs::path dir;
  LeaseTime t0{std::chrono::hours(2)};
};

TEST_F(AccessControllerTest, LoopbackWithoutTokensMakesEverySessionLocal) {
  AccessController acl(SecurityConfig{}, "127.0.0.1", 8080);
  EXPECT_FALSE(acl.auth_required());
  EXPECT_TRUE(acl.warnings().empty());
  acl.open("s1", "127.0.0.1:5000", t0);
  EXPECT_EQ(acl.principal("s1")->name, "local");
  EXPECT_EQ(acl.admit("s1", Operation::goal, t0).code, "not_allowed");  // lease first
  ASSERT_EQ(acl.lease_request("s1", Operation::lease_acquire, "", t0).status, LeaseStatus::ok);
  EXPECT_TRUE(acl.admit("s1", Operation::goal, t0).allowed);
}

TEST_F(AccessControllerTest, NetworkListenWithoutTokensFailsAtConstruction) {
  try {
    AccessController acl(SecurityConfig{}, "0.0.0.0", 8080);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("requires authentication"));
  }
  AccessController acl(with_tokens(), "0.0.0.0", 8080);
  EXPECT_TRUE(acl.auth_required());
  EXPECT_THAT(acl.warnings(), ::testing::ElementsAre(HasSubstr("clear text")));
}

TEST_F(AccessControllerTest, BrokenTokenFileOrTlsFilesFailAtConstruction) {
  SecurityConfig c = with_tokens();
  c.tokens_file = (dir / "missing.yaml").string();
  EXPECT_THROW(AccessController(c, "127.0.0.1", 8080), std::runtime_error);
  c = with_tokens();
  c.tls = TlsFiles{(dir / "no.crt").string(), (dir / "no.key").string()};
  try {
    AccessController acl(c, "127.0.0.1", 8080);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("does not exist"));
  }
}

TEST_F(AccessControllerTest, HandshakeOriginCheck) {
  AccessController acl(with_tokens(), "127.0.0.1", 8080);
  EXPECT_TRUE(acl.admit_origin("http://localhost:8080").allowed);
  EXPECT_TRUE(acl.admit_origin(std::nullopt).allowed);
  const Admission evil = acl.admit_origin("http://evil.example");
  EXPECT_FALSE(evil.allowed);
  EXPECT_THAT(evil.message, HasSubstr("origin 'http://evil.example' refused"));
  SecurityConfig strict = with_tokens();
  strict.allow_missing_origin = false;
  EXPECT_FALSE(AccessController(strict, "127.0.0.1", 8080).admit_origin(std::nullopt).allowed);
}

TEST_F(AccessControllerTest, SessionsAuthenticateThenDriveUnderTheLease) {
  AccessController acl(with_tokens(), "127.0.0.1", 8080);
  acl.open("s1", "10.0.0.1:1", t0);
  acl.open("s2", "10.0.0.2:2", t0);
  EXPECT_EQ(acl.display_name("s1"), "unauthenticated session s1");
  EXPECT_EQ(acl.peer("s1"), "10.0.0.1:1");
  EXPECT_THAT(acl.admit("s1", Operation::watch, t0).message, HasSubstr("needs authentication"));
  EXPECT_TRUE(acl.admit("s1", Operation::estop, t0).allowed);
  const Admission wrong = acl.authenticate("s1", "tok-bob-not");
  EXPECT_FALSE(wrong.allowed);
  EXPECT_THAT(wrong.message, HasSubstr("unknown token"));
  ASSERT_TRUE(acl.authenticate("s1", "tok-alice").allowed);
  ASSERT_TRUE(acl.authenticate("s2", "tok-bob").allowed);
  EXPECT_EQ(acl.display_name("s1"), "alice");

  ASSERT_EQ(acl.lease_request("s1", Operation::lease_acquire, "", t0).status, LeaseStatus::ok);
  EXPECT_TRUE(acl.admit("s1", Operation::goal, t0).allowed);
  const Admission bob_goal = acl.admit("s2", Operation::goal, t0);
  EXPECT_EQ(bob_goal.code, "busy");
  EXPECT_THAT(bob_goal.message, HasSubstr("alice"));
  EXPECT_EQ(acl.admit("s2", Operation::set_params, t0).code, "busy");

  // Handover by session id, accepted by bob.
  ASSERT_EQ(acl.lease_request("s1", Operation::lease_handover, "s2", t0).status, LeaseStatus::ok);
  EXPECT_EQ(acl.lease_request("s1", Operation::lease_handover, "s9", t0).status,
            LeaseStatus::not_allowed);
  ASSERT_EQ(acl.lease_request("s2", Operation::lease_accept, "", t0 + 1s).status, LeaseStatus::ok);
  EXPECT_TRUE(acl.admit("s2", Operation::set_params, t0 + 1s).allowed);
  EXPECT_EQ(acl.lease().holder()->name, "bob");
}

TEST_F(AccessControllerTest, RateLimitRefusesFloodsButNeverTheEstop) {
  AccessController acl(with_tokens(), "127.0.0.1", 8080);  // 10/s, burst 5
  acl.open("s1", "p", t0);
  ASSERT_TRUE(acl.authenticate("s1", "tok-val").allowed);
  for (int i = 0; i < 5; ++i) EXPECT_TRUE(acl.admit("s1", Operation::watch, t0).allowed) << i;
  const Admission flood = acl.admit("s1", Operation::watch, t0);
  EXPECT_EQ(flood.code, "rate_limited");
  EXPECT_THAT(flood.message, HasSubstr("at most 10 per second"));
  for (int i = 0; i < 100; ++i) EXPECT_TRUE(acl.admit("s1", Operation::estop, t0).allowed) << i;
  EXPECT_TRUE(acl.admit("s1", Operation::watch, t0 + 100ms).allowed);  // refilled one token
}

TEST_F(AccessControllerTest, SizeCap) {
  SecurityConfig c = with_tokens();
  c.max_message_bytes = 4096;
  AccessController acl(c, "127.0.0.1", 8080);
  EXPECT_TRUE(acl.check_size(4096).allowed);
  const Admission big = acl.check_size(4097);
  EXPECT_EQ(big.code, "too_large");
  EXPECT_THAT(big.message, HasSubstr("4097 bytes"));
}

TEST_F(AccessControllerTest, HolderSilenceOrDisconnectMeansStop) {
  AccessController acl(with_tokens(), "127.0.0.1", 8080);
  acl.open("s1", "p", t0);
  acl.open("s2", "p", t0);
  acl.authenticate("s1", "tok-alice");
  acl.authenticate("s2", "tok-bob");
  acl.lease_request("s1", Operation::lease_acquire, "", t0);
  acl.admit("s1", Operation::watch, t0 + 2s);  // activity renews
  EXPECT_FALSE(acl.poll(t0 + 4s));
  const auto expiry = acl.poll(t0 + 5500ms);
  ASSERT_TRUE(expiry);
  EXPECT_EQ(expiry->holder_name, "alice");

  acl.lease_request("s2", Operation::lease_acquire, "", t0 + 6s);
  const auto gone = acl.close("s2", t0 + 6s);
  ASSERT_TRUE(gone);
  EXPECT_EQ(gone->reason, "disconnected");
  EXPECT_EQ(acl.admit("s2", Operation::watch, t0 + 6s).message, "unknown session");
}

// Issue #16 (defect 6): failed tokens were limited per session only (20 sessions reached
// 7,112 guesses/s) and HTTP ones not at all. The budget is per peer address, over everything.
TEST_F(AccessControllerTest, FailedAuthenticationsAreLimitedPerPeerAcrossSessions) {
  AccessController acl(with_tokens(), "127.0.0.1", 8080);
  std::vector<std::string> codes;
  for (int i = 0; i < 14; ++i) {
    const std::string s = "g" + std::to_string(i);
    acl.open(s, "10.0.0.5", t0);
    codes.push_back(acl.authenticate(s, "guess").code);
  }
  EXPECT_EQ(std::count(codes.begin(), codes.end(), "not_allowed"),
            static_cast<long>(kFailedAuthPerPeer.burst));
  EXPECT_EQ(codes.back(), "rate_limited");
  acl.open("other", "10.0.0.6", t0);  // another address has its own budget
  EXPECT_EQ(acl.authenticate("other", "guess").code, "not_allowed");
  acl.open("late", "10.0.0.5", t0);
  EXPECT_EQ(acl.authenticate("late", "tok-alice").code, "rate_limited")
      << "while the budget is spent the token is not even checked";
  const auto counts = acl.take_failed_auth_counts();
  ASSERT_EQ(counts.size(), 2u);
  EXPECT_EQ(counts[0].first, "10.0.0.5");
  EXPECT_EQ(counts[0].second, 15u);
  EXPECT_TRUE(acl.take_failed_auth_counts().empty()) << "counts are taken once";
}

// Issue #16 (defect 7): a holder re-authenticating as a viewer stayed the holder.
TEST_F(AccessControllerTest, ReauthenticationEndsALeaseTheNewPrincipalMayNotHold) {
  AccessController acl(with_tokens(), "127.0.0.1", 8080);
  acl.open("s1", "p", t0);
  acl.authenticate("s1", "tok-alice");
  ASSERT_EQ(acl.lease_request("s1", Operation::lease_acquire, "", t0).status, LeaseStatus::ok);
  acl.authenticate("s1", "tok-alice");
  EXPECT_FALSE(acl.principal_changed("s1")) << "the same operator keeps control";
  acl.authenticate("s1", "tok-val");
  const auto expiry = acl.principal_changed("s1");
  ASSERT_TRUE(expiry);
  EXPECT_EQ(expiry->holder_name, "alice");
  EXPECT_THAT(expiry->reason, HasSubstr("re-authenticated as val"));
  EXPECT_FALSE(acl.lease().holder());
  acl.authenticate("s1", "tok-alice");
  acl.lease_request("s1", Operation::lease_acquire, "", t0);
  acl.authenticate("s1", "tok-bob");
  EXPECT_TRUE(acl.principal_changed("s1")) << "another operator must take control themself";
}

TEST_F(AccessControllerTest, EstopFromAnyoneReleaseOnlyByTheHolder) {
  AccessController acl(with_tokens(), "127.0.0.1", 8080);
  acl.open("s1", "p", t0);
  acl.open("s9", "p", t0);
  acl.authenticate("s1", "tok-alice");
  acl.lease_request("s1", Operation::lease_acquire, "", t0);
  EXPECT_EQ(acl.engage_estop("s9", "stranger saw a child"), "unauthenticated session s9");
  EXPECT_TRUE(acl.lease().estop().engaged);
  EXPECT_EQ(acl.admit("s9", Operation::release, t0).code, "not_allowed");
  EXPECT_EQ(acl.release_estop("s9").status, LeaseStatus::not_allowed);
  EXPECT_TRUE(acl.admit("s1", Operation::release, t0).allowed);
  EXPECT_EQ(acl.release_estop("s1").status, LeaseStatus::ok);
}

}  // namespace
}  // namespace safenav::security
