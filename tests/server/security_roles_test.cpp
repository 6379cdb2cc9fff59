// The role table (every operation x every role, against the policy written out independently
// here from the issue text) and authorize(): roles first, then the lease rule.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <map>
#include <set>

#include "server/security/access.hpp"
#include "server/security/roles.hpp"

namespace safenav::security {
namespace {

using ::testing::HasSubstr;
using enum Operation;

const std::vector<Operation> kAllOps = {auth,
                                        watch,
                                        goal,
                                        mission,
                                        cancel,
                                        pause,
                                        resume,
                                        set_initial_pose,
                                        estop,
                                        release,
                                        set_params,
                                        load_map,
                                        lease_acquire,
                                        lease_release,
                                        lease_handover,
                                        lease_accept,
                                        lease_decline,
                                        record,
                                        set_pose_estimate,
                                        global_localization,
                                        teleop};

// The policy from the issue: viewer watches; operator drives (goals, missions, cancel, pause,
// resume, initial pose, the lease, releasing the e-stop, and (issue #18) starting and stopping
// the recording); tuner changes parameters and maps;
// anyone may authenticate and engage the e-stop; any role may watch and decline an offer.
std::set<Operation> expected_for(Role role) {
  switch (role) {
    case Role::viewer:
      return {auth, watch, estop, lease_decline};
    case Role::operator_:
      return {auth,
              watch,
              estop,
              goal,
              mission,
              cancel,
              pause,
              resume,
              set_initial_pose,
              release,
              lease_acquire,
              lease_release,
              lease_handover,
              lease_accept,
              lease_decline,
              record,
              set_pose_estimate,
              global_localization,
              teleop};
    case Role::tuner:
      return {auth, watch, estop, set_params, load_map, lease_decline};
  }
  return {};
}

TEST(RoleTable, HasOneRowPerOperationInEnumOrder) {
  const auto table = access_table();
  ASSERT_EQ(table.size(), kAllOps.size());
  for (std::size_t i = 0; i < table.size(); ++i) EXPECT_EQ(table[i].op, kAllOps[i]);
}

TEST(RoleTable, EveryOperationTimesEverySingleRoleMatchesThePolicy) {
  for (Role role : {Role::viewer, Role::operator_, Role::tuner}) {
    const Principal p{"p", {role}};
    const auto allowed = expected_for(role);
    for (Operation op : kAllOps) {
      EXPECT_EQ(permits(p, op), allowed.count(op) == 1)
          << role_name(role) << " x " << operation_name(op);
    }
  }
}

TEST(RoleTable, SeveralRolesGrantTheUnionAndNoRolesGrantOnlyTheAnyoneRows) {
  const Principal both{"p", {Role::operator_, Role::tuner}};
  const Principal none{"p", {}};
  auto expect_union = expected_for(Role::operator_);
  for (Operation op : expected_for(Role::tuner)) expect_union.insert(op);
  for (Operation op : kAllOps) {
    EXPECT_EQ(permits(both, op), expect_union.count(op) == 1) << operation_name(op);
    EXPECT_EQ(permits(none, op), op == auth || op == estop) << operation_name(op);
  }
}

TEST(RoleTable, OnlyStoppingOperationsAreMarkedAsStopping) {
  for (const AccessRule& rule : access_table()) {
    const bool stops = rule.op == cancel || rule.op == pause || rule.op == estop;
    EXPECT_EQ(rule.stops_or_holds, stops) << rule.name;
  }
}

TEST(OperationNames, EveryApiOpOfProtocolV1IsKnown) {
  // docs: helpers/protocol.md, client -> server ops (and the issue-6 additions).
  const std::map<std::string, Operation> api = {{"goal", goal},
                                                {"mission", mission},
                                                {"cancel", cancel},
                                                {"pause", pause},
                                                {"resume", resume},
                                                {"estop", estop},
                                                {"release", release},
                                                {"set_params", set_params},
                                                {"get_params", watch},
                                                {"load_map", load_map},
                                                {"set_initial_pose", set_initial_pose},
                                                {"set_pose_estimate", set_pose_estimate},
                                                {"global_localization", global_localization},
                                                {"subscribe", watch},
                                                {"auth", auth},
                                                {"lease_acquire", lease_acquire},
                                                {"lease_release", lease_release},
                                                {"lease_handover", lease_handover},
                                                {"record_start", record},
                                                {"record_stop", record}};
  for (const auto& [name, op] : api) {
    EXPECT_EQ(operation_from_name(name), op) << name;
  }
  EXPECT_FALSE(operation_from_name("shutdown"));
  EXPECT_FALSE(operation_from_name("GOAL"));
  EXPECT_FALSE(operation_from_name(""));
}

TEST(RoleNames, RoundTrip) {
  for (Role r : {Role::viewer, Role::operator_, Role::tuner}) {
    EXPECT_EQ(role_from_name(role_name(r)), r);
  }
  EXPECT_FALSE(role_from_name("admin"));
}

class AuthorizeTest : public ::testing::Test {
 protected:
  LeaseTime t0{};
  ControlLease lease;
  Principal alice{"alice", {Role::operator_}};
  Principal bob{"bob", {Role::operator_, Role::tuner}};
  Principal viewer{"val", {Role::viewer}};
};

TEST_F(AuthorizeTest, UnauthenticatedSessionsMayOnlyAuthenticateAndStop) {
  for (Operation op : kAllOps) {
    const Decision d = authorize(std::nullopt, op, "s0", lease);
    EXPECT_EQ(d.allowed, op == auth || op == estop) << operation_name(op);
    if (!d.allowed) {
      EXPECT_EQ(refusal_code(d.refusal), "not_allowed");
      EXPECT_THAT(d.message, HasSubstr("needs authentication"));
    }
  }
}

TEST_F(AuthorizeTest, MissingRoleIsNamedInTheRefusal) {
  const Decision d = authorize(viewer, goal, "s3", lease);
  EXPECT_FALSE(d.allowed);
  EXPECT_EQ(d.refusal, Refusal::not_allowed);
  EXPECT_THAT(d.message, HasSubstr("goal needs the operator role; val does not have it"));
  EXPECT_THAT(authorize(viewer, watch, "s3", lease).message, ::testing::IsEmpty());
}

TEST_F(AuthorizeTest, MotionNeedsTheLeaseHeldByTheCaller) {
  Decision d = authorize(alice, goal, "s1", lease);
  EXPECT_FALSE(d.allowed);
  EXPECT_EQ(d.refusal, Refusal::not_allowed);
  EXPECT_THAT(d.message, HasSubstr("send lease_acquire first"));

  ASSERT_EQ(lease.acquire({"s2", bob}, t0).status, LeaseStatus::ok);
  for (Operation op :
       {goal, mission, resume, set_initial_pose, release, set_pose_estimate, global_localization}) {
    d = authorize(alice, op, "s1", lease);
    EXPECT_FALSE(d.allowed) << operation_name(op);
    EXPECT_EQ(refusal_code(d.refusal), "busy");
    EXPECT_THAT(d.message, HasSubstr("which bob holds"));
    EXPECT_TRUE(authorize(bob, op, "s2", lease).allowed) << operation_name(op);
  }
  // Stopping needs no lease: any operator may cancel or pause, anyone may e-stop.
  EXPECT_TRUE(authorize(alice, cancel, "s1", lease).allowed);
  EXPECT_TRUE(authorize(alice, pause, "s1", lease).allowed);
  EXPECT_TRUE(authorize(viewer, estop, "s3", lease).allowed);
}

TEST_F(AuthorizeTest, TuningIsRefusedWhileSomeoneElseDrives) {
  const Principal tuner{"tia", {Role::tuner}};
  EXPECT_TRUE(authorize(tuner, set_params, "s4", lease).allowed);  // lease free
  ASSERT_EQ(lease.acquire({"s1", alice}, t0).status, LeaseStatus::ok);
  const Decision d = authorize(tuner, load_map, "s4", lease);
  EXPECT_FALSE(d.allowed);
  EXPECT_EQ(d.refusal, Refusal::busy);
  EXPECT_THAT(d.message, HasSubstr("load_map is refused while alice is in control"));
  ASSERT_EQ(lease.release("s1", t0).status, LeaseStatus::ok);
  ASSERT_EQ(lease.acquire({"s2", bob}, t0).status, LeaseStatus::ok);
  EXPECT_TRUE(authorize(bob, set_params, "s2", lease).allowed);  // bob drives and tunes
}

TEST_F(AuthorizeTest, LocalPrincipalHoldsEveryRole) {
  const Principal local = local_principal();
  for (Operation op : kAllOps) EXPECT_TRUE(permits(local, op)) << operation_name(op);
}

}  // namespace
}  // namespace safenav::security
