// Zone masks (Nav2 costmap filters): the loader against values worked out by hand from
// nav2_map_server's loadMapFromFile rules, the keepout and speed rules of Nav2's KeepoutFilter
// and SpeedFilter, bad files, and what keepout means for routes.

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "maps/roadmap_planner.hpp"
#include "maps/zone_mask.hpp"
#include "maps/zone_planning.hpp"
#include "test_support.hpp"

namespace safenav::maps {
namespace {

using test::make_pgm;
using test::TempDir;

/// A 1-row mask of the given grey pixels, loaded with a YAML of the given keys.
ZoneMask one_row(const std::vector<std::uint8_t>& px, const std::string& mode, int negate,
                 double occ, double free, ZoneFilterInfo info = {}) {
  const std::vector<std::uint8_t> pgm = make_pgm(static_cast<int>(px.size()), 1, px);
  const std::string yaml =
      test::make_yaml("m.pgm", 0.5, "[0.0, 0.0, 0.0]", negate, occ, free, "mode: " + mode + "\n");
  return ZoneMask::parse(yaml, pgm, info, "m.yaml");
}

std::vector<int> values(const ZoneMask& m) { return {m.values().begin(), m.values().end()}; }

TEST(ZoneMask, TrinaryFollowsNav2Thresholds) {
  // occ = 1 - p/255: p = 0 -> 1.0 (> 0.65: 100); 100 -> 0.608 and 200 -> 0.216 (between:
  // unknown); 254 -> 0.004 and 255 -> 0 (< 0.196: free); 89 -> 0.651 (just occupied).
  const ZoneMask m = one_row({0, 100, 200, 254, 255, 89}, "trinary", 0, 0.65, 0.196);
  EXPECT_EQ(values(m), (std::vector<int>{100, -1, -1, 0, 0, 100}));
}

TEST(ZoneMask, NegateSwapsBlackAndWhite) {
  const ZoneMask m = one_row({0, 100, 255}, "trinary", 1, 0.65, 0.196);
  EXPECT_EQ(values(m), (std::vector<int>{0, -1, 100}));
}

TEST(ZoneMask, ScaleMapsBetweenThresholdsToZeroToHundred) {
  // thresholds 0.65 / 0.196: p = 128 -> occ 0.49804 -> rint(0.66529 * 100) = 67;
  // p = 180 -> occ 0.29412 -> rint(21.61) = 22; p = 0 -> 100; p = 255 -> 0.
  const ZoneMask m = one_row({128, 180, 0, 255}, "scale", 0, 0.65, 0.196);
  EXPECT_EQ(values(m), (std::vector<int>{67, 22, 100, 0}));
  // Thresholds 1 and 0 (what the web UI writes): rint(100 (1 - p/255)) for every p.
  std::vector<std::uint8_t> all(256);
  for (int p = 0; p < 256; ++p) all[static_cast<std::size_t>(p)] = static_cast<std::uint8_t>(p);
  const ZoneMask lossless = one_row(all, "scale", 0, 1.0, 0.0);
  for (int p = 0; p < 256; ++p) {
    EXPECT_EQ(lossless.values()[static_cast<std::size_t>(p)],
              static_cast<int>(std::rint(100.0 * (1.0 - p / 255.0))))
        << p;
  }
}

TEST(ZoneMask, RawIsThePixelValueAndIgnoresNegate) {
  const ZoneMask m = one_row({0, 1, 50, 100, 101, 255}, "raw", 1, 0.65, 0.196);
  EXPECT_EQ(values(m), (std::vector<int>{0, 1, 50, 100, -1, -1}));
}

TEST(ZoneMask, AlphaCountsInTrinaryAndMakesScaleUnknown) {
  TempDir dir;
  // Grey 0 with alpha 255 and 0; grey 255 with alpha 0.
  cv::Mat img(1, 3, CV_8UC4);
  img.at<cv::Vec4b>(0, 0) = {0, 0, 0, 255};
  img.at<cv::Vec4b>(0, 1) = {0, 0, 0, 0};
  img.at<cv::Vec4b>(0, 2) = {255, 255, 255, 0};
  ASSERT_TRUE(cv::imwrite((dir.path() / "a.png").string(), img));
  dir.write("t.yaml",
            test::make_yaml("a.png", 0.5, "[0.0, 0.0, 0.0]", 0, 0.65, 0.196, "mode: trinary\n"));
  dir.write("s.yaml",
            test::make_yaml("a.png", 0.5, "[0.0, 0.0, 0.0]", 0, 0.65, 0.196, "mode: scale\n"));
  // Trinary: shade = mean(R, G, B, A): (0,0,0,255) -> 0.25, occ 0.75 -> 100; (0,0,0,0) -> 0,
  // occ 1 -> 100; (255,255,255,0) -> 0.75, occ 0.25 -> unknown.
  EXPECT_EQ(values(ZoneMask::load(dir.path() / "t.yaml", {})), (std::vector<int>{100, 100, -1}));
  // Scale: any transparency is unknown.
  EXPECT_EQ(values(ZoneMask::load(dir.path() / "s.yaml", {})), (std::vector<int>{100, -1, -1}));
}

TEST(ZoneMask, ImageTopRowIsTheGridsLastRowAndOriginPlacesIt) {
  // 2 x 2 raw mask: top row (10, 20), bottom row (30, 40); origin (1, 2), 0.5 m cells.
  const std::vector<std::uint8_t> pgm = make_pgm(2, 2, {10, 20, 30, 40});
  const ZoneMask m = ZoneMask::parse(
      test::make_yaml("m.pgm", 0.5, "[1.0, 2.0, 0.0]", 0, 0.65, 0.196, "mode: raw\n"), pgm, {},
      "m.yaml");
  std::int8_t v = 0;
  ASSERT_TRUE(m.value_at(1.2, 2.2, &v));
  EXPECT_EQ(v, 30);
  ASSERT_TRUE(m.value_at(1.7, 2.7, &v));
  EXPECT_EQ(v, 20);
  EXPECT_FALSE(m.value_at(0.9, 2.2, &v));
  EXPECT_FALSE(m.value_at(2.1, 2.2, &v));
}

TEST(ZoneFilters, KeepoutCostIsNav2sMaskCost) {
  EXPECT_EQ(mask_cost(-1), kNoInformation);
  EXPECT_EQ(mask_cost(0), 0);
  EXPECT_EQ(mask_cost(50), 127);
  EXPECT_EQ(mask_cost(99), 251);  // round(251.46): costly, still passable
  EXPECT_EQ(mask_cost(100), kLethalCost);
  const ZoneSet set({one_row({100, 50, 0, 255}, "raw", 0, 0.65, 0.196)});
  EXPECT_TRUE(set.is_keepout(0.25, 0.25));
  EXPECT_EQ(set.keepout_cost(0.75, 0.25), 127);
  EXPECT_EQ(set.keepout_cost(1.25, 0.25), 0);
  EXPECT_EQ(set.keepout_cost(1.75, 0.25), kNoInformation);  // unknown cell
  EXPECT_EQ(set.keepout_cost(-1.0, 0.25), kNoInformation);  // outside the mask
  EXPECT_FALSE(set.is_keepout(0.75, 0.25));
}

TEST(ZoneFilters, SpeedLimitIsBasePlusMultiplierTimesValue) {
  // Percent: base 0, multiplier 1 -> value = percent of the top speed.
  const ZoneSet percent(
      {one_row({0, 25, 50, 255}, "raw", 0, 0.65, 0.196, {ZoneFilterType::SpeedPercent, 0.0, 1.0})});
  EXPECT_TRUE(std::isinf(percent.speed_limit(0.25, 0.25, 0.8)));  // 0: no limit
  EXPECT_DOUBLE_EQ(percent.speed_limit(0.75, 0.25, 0.8), 0.2);
  EXPECT_DOUBLE_EQ(percent.speed_limit(1.25, 0.25, 0.8), 0.4);
  EXPECT_TRUE(std::isnan(percent.speed_limit(1.75, 0.25, 0.8)));  // unknown: keep the last
  EXPECT_TRUE(std::isinf(percent.speed_limit(5.0, 0.25, 0.8)));   // outside: no limit
  // Absolute: base 0.1 m/s, multiplier 0.01 -> value 30 = 0.4 m/s.
  const ZoneSet absolute(
      {one_row({30, 100}, "raw", 0, 0.65, 0.196, {ZoneFilterType::SpeedAbsolute, 0.1, 0.01})});
  EXPECT_DOUBLE_EQ(absolute.speed_limit(0.25, 0.25, 0.8), 0.4);
  EXPECT_DOUBLE_EQ(absolute.speed_limit(0.75, 0.25, 0.8), 1.1);
  // Limits Nav2 discards: below 0, above 100 %, and exactly 0 (its "no limit" value).
  const ZoneSet odd({one_row({10, 60, 61, 5}, "raw", 0, 0.65, 0.196,
                             {ZoneFilterType::SpeedPercent, -20.0, 2.0})});
  EXPECT_TRUE(std::isinf(odd.speed_limit(0.25, 0.25, 0.8)));  // -20 + 20 = 0: Nav2's "none"
  EXPECT_DOUBLE_EQ(odd.speed_limit(0.75, 0.25, 0.8), 0.8);    // 100 % exactly is kept
  EXPECT_TRUE(std::isinf(odd.speed_limit(1.25, 0.25, 0.8)));  // 102 %: discarded
  EXPECT_TRUE(std::isinf(odd.speed_limit(1.75, 0.25, 0.8)));  // -10 %: discarded
}

TEST(ZoneFiles, LoadsAZonesFileWithItsMasks) {
  TempDir dir;
  dir.write("k.pgm", make_pgm(2, 1, {0, 255}));
  dir.write("k.yaml", test::make_yaml("k.pgm", 0.5));
  dir.write("s.pgm", make_pgm(2, 1, {50, 0}));
  dir.write("s.yaml",
            test::make_yaml("s.pgm", 0.5, "[0.0, 0.0, 0.0]", 0, 0.65, 0.196, "mode: raw\n"));
  dir.write("zones.yaml",
            "filters:\n"
            "  - {type: 0, yaml_filename: k.yaml}\n"
            "  - {type: 2, base: 0.0, multiplier: 0.01, yaml_filename: s.yaml}\n");
  const ZoneSet set = ZoneSet::load(dir.path() / "zones.yaml");
  ASSERT_EQ(set.masks().size(), 2u);
  EXPECT_TRUE(set.has_keepout());
  EXPECT_TRUE(set.is_keepout(0.25, 0.25));
  EXPECT_FALSE(set.is_keepout(0.75, 0.25));
  EXPECT_DOUBLE_EQ(set.speed_limit(0.25, 0.25, 0.8), 0.5);
  EXPECT_TRUE(std::isinf(set.speed_limit(0.75, 0.25, 0.8)));
}

void expect_refused(const TempDir& dir, const std::string& zones, const std::string& words) {
  dir.write("bad.yaml", zones);
  try {
    (void)ZoneSet::load(dir.path() / "bad.yaml");
    ADD_FAILURE() << "loaded: " << zones;
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
  }
}

TEST(ZoneFiles, BadFilesAreRefusedWithTheReason) {
  TempDir dir;
  dir.write("k.pgm", make_pgm(2, 1, {0, 255}));
  dir.write("k.yaml", test::make_yaml("k.pgm", 0.5));
  dir.write("yaw.yaml", test::make_yaml("k.pgm", 0.5, "[0.0, 0.0, 0.3]"));
  dir.write("nores.yaml",
            "image: k.pgm\norigin: [0, 0, 0]\nnegate: 0\n"
            "occupied_thresh: 0.65\nfree_thresh: 0.196\n");
  dir.write("gone.yaml", test::make_yaml("missing.pgm", 0.5));
  expect_refused(dir, "filters: [{type: 3, yaml_filename: k.yaml}]", "type must be 0");
  expect_refused(dir, "filters: [{type: 0}]", "yaml_filename");
  expect_refused(dir, "filters: [{type: 0, yaml_filename: k.yaml, multipler: 2}]",
                 "unknown key 'multipler'");
  expect_refused(dir, "filters: [{type: 1, base: .nan, yaml_filename: k.yaml}]", "finite");
  expect_refused(dir, "masks: []", "'filters'");
  expect_refused(dir, "filters: [{type: 0, yaml_filename: yaw.yaml}]", "origin yaw must be 0");
  expect_refused(dir, "filters: [{type: 0, yaml_filename: nores.yaml}]", "resolution");
  expect_refused(dir, "filters: [{type: 0, yaml_filename: gone.yaml}]", "missing.pgm");
  expect_refused(dir, "filters: [{type: 0, yaml_filename: nothere.yaml}]", "does not exist");
  expect_refused(dir, "filters: [", "not valid YAML");
  // A good filter before a bad one: nothing is loaded (load throws, no half set exists).
  expect_refused(dir, "filters: [{type: 0, yaml_filename: k.yaml}, {type: 0}]", "filter 2");
}

TEST(ZoneFiles, EncodedPngReadsBackTheSameInRawMode) {
  TempDir dir;
  const ZoneMask m = one_row({0, 37, 100, 255}, "raw", 0, 0.65, 0.196);
  dir.write("p.png", encode_mask_png(m));
  dir.write("p.yaml",
            test::make_yaml("p.png", 0.5, "[0.0, 0.0, 0.0]", 0, 0.65, 0.196, "mode: raw\n"));
  EXPECT_EQ(values(ZoneMask::load(dir.path() / "p.yaml", {})), values(m));
}

// --- routes -------------------------------------------------------------------------------

/// A 10 x 4 m room (0.05 m cells) split by a wall at x = 5 with one door (y 1.5..2.5).
OccupancyMap room_with_door() {
  const int w = 200, h = 80;
  std::vector<CellState> cells(static_cast<std::size_t>(w) * h, CellState::Free);
  for (int r = 0; r < h; ++r) {
    for (int c = 0; c < w; ++c) {
      const bool border = r == 0 || c == 0 || r == h - 1 || c == w - 1;
      const bool wall = c >= 98 && c < 102 && !(r >= 30 && r < 50);
      if (border || wall) cells[static_cast<std::size_t>(r) * w + c] = CellState::Occupied;
    }
  }
  return OccupancyMap::from_cells(std::move(cells), w, h, 0.05);
}

/// A keepout mask (raw, 0.1 m cells over the room) with value 100 inside [x0, x1] x [y0, y1].
ZoneSet keepout_box(double x0, double x1, double y0, double y1) {
  const int w = 100, h = 40;
  std::vector<std::uint8_t> px(static_cast<std::size_t>(w) * h, 0);
  for (int r = 0; r < h; ++r) {
    for (int c = 0; c < w; ++c) {
      const double x = (c + 0.5) * 0.1, y = (h - 1 - r + 0.5) * 0.1;  // image top = max y
      if (x >= x0 && x <= x1 && y >= y0 && y <= y1) px[static_cast<std::size_t>(r) * w + c] = 100;
    }
  }
  return ZoneSet({ZoneMask::parse(
      test::make_yaml("k.pgm", 0.1, "[0.0, 0.0, 0.0]", 0, 0.65, 0.196, "mode: raw\n"),
      make_pgm(w, h, px), {}, "k.yaml")});
}

PlannerConfig small_config() {
  PlannerConfig config;
  config.robot_radius = 0.3;
  config.z_safe = 0.1;
  config.margin = 0.05;
  config.milestones = 600;
  return config;
}

TEST(ZoneRoutes, RoutesNeverEnterKeepout) {
  const OccupancyMap room = room_with_door();
  // Keepout over the lower half of the left room: a route from bottom-left to the door
  // must go around it.
  const ZoneSet zones = keepout_box(1.0, 3.5, 0.0, 2.0);
  const OccupancyMap planning = with_keepout(room, zones);
  const RoadmapPlanner planner(planning, small_config());
  const PlanResult r = planner.plan({0.6, 0.6, 0.0}, {8.0, 2.0, 0.0});
  ASSERT_EQ(r.status, PlanStatus::Exact) << r.message;
  // Every point along the route (sampled every 1 cm) keeps out of the zone.
  for (std::size_t i = 0; i + 1 < r.waypoints.size(); ++i) {
    const Pose2 a = r.waypoints[i], b = r.waypoints[i + 1];
    const double len = std::hypot(b.x - a.x, b.y - a.y);
    for (double s = 0.0; s <= len; s += 0.01) {
      const double x = a.x + (b.x - a.x) * s / len, y = a.y + (b.y - a.y) * s / len;
      ASSERT_FALSE(zones.is_keepout(x, y)) << "route enters keepout at " << x << ", " << y;
    }
  }
  // The same query without zones goes straight through the box (the test can fail).
  const RoadmapPlanner free_planner(room, small_config());
  const PlanResult direct = free_planner.plan({0.6, 0.6, 0.0}, {8.0, 2.0, 0.0});
  ASSERT_EQ(direct.status, PlanStatus::Exact);
  bool crosses = false;
  for (const Pose2& p : direct.waypoints) crosses = crosses || zones.is_keepout(p.x, p.y);
  for (std::size_t i = 0; i + 1 < direct.waypoints.size() && !crosses; ++i) {
    const Pose2 a = direct.waypoints[i], b = direct.waypoints[i + 1];
    for (double f = 0.0; f <= 1.0; f += 0.01)
      crosses = crosses || zones.is_keepout(a.x + (b.x - a.x) * f, a.y + (b.y - a.y) * f);
  }
  EXPECT_TRUE(crosses) << "the test's keepout box is not in the direct route's way";
  EXPECT_GT(r.length, direct.length);
}

TEST(ZoneRoutes, NoRouteWhenTheOnlyPassageIsKeepout) {
  const OccupancyMap room = room_with_door();
  const ZoneSet zones = keepout_box(4.6, 5.4, 1.4, 2.6);  // the door
  const RoadmapPlanner planner(with_keepout(room, zones), small_config());
  const PlanResult r = planner.plan({2.0, 2.0, 0.0}, {8.0, 2.0, 0.0});
  EXPECT_EQ(r.status, PlanStatus::Unreachable) << r.message;
  const RoadmapPlanner open_door(room, small_config());
  EXPECT_EQ(open_door.plan({2.0, 2.0, 0.0}, {8.0, 2.0, 0.0}).status, PlanStatus::Exact);
}

TEST(ZoneRoutes, ARobotInsideKeepoutLeavesByTheShortestWay) {
  const OccupancyMap room = room_with_door();
  // A box from x 1 to 4, y 1 to 3; the robot at (1.8, 2.0): the nearest way out is to the
  // left (the west edge is 0.8 m away, the others at least 1 m), by robot radius + z_safe +
  // margin beyond it.
  const ZoneSet zones = keepout_box(1.0, 4.0, 1.0, 3.0);
  const ClearanceMap world(room);
  const ClearanceMap planning(with_keepout(room, zones));
  const double required = small_config().required_clearance();
  const std::vector<Point2> exit = keepout_exit(world, planning, required, {1.8, 2.0});
  ASSERT_GE(exit.size(), 2u);
  EXPECT_DOUBLE_EQ(exit.front().x, 1.8);
  const Point2 out = exit.back();
  EXPECT_GE(planning.clearance(out.x, out.y), required);
  EXPECT_LT(out.x, 1.0 - required + 0.1);  // left of the box by the clearance, within a cell
  EXPECT_NEAR(out.y, 2.0, 0.1);
  double length = 0.0;
  for (std::size_t i = 1; i < exit.size(); ++i)
    length += std::hypot(exit[i].x - exit[i - 1].x, exit[i].y - exit[i - 1].y);
  EXPECT_LT(length, 0.8 + required + 0.15);
  // Outside keepout already: nothing to leave.
  EXPECT_TRUE(keepout_exit(world, planning, required, {7.0, 2.0}).empty());
}

}  // namespace
}  // namespace safenav::maps
