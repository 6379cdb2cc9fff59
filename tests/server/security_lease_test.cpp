// The control lease: acquire/release/handover, expiry -> stop (disconnect and heartbeat), the
// emergency stop (anyone engages, only the holder releases), and a seeded random sequence
// checked against the lease's invariants.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <random>

#include "server/security/control_lease.hpp"

namespace safenav::security {
namespace {

using ::testing::HasSubstr;
using namespace std::chrono_literals;

class LeaseTest : public ::testing::Test {
 protected:
  LeaseTime t(double seconds) const {
    return t0 +
           std::chrono::duration_cast<LeaseClock::duration>(std::chrono::duration<double>(seconds));
  }
  LeaseTime t0{std::chrono::hours(1)};
  ControlLease lease{LeaseConfig{3s, 10s}};
  LeaseSession alice{"s1", {"alice", {Role::operator_}}};
  LeaseSession bob{"s2", {"bob", {Role::operator_, Role::tuner}}};
  LeaseSession val{"s3", {"val", {Role::viewer}}};
};

TEST_F(LeaseTest, OneHolderAtATimeAndEveryoneSeesWho) {
  EXPECT_FALSE(lease.holder());
  const LeaseOutcome first = lease.acquire(alice, t(0));
  EXPECT_EQ(first.status, LeaseStatus::ok);
  EXPECT_FALSE(first.stop_robot);
  ASSERT_TRUE(lease.holder());
  EXPECT_EQ(lease.holder()->name, "alice");
  EXPECT_EQ(lease.holder()->session, "s1");
  const LeaseOutcome second = lease.acquire(bob, t(1));
  EXPECT_EQ(second.status, LeaseStatus::busy);
  EXPECT_THAT(second.message, HasSubstr("control is held by alice"));
  EXPECT_EQ(lease.holder()->name, "alice");
  EXPECT_EQ(lease.acquire(alice, t(2)).status, LeaseStatus::ok);  // re-acquire renews
}

TEST_F(LeaseTest, ExpiresAtIsTheLastActivityPlusTheTimeoutAndMatchesTheRealExpiry) {
  EXPECT_FALSE(lease.expires_at());
  ASSERT_EQ(lease.acquire(alice, t(0)).status, LeaseStatus::ok);
  ASSERT_TRUE(lease.expires_at());
  EXPECT_EQ(*lease.expires_at(), t(3));
  lease.activity("s2", t(1.0));  // not the holder: no renewal
  EXPECT_EQ(*lease.expires_at(), t(3));
  lease.activity("s1", t(1.5));
  EXPECT_EQ(*lease.expires_at(), t(4.5));
  // What it announces is what happens: still held at the instant, gone just after.
  EXPECT_FALSE(lease.poll(t(4.5)));
  EXPECT_TRUE(lease.holder());
  EXPECT_TRUE(lease.poll(t(4.501)));
  EXPECT_FALSE(lease.expires_at());
}

TEST_F(LeaseTest, AcquireNeedsTheOperatorRole) {
  const LeaseOutcome out = lease.acquire(val, t(0));
  EXPECT_EQ(out.status, LeaseStatus::not_allowed);
  EXPECT_THAT(out.message, HasSubstr("operator role; val lacks it"));
  EXPECT_FALSE(lease.holder());
}

TEST_F(LeaseTest, ReleaseStopsTheRobotAndFreesTheLease) {
  lease.acquire(alice, t(0));
  const LeaseOutcome wrong = lease.release("s2", t(1));
  EXPECT_EQ(wrong.status, LeaseStatus::not_allowed);
  EXPECT_FALSE(wrong.stop_robot);
  const LeaseOutcome out = lease.release("s1", t(1));
  EXPECT_EQ(out.status, LeaseStatus::ok);
  EXPECT_TRUE(out.stop_robot);
  EXPECT_FALSE(lease.holder());
  EXPECT_EQ(lease.acquire(bob, t(2)).status, LeaseStatus::ok);
}

TEST_F(LeaseTest, HandoverNeedsAnOperatorTargetAndItsAcceptance) {
  lease.acquire(alice, t(0));
  EXPECT_THAT(lease.offer("s1", val, t(1)).message, HasSubstr("val does not hold the operator"));
  EXPECT_EQ(lease.offer("s2", alice, t(1)).status, LeaseStatus::not_allowed);  // bob not holder
  EXPECT_EQ(lease.accept(bob, t(1)).status, LeaseStatus::no_offer);
  ASSERT_EQ(lease.offer("s1", bob, t(1)).status, LeaseStatus::ok);
  ASSERT_TRUE(lease.pending_offer());
  EXPECT_EQ(lease.pending_offer()->to_name, "bob");
  EXPECT_EQ(lease.holder()->name, "alice");  // alice keeps control until bob accepts
  EXPECT_EQ(lease.accept(val, t(2)).status, LeaseStatus::no_offer);  // not addressed to val
  const LeaseOutcome accepted = lease.accept(bob, t(2));
  EXPECT_EQ(accepted.status, LeaseStatus::ok);
  EXPECT_FALSE(accepted.stop_robot);  // control passes without a gap
  EXPECT_THAT(accepted.message, HasSubstr("from alice to bob"));
  EXPECT_EQ(lease.holder()->name, "bob");
  EXPECT_FALSE(lease.pending_offer());
}

TEST_F(LeaseTest, DeclinedOrLapsedOffersLeaveTheHolderInControl) {
  lease.acquire(alice, t(0));
  lease.offer("s1", bob, t(0));
  EXPECT_EQ(lease.decline("s2", t(1)).status, LeaseStatus::ok);
  EXPECT_EQ(lease.accept(bob, t(1)).status, LeaseStatus::no_offer);
  lease.offer("s1", bob, t(1));
  for (double s = 2; s < 12; s += 1) lease.activity("s1", t(s));        // alice stays active
  EXPECT_EQ(lease.accept(bob, t(11.5)).status, LeaseStatus::no_offer);  // lapsed after 10 s
  EXPECT_EQ(lease.holder()->name, "alice");
}

TEST_F(LeaseTest, SilentHolderExpiresAndTheRobotMustStop) {
  lease.acquire(alice, t(0));
  EXPECT_FALSE(lease.poll(t(2.9)));
  EXPECT_FALSE(lease.poll(t(3.0)));  // exactly T is still alive
  const auto expiry = lease.poll(t(3.01));
  ASSERT_TRUE(expiry);
  EXPECT_EQ(expiry->holder_name, "alice");
  EXPECT_EQ(expiry->session, "s1");
  EXPECT_THAT(expiry->reason, HasSubstr("timeout 3.0 s"));
  EXPECT_FALSE(lease.holder());
  EXPECT_FALSE(lease.poll(t(4))) << "an expiry is reported once";
}

TEST_F(LeaseTest, HolderActivityRenewsButOtherSessionsDoNot) {
  lease.acquire(alice, t(0));
  for (double s = 1; s <= 20; s += 1) {
    lease.activity("s1", t(s));
    EXPECT_FALSE(lease.poll(t(s + 0.5)));
  }
  for (double s = 21; s <= 30; s += 0.5) lease.activity("s2", t(s));  // bob chats, alice silent
  EXPECT_FALSE(lease.holder());
  EXPECT_TRUE(lease.poll(t(30))) << "expiry noticed inside activity() is still reported";
}

TEST_F(LeaseTest, LateActivityDoesNotReviveAnExpiredHolder) {
  lease.acquire(alice, t(0));
  lease.activity("s1", t(10));  // 10 s of silence, then a message
  EXPECT_FALSE(lease.holder());
  EXPECT_TRUE(lease.poll(t(10)));
}

TEST_F(LeaseTest, HolderDisconnectExpiresTheLeaseAtOnce) {
  lease.acquire(alice, t(0));
  EXPECT_FALSE(lease.disconnected("s2", t(1)));  // somebody else left: nothing happens
  const auto expiry = lease.disconnected("s1", t(1));
  ASSERT_TRUE(expiry);
  EXPECT_EQ(expiry->holder_name, "alice");
  EXPECT_EQ(expiry->reason, "disconnected");
  EXPECT_FALSE(lease.holder());
}

// Issue #16 (defect 1): every HTTP request opens and closes a pseudo-session. Closing it ran
// poll() inside disconnected() and handed the silent holder's expiry to the HTTP code, which
// dropped it: the robot kept driving with nobody in control. The expiry is poll()'s alone.
TEST_F(LeaseTest, AnotherSessionClosingNeverConsumesAPendingExpiry) {
  lease.acquire(alice, t(0));
  lease.activity("http", t(5));  // notices alice's silence: the expiry is now pending
  EXPECT_FALSE(lease.holder());
  EXPECT_FALSE(lease.disconnected("http", t(5)));
  EXPECT_FALSE(lease.disconnected("s2", t(5.1)));
  const auto expiry = lease.poll(t(5.2));
  ASSERT_TRUE(expiry) << "the stop must still be reported";
  EXPECT_EQ(expiry->holder_name, "alice");
  // Noticed inside disconnected() itself: still poll()'s to report.
  lease.acquire(bob, t(10));
  EXPECT_FALSE(lease.disconnected("http", t(14)));
  EXPECT_TRUE(lease.poll(t(14)));
}

TEST_F(LeaseTest, DisconnectOfTheOfferTargetCancelsTheOffer) {
  lease.acquire(alice, t(0));
  lease.offer("s1", bob, t(0));
  EXPECT_FALSE(lease.disconnected("s2", t(1)));
  EXPECT_FALSE(lease.pending_offer());
  EXPECT_EQ(lease.holder()->name, "alice");
}

TEST_F(LeaseTest, AnyoneMayEngageTheEstopOnlyTheHolderMayReleaseIt) {
  lease.acquire(alice, t(0));
  lease.engage_estop("unauthenticated session s9", "person in the way");
  EXPECT_TRUE(lease.estop().engaged);
  EXPECT_EQ(lease.estop().reason, "person in the way");
  EXPECT_EQ(lease.estop().engaged_by, "unauthenticated session s9");
  const LeaseOutcome by_bob = lease.release_estop("s2");
  EXPECT_EQ(by_bob.status, LeaseStatus::not_allowed);
  EXPECT_THAT(by_bob.message, HasSubstr("only by the control holder (alice)"));
  EXPECT_TRUE(lease.estop().engaged);
  EXPECT_EQ(lease.release_estop("s1").status, LeaseStatus::ok);
  EXPECT_FALSE(lease.estop().engaged);
}

TEST_F(LeaseTest, EstopWithoutAHolderStaysEngagedUntilSomeoneTakesControl) {
  lease.engage_estop("val", "");
  EXPECT_EQ(lease.estop().reason, "emergency stop");
  EXPECT_THAT(lease.release_estop("s1").message, HasSubstr("take control first"));
  lease.acquire(alice, t(0));
  EXPECT_TRUE(lease.estop().engaged) << "taking control must not release the e-stop";
  EXPECT_EQ(lease.release_estop("s1").status, LeaseStatus::ok);
}

TEST_F(LeaseTest, ExpiryOfTheHolderKeepsTheEstopEngaged) {
  lease.acquire(alice, t(0));
  lease.engage_estop("bob", "test");
  ASSERT_TRUE(lease.poll(t(5)));
  EXPECT_TRUE(lease.estop().engaged);
  EXPECT_EQ(lease.release_estop("s1").status, LeaseStatus::not_allowed);
}

TEST(LeaseConfigTest, NonPositiveTimeoutsAreRejected) {
  try {
    ControlLease bad(LeaseConfig{0s, 10s});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("heartbeat_timeout = 0.0 s is invalid: must be > 0"));
  }
  EXPECT_THROW(ControlLease(LeaseConfig{3s, -1s}), std::invalid_argument);
}

// Random sessions doing random things; after every step: at most one holder, the holder has the
// operator role and is connected, a holder never outlives T of silence once poll() ran, and
// every loss of the lease other than release/handover was reported as an expiry exactly once.
TEST(LeaseProperty, InvariantsHoldOverRandomSequences) {
  const unsigned seed = std::random_device{}();
  SCOPED_TRACE("seed " + std::to_string(seed));
  std::mt19937 rng(seed);
  const LeaseConfig config{2s, 5s};
  int expiries = 0, acquisitions = 0, handovers = 0;
  for (int run = 0; run < 200; ++run) {
    ControlLease lease(config);
    std::vector<LeaseSession> sessions = {{"a", {"a", {Role::operator_}}},
                                          {"b", {"b", {Role::operator_}}},
                                          {"c", {"c", {Role::viewer}}}};
    std::vector<bool> connected = {true, true, true};
    LeaseTime now{std::chrono::hours(1)};
    LeaseTime holder_last{};
    std::optional<std::string> model_holder;
    for (int step = 0; step < 400; ++step) {
      now += std::chrono::milliseconds(std::uniform_int_distribution<int>(0, 1500)(rng));
      const std::size_t i = std::uniform_int_distribution<std::size_t>(0, 2)(rng);
      const LeaseSession& s = sessions[i];
      const int action = std::uniform_int_distribution<int>(0, 7)(rng);
      // Model: expire the holder first if it has been silent too long.
      bool model_expired = false;
      if (model_holder && now - holder_last > config.heartbeat_timeout) {
        model_holder.reset();
        model_expired = true;
      }
      std::optional<LeaseExpiry> reported;
      if (!connected[i]) {
        connected[i] = true;  // reconnect as a fresh session with the same id
      } else if (action == 0) {
        const auto out = lease.acquire(s, now);
        if (out.status == LeaseStatus::ok) {
          EXPECT_TRUE(!model_holder || *model_holder == s.session);
          model_holder = s.session;
          holder_last = now;
          ++acquisitions;
        }
      } else if (action == 1) {
        if (lease.release(s.session, now).status == LeaseStatus::ok) model_holder.reset();
      } else if (action == 2) {
        lease.offer(s.session, sessions[(i + 1) % 3], now);
        if (model_holder == s.session && lease.pending_offer()) holder_last = now;
      } else if (action == 3) {
        if (lease.accept(s, now).status == LeaseStatus::ok) {
          model_holder = s.session;
          holder_last = now;
          ++handovers;
        }
      } else if (action == 4) {
        reported = lease.disconnected(s.session, now);
        connected[i] = false;
        if (model_holder == s.session) {
          model_holder.reset();
          model_expired = true;
        }
      } else {
        lease.activity(s.session, now);
        if (model_holder == s.session) holder_last = now;
      }
      if (!reported) reported = lease.poll(now);
      ASSERT_EQ(reported.has_value(), model_expired) << "step " << step;
      expiries += model_expired ? 1 : 0;
      ASSERT_EQ(lease.holder().has_value(), model_holder.has_value()) << "step " << step;
      if (model_holder) {
        EXPECT_EQ(lease.holder()->session, *model_holder);
        EXPECT_NE(*model_holder, "c") << "a viewer never holds the lease";
      }
    }
  }
  // The random walk must have exercised every path it checks.
  EXPECT_GT(expiries, 400);
  EXPECT_GT(acquisitions, 400);
  EXPECT_GT(handovers, 3);
}

}  // namespace
}  // namespace safenav::security
