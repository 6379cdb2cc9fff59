// The parameter table generated from controller::param_fields(): schema, validation messages,
// all-or-nothing updates, cross-field rules.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <set>

#include "server/params/server_params.hpp"

namespace safenav::server {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;

TEST(ParamTable, SchemaListsEveryControllerAndPlannerFieldOnce) {
  const auto table = make_param_table();
  const ServerParams p;
  const json schema = table.schema(p);
  std::set<std::string> names;
  for (const auto& entry : schema) {
    EXPECT_TRUE(names.insert(entry["name"].get<std::string>()).second) << entry["name"];
    EXPECT_LE(entry["min"].get<double>(), entry["default"].get<double>()) << entry["name"];
    EXPECT_GE(entry["max"].get<double>(), entry["default"].get<double>()) << entry["name"];
    EXPECT_FALSE(entry["doc"].get<std::string>().empty()) << entry["name"];
  }
  for (const auto& f : controller::param_fields()) {
    EXPECT_TRUE(names.count(f.name)) << f.name;
  }
  for (const auto& f : planner_param_fields()) EXPECT_TRUE(names.count(f.name)) << f.name;
  EXPECT_EQ(schema.size(), controller::param_fields().size() + planner_param_fields().size());
}

TEST(ParamTable, SchemaValuesAreTheStructDefaults) {
  const auto table = make_param_table();
  const ServerParams p;
  const json values = table.values(p);
  EXPECT_DOUBLE_EQ(values["z_safe"].get<double>(), p.controller.z_safe);
  EXPECT_EQ(values["scan_sectors"].get<int>(), p.controller.scan_sectors);
  EXPECT_EQ(values["milestones"].get<int>(), p.planner.milestones);
}

TEST(ParamTable, AcceptsAValidBatchAndReportsWhatChanged) {
  const auto table = make_param_table();
  const ServerParams before;
  ServerParams after;
  const auto update = table.apply(before, json{{"z_safe", 0.4}, {"k1", 1.2}}, &after);
  ASSERT_TRUE(update.ok) << update.message;
  EXPECT_DOUBLE_EQ(after.controller.z_safe, 0.4);
  EXPECT_DOUBLE_EQ(after.controller.k1, 1.2);
  EXPECT_EQ(update.changed.size(), 2u);
  EXPECT_TRUE(roadmap_affected(before, after));
}

TEST(ParamTable, OutOfRangeMessageNamesFieldValueUnitAndRule) {
  const auto table = make_param_table();
  ServerParams out;
  const auto update = table.apply(ServerParams{}, json{{"z_safe", -0.1}}, &out);
  EXPECT_FALSE(update.ok);
  EXPECT_THAT(update.message, HasSubstr("z_safe = -0.1 m is invalid: must be >= 0"));
}

TEST(ParamTable, AllOrNothing) {
  const auto table = make_param_table();
  const ServerParams before;
  ServerParams out = before;
  const auto update = table.apply(before, json{{"z_safe", 0.5}, {"k1", -5.0}}, &out);
  EXPECT_FALSE(update.ok);
  EXPECT_THAT(update.message, HasSubstr("k1"));
  EXPECT_DOUBLE_EQ(out.controller.z_safe, before.controller.z_safe);
}

TEST(ParamTable, RefusesUnknownNamesWrongTypesNonIntegersAndInfinity) {
  const auto table = make_param_table();
  ServerParams out;
  EXPECT_THAT(table.apply({}, json{{"zsafe", 0.3}}, &out).message,
              HasSubstr("unknown parameter 'zsafe'"));
  EXPECT_THAT(table.apply({}, json{{"z_safe", "0.3"}}, &out).message,
              HasSubstr("z_safe must be a number"));
  EXPECT_THAT(table.apply({}, json{{"scan_sectors", 7.5}}, &out).message,
              HasSubstr("whole number"));
  EXPECT_THAT(
      table.apply({}, json{{"z_safe", std::numeric_limits<double>::infinity()}}, &out).message,
      HasSubstr("must be finite"));
  EXPECT_THAT(table.apply({}, json::object(), &out).message, HasSubstr("non-empty"));
}

// Issue #16 (defect 12): z_safe = 1e-320 (subnormal) and -0.0 passed the range check.
TEST(ParamTable, RefusesSubnormalsAndNegativeZero) {
  const auto table = make_param_table();
  ServerParams out;
  for (const double v : {1e-320, -0.0}) {
    const auto r = table.apply({}, json{{"z_safe", v}}, &out);
    EXPECT_FALSE(r.ok) << v;
    EXPECT_THAT(r.message, HasSubstr("not physical")) << v;
  }
  EXPECT_TRUE(table.apply({}, json{{"z_safe", 0.0}}, &out).ok) << "+0 is a value";
}

TEST(ParamTable, CrossFieldRulesComeFromTheController) {
  const auto table = make_param_table();
  ServerParams p;
  // Individually in range, together they break the hysteresis rule.
  const json values = {{"avoid_enter_clearance", p.controller.avoid_exit_clearance + 0.1}};
  ServerParams out;
  const auto update = table.apply(p, values, &out);
  ServerParams oracle = p;
  oracle.controller.avoid_enter_clearance = values["avoid_enter_clearance"].get<double>();
  const auto errors = controller::validation_errors(oracle.controller);
  ASSERT_FALSE(errors.empty());
  EXPECT_FALSE(update.ok);
  EXPECT_THAT(update.message, HasSubstr("avoid_exit_clearance"));
}

TEST(ParamTable, PlannerOnlyChangesDoNotAllNeedARebuild) {
  ServerParams a;
  ServerParams b = a;
  b.controller.k2 = a.controller.k2 + 1.0;
  EXPECT_FALSE(roadmap_affected(a, b));
  b.planner.route_margin += 0.01;
  EXPECT_TRUE(roadmap_affected(a, b));
}

}  // namespace
}  // namespace safenav::server
