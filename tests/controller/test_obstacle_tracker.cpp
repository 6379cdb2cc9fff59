// ObstacleTracker: velocity of a moving disc among static walls seen by a moving robot, static
// worlds give zero velocity, track birth / confirmation / death, capacity, malformed input,
// the velocity policy, settings validation, no heap use per scan.
//
// Scans are ray-cast independently of the tracker: discs by sim::simulate_scan, walls by the
// segment intersection below; range noise is seeded (seed printed, SAFENAV_TEST_SEED replays).

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/controller/counting_new.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "controller/obstacle_tracker.hpp"
#include "controller/tools/sim_world.hpp"
#include "controller/unicycle_model.hpp"
#include "tests/controller/test_seed.hpp"

using namespace safenav::controller;
using safenav::Pose2;
using safenav::Twist2;
using ::testing::HasSubstr;

namespace {

constexpr double kScanPeriod = 0.025;  // [s] UTM-30LX

struct Wall {
  double x0, y0, x1, y1;  // [m] world
};

/// A world of moving discs and static walls, scanned by a laser mounted at `mount` on the robot.
struct World {
  std::vector<sim::Circle> discs;
  std::vector<Wall> walls;
  Pose2 mount{0.20, 0.0, 0.0};
  sim::LaserSpec laser;
  double range_noise{0.0};  // [m] std of Gaussian range noise
  std::mt19937 rng{1};

  void advance(double dt) {
    for (sim::Circle& c : discs) {
      c.x += c.vx * dt;
      c.y += c.vy * dt;
    }
  }

  std::vector<float> scan(const Pose2& robot) {
    const double c = std::cos(robot.yaw), s = std::sin(robot.yaw);
    const Pose2 sensor{robot.x + c * mount.x - s * mount.y, robot.y + s * mount.x + c * mount.y,
                       robot.yaw + mount.yaw};
    std::vector<float> ranges;
    sim::simulate_scan(sensor, discs, laser, ranges);
    std::normal_distribution<double> noise(0.0, 1.0);
    for (int i = 0; i < laser.beams; ++i) {
      const double a = sensor.yaw + laser.angle_min + laser.angle_increment * i;
      const double ux = std::cos(a), uy = std::sin(a);
      float& r = ranges[static_cast<std::size_t>(i)];
      for (const Wall& w : walls) {
        // sensor + t u = p0 + s (p1 - p0), t > 0, s in [0, 1] (Cramer's rule).
        const double ex = w.x1 - w.x0, ey = w.y1 - w.y0;
        const double det = -ux * ey + uy * ex;
        if (std::abs(det) < 1e-12) continue;
        const double bx = w.x0 - sensor.x, by = w.y0 - sensor.y;
        const double t = (-bx * ey + by * ex) / det;
        const double sp = (ux * by - uy * bx) / det;
        if (t > laser.range_min && sp >= 0.0 && sp <= 1.0) r = std::min(r, static_cast<float>(t));
      }
      if (std::isfinite(r) && range_noise > 0.0) r += static_cast<float>(range_noise * noise(rng));
    }
    return ranges;
  }

  ScanView view(const std::vector<float>& ranges) const {
    return {ranges,          laser.angle_min, laser.angle_increment,
            laser.range_min, laser.range_max, mount};
  }
};

/// A 12 m x 8 m room around the origin.
std::vector<Wall> room() {
  return {{-4, -4, 8, -4}, {8, -4, 8, 4}, {8, 4, -4, 4}, {-4, 4, -4, -4}};
}

/// Steady-state velocity std [m/s] of the constant-velocity filter the settings describe,
/// from the Riccati recursion written out here (not the tracker's code): with measurement
/// noise at least as large as the true centre noise this bounds the estimate's spread.
double steady_state_speed_sigma(const TrackerSettings& s, double T) {
  const double q = s.acceleration_noise * s.acceleration_noise;
  const double r = s.measurement_noise * s.measurement_noise;
  double P[2][2] = {{r, 0.0}, {0.0, s.initial_speed_sigma * s.initial_speed_sigma}};
  for (int k = 0; k < 10000; ++k) {
    const double F[2][2] = {{1.0, T}, {0.0, 1.0}};
    const double G[2] = {0.5 * T * T, T};
    double FP[2][2], Pp[2][2];
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j) FP[i][j] = F[i][0] * P[0][j] + F[i][1] * P[1][j];
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j)
        Pp[i][j] = FP[i][0] * F[j][0] + FP[i][1] * F[j][1] + G[i] * q * G[j];
    const double S = Pp[0][0] + r;
    const double K[2] = {Pp[0][0] / S, Pp[1][0] / S};
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j) P[i][j] = Pp[i][j] - K[i] * Pp[0][j];
  }
  return std::sqrt(P[1][1]);
}

/// The confirmed track nearest (x, y) [odom], or nullptr.
const Track* track_near(const ObstacleTracker& tracker, double x, double y, double within) {
  const Track* best = nullptr;
  double best_d = within;
  for (const Track& t : tracker.tracks()) {
    const double d = std::hypot(t.x - x, t.y - y);
    if (t.confirmed && d < best_d) {
      best_d = d;
      best = &t;
    }
  }
  return best;
}

}  // namespace

TEST(ObstacleTracker, MovingDiscVelocityConvergesWhileTheRobotDrives) {
  const unsigned seed = test_seed();
  World world;
  world.rng.seed(seed);
  world.range_noise = 0.01;
  world.walls = room();
  world.discs = {{5.0, 2.5, 0.25, -0.3, -1.0}};  // a person crossing ahead, right to left
  // Measurement noise set to a bound on the true centre noise: 0.01 m range noise averages
  // down over the ~20 returns of the disc, and the width-based centre push adds pi/8 of the
  // extremes' noise.
  TrackerSettings settings;
  settings.measurement_noise = 0.02;
  ObstacleTracker tracker(settings);
  // The robot drives an arc: ego-motion in both translation and rotation.
  const Twist2 command{0.6, 0.15};
  UnicycleModel base(UnicycleLimits{1.0, 0.0, 1.0, 5.0, 5.0}, {0.0, 0.0, 0.1}, command);
  const double tolerance = 3.0 * steady_state_speed_sigma(settings, kScanPeriod);
  SCOPED_TRACE(testing::Message() << "seed " << seed << ", tolerance " << tolerance << " m/s");
  ASSERT_GT(tolerance, 0.0);
  ASSERT_LT(tolerance, 0.4);  // a bound that says something about a 1 m/s walker
  int checked = 0;
  double max_error = 0.0, bias_x = 0.0, bias_y = 0.0;
  for (int k = 0; k < 160; ++k) {  // 4 s
    const std::vector<float> ranges = world.scan(base.pose());
    ASSERT_NE(tracker.update(world.view(ranges), base.pose(), k * kScanPeriod),
              TrackerStatus::InvalidInput);
    if (k >= 60) {  // 1.5 s to converge
      const sim::Circle& d = world.discs[0];
      const Track* t = track_near(tracker, d.x, d.y, 0.3);
      ASSERT_NE(t, nullptr) << "step " << k;
      EXPECT_NEAR(t->vx, d.vx, tolerance) << "step " << k;
      max_error = std::max(max_error, std::hypot(t->vx - d.vx, t->vy - d.vy));
      if (k >= 80) {
        bias_x += (t->vx - d.vx) / 80.0;
        bias_y += (t->vy - d.vy) / 80.0;
      }
      EXPECT_NEAR(t->vy, d.vy, tolerance) << "step " << k;
      ++checked;
      // Only the disc moves: nothing else may be confirmed with a speed above the floor.
      for (const Track& other : tracker.tracks()) {
        if (&other == t || !other.confirmed) continue;
        EXPECT_LT(std::hypot(other.vx, other.vy), settings.min_speed) << "step " << k;
      }
    }
    base.step(command, kScanPeriod);
    world.advance(kScanPeriod);
  }
  EXPECT_EQ(checked, 100);
  // A constant-velocity filter has no lag on a constant velocity: what remains on average is
  // the bias of the centre estimate as the viewing geometry changes; it must stay well below
  // the noise floor.
  EXPECT_LT(std::hypot(bias_x, bias_y), settings.min_speed / 3.0);
  std::printf("largest velocity error %.3f m/s (tolerance %.3f per axis), mean (%+.3f, %+.3f)\n",
              max_error, tolerance, bias_x, bias_y);
}

TEST(ObstacleTracker, RowsOnTheDiscGetItsVelocityInBaseLinkAndWallRowsGetZero) {
  World world;
  world.walls = room();
  world.discs = {{3.0, -2.0, 0.25, 0.0, 1.0}};  // walking toward the robot's path
  TrackerSettings settings;
  settings.velocity_policy = static_cast<int>(VelocityPolicy::Full);
  ObstacleTracker tracker(settings);
  const double yaw = 0.5;
  Pose2 robot{0.0, 0.0, yaw};
  ObstacleSet rows;
  RowBeams beams{};
  for (int k = 0; k < 80; ++k) {
    const std::vector<float> ranges = world.scan(robot);
    tracker.update(world.view(ranges), robot, k * kScanPeriod);
    rows = extract_obstacles(world.view(ranges), {32, 10.0, 0.02}, &beams);
    tracker.annotate(rows, beams);
    world.advance(kScanPeriod);
  }
  // The disc's velocity (0, 1) in odom seen from base_link rotated by yaw.
  const double bx = std::sin(yaw), by = std::cos(yaw);
  int on_disc = 0, on_walls = 0;
  const double c = std::cos(yaw), s = std::sin(yaw);
  for (const Obstacle& o : rows.view()) {
    const double wx = robot.x + c * o.x - s * o.y, wy = robot.y + s * o.x + c * o.y;
    // The scan was taken before the last advance().
    const double gap = std::hypot(wx - world.discs[0].x, wy - (world.discs[0].y - kScanPeriod)) -
                       world.discs[0].radius;
    if (std::abs(gap) < 0.05) {
      ++on_disc;
      EXPECT_NEAR(o.vx, bx, 0.15);
      EXPECT_NEAR(o.vy, by, 0.15);
    } else {
      ++on_walls;
      EXPECT_EQ(o.vx, 0.0);
      EXPECT_EQ(o.vy, 0.0);
    }
  }
  EXPECT_GE(on_disc, 1);
  EXPECT_GE(on_walls, 10);
}

TEST(ObstacleTracker, ApproachOnlyPolicyKeepsOnlyTheComponentTowardTheRobot) {
  World world;
  world.mount = {};
  world.discs = {{3.0, 0.0, 0.25, -0.8, 0.6}, {-0.5, 3.0, 0.25, 0.0, 0.7}};  // after 1 s:
  // (2.2, 0.6) closing at 0.61 m/s, and (-0.5, 3.7) receding at 0.69 m/s
  ObstacleTracker tracker(TrackerSettings{});  // default policy: approach only
  const Pose2 robot{0.0, 0.0, 0.0};
  for (int k = 0; k < 40; ++k) {
    const std::vector<float> ranges = world.scan(robot);
    tracker.update(world.view(ranges), robot, k * kScanPeriod);
    world.advance(kScanPeriod);
  }
  ASSERT_EQ(tracker.tracks().size(), 2u);
  for (const Track& t : tracker.tracks()) {
    ASSERT_TRUE(t.confirmed);
    // A row at the track's near surface point.
    const double d = std::hypot(t.x, t.y);
    const double px = t.x * (d - 0.25) / d, py = t.y * (d - 0.25) / d;
    const RowVelocity v = tracker.row_velocity(px, py, t);
    const double nx = -px / std::hypot(px, py), ny = -py / std::hypot(px, py);
    const double closing = nx * t.vx + ny * t.vy;  // yaw 0: base_link = odom axes
    if (t.x > 1.0) {
      // Ahead and approaching at 0.8 m/s along -x: only that component stays.
      EXPECT_GT(closing, 0.3);
      EXPECT_NEAR(v.vx, closing * nx, 1e-12);
      EXPECT_NEAR(v.vy, closing * ny, 1e-12);
      EXPECT_NEAR(v.vx * -nx + v.vy * -ny, -closing, 1e-12);  // nothing across the line of sight
    } else {
      // To the left and walking away: no credit for moving away.
      EXPECT_LT(closing, -0.3);
      EXPECT_EQ(v.vx, 0.0);
      EXPECT_EQ(v.vy, 0.0);
    }
  }
}

namespace {

/// Posts (static discs) of several sizes in the room; returns the largest |velocity| of any
/// confirmed track after `seconds`, and whether any annotated row got a velocity.
struct StaticResult {
  double max_filtered_speed{0.0};
  int rows_with_velocity{0};
  int confirmed{0};
};

StaticResult observe_static_world(const Twist2& robot_velocity, bool tell_tracker_the_pose,
                                  unsigned seed) {
  World world;
  world.rng.seed(seed);
  world.range_noise = 0.01;
  world.walls = room();
  world.discs = {{3.0, 1.5, 0.05, 0, 0},
                 {4.0, -1.0, 0.15, 0, 0},
                 {2.5, -2.5, 0.3, 0, 0},
                 {6.0, 2.0, 0.1, 0, 0},
                 {-2.0, 2.0, 0.2, 0, 0}};
  ObstacleTracker tracker(TrackerSettings{});
  UnicycleModel base(UnicycleLimits{1.0, 0.0, 1.0, 5.0, 5.0}, {0.0, 0.0, 0.0}, robot_velocity);
  StaticResult result;
  for (int k = 0; k < 120; ++k) {
    const std::vector<float> ranges = world.scan(base.pose());
    const Pose2 told = tell_tracker_the_pose ? base.pose() : Pose2{};
    tracker.update(world.view(ranges), told, k * kScanPeriod);
    RowBeams beams;
    ObstacleSet rows = extract_obstacles(world.view(ranges), {32, 10.0, 0.02}, &beams);
    tracker.annotate(rows, beams);
    if (k >= 40) {
      for (const Track& t : tracker.tracks()) {
        if (t.confirmed)
          result.max_filtered_speed = std::max(result.max_filtered_speed, std::hypot(t.vx, t.vy));
      }
      for (const Obstacle& o : rows.view()) result.rows_with_velocity += o.vx != 0 || o.vy != 0;
    }
    result.confirmed = static_cast<int>(tracker.stats().confirmed);
    base.step(robot_velocity, kScanPeriod);
  }
  return result;
}

}  // namespace

TEST(ObstacleTracker, StationaryRobotInAStaticWorldSeesNoMotion) {
  const unsigned seed = test_seed();
  const StaticResult r = observe_static_world({0.0, 0.0}, true, seed);
  EXPECT_GE(r.confirmed, 4) << "seed " << seed;  // the posts are tracked, not ignored
  EXPECT_LT(r.max_filtered_speed, 0.1) << "seed " << seed;
  EXPECT_EQ(r.rows_with_velocity, 0) << "seed " << seed;
}

TEST(ObstacleTracker, MovingRobotInAStaticWorldSeesNoMotion) {
  const unsigned seed = test_seed();
  const StaticResult r = observe_static_world({0.8, 0.4}, true, seed);
  EXPECT_GE(r.confirmed, 3) << "seed " << seed;
  EXPECT_LT(r.max_filtered_speed, TrackerSettings{}.min_speed) << "seed " << seed;
  EXPECT_EQ(r.rows_with_velocity, 0) << "seed " << seed;
}

TEST(ObstacleTracker, WithoutTheRobotPoseEgoMotionWouldLookLikeObstacleMotion) {
  // Negative control for the test above: the same drive with the pose withheld makes the
  // static posts appear to move, so that test does check the ego-motion compensation.
  const StaticResult r = observe_static_world({0.8, 0.4}, false, 7);
  EXPECT_GT(r.max_filtered_speed, 0.5);
  EXPECT_GT(r.rows_with_velocity, 0);
}

TEST(ObstacleTracker, TracksAreConfirmedAfterMOfNHitsAndDeletedAfterMisses) {
  World world;
  world.mount = {};
  TrackerSettings settings;
  settings.confirm_hits = 3;
  settings.confirm_window = 5;
  settings.max_misses = 4;
  ObstacleTracker tracker(settings);
  const Pose2 robot{};
  const sim::Circle post{2.0, 0.5, 0.2, 0.0, 0.0};
  int k = 0;
  auto scan_with = [&](bool visible) {
    world.discs.clear();
    if (visible) world.discs.push_back(post);
    const std::vector<float> ranges = world.scan(robot);
    return tracker.update(world.view(ranges), robot, (k++) * kScanPeriod);
  };
  // Visible on every other scan: hits at scans 1, 3, 5 -> confirmed at the fifth, not earlier.
  EXPECT_EQ(scan_with(true), TrackerStatus::Updated);
  ASSERT_EQ(tracker.tracks().size(), 1u);
  const std::uint32_t id = tracker.tracks()[0].id;
  EXPECT_FALSE(tracker.tracks()[0].confirmed);
  for (int scan = 2; scan <= 4; ++scan) {
    scan_with(scan % 2 == 1);
    ASSERT_EQ(tracker.tracks().size(), 1u) << "scan " << scan;
    EXPECT_FALSE(tracker.tracks()[0].confirmed) << "scan " << scan;
  }
  scan_with(true);
  ASSERT_EQ(tracker.tracks().size(), 1u);
  EXPECT_EQ(tracker.tracks()[0].id, id);
  EXPECT_TRUE(tracker.tracks()[0].confirmed);
  // Gone: kept while misses <= max_misses, deleted on the next miss.
  for (int miss = 1; miss <= settings.max_misses; ++miss) {
    scan_with(false);
    ASSERT_EQ(tracker.tracks().size(), 1u) << "miss " << miss;
    EXPECT_EQ(tracker.tracks()[0].misses, miss);
  }
  scan_with(false);
  EXPECT_TRUE(tracker.tracks().empty());
  // Back: a new track with a new id.
  scan_with(true);
  ASSERT_EQ(tracker.tracks().size(), 1u);
  EXPECT_NE(tracker.tracks()[0].id, id);
}

TEST(ObstacleTracker, TentativeTracksThatMissTheirWindowAreDeleted) {
  World world;
  world.mount = {};
  TrackerSettings settings;
  settings.confirm_hits = 3;
  settings.confirm_window = 5;
  settings.max_misses = 10;  // so only the window can delete it
  ObstacleTracker tracker(settings);
  int k = 0;
  for (bool visible : {true, false, false, false}) {
    world.discs.clear();
    if (visible) world.discs.push_back({2.0, 0.5, 0.2, 0.0, 0.0});
    const std::vector<float> ranges = world.scan({});
    tracker.update(world.view(ranges), {}, (k++) * kScanPeriod);
    EXPECT_EQ(tracker.tracks().size(), 1u);
  }
  world.discs.clear();
  const std::vector<float> ranges = world.scan({});
  tracker.update(world.view(ranges), {}, (k++) * kScanPeriod);  // scan 5: only 1 hit of 3
  EXPECT_TRUE(tracker.tracks().empty());
}

TEST(ObstacleTracker, WallsAndLongSegmentsAreNotTracked) {
  World world;
  world.mount = {};
  world.walls = {{1.0, -3.0, 1.0, 3.0}, {2.0, 2.0, 2.9, 2.0}};  // a wall and a 0.9 m bench
  ObstacleTracker tracker(TrackerSettings{});
  for (int k = 0; k < 10; ++k) {
    const std::vector<float> ranges = world.scan({});
    tracker.update(world.view(ranges), {}, k * kScanPeriod);
  }
  EXPECT_GE(tracker.stats().clusters, 1);
  EXPECT_EQ(tracker.stats().small_clusters, 0);
  EXPECT_TRUE(tracker.tracks().empty());
}

TEST(ObstacleTracker, CapacityIsBoundedAndTheNearestClustersAreKept) {
  World world;
  world.mount = {};
  // 80 posts 1.5-7.5 m away, 0.056 rad apart, each 0.04 rad wide (~9 returns, no overlap).
  for (int i = 0; i < 80; ++i) {
    const double a = -2.2 + 4.4 * i / 79.0;
    const double r = 1.5 + 6.0 * ((i * 37) % 80) / 80.0;
    world.discs.push_back({r * std::cos(a), r * std::sin(a), 0.02 * r, 0.0, 0.0});
  }
  ObstacleTracker tracker(TrackerSettings{});
  for (int k = 0; k < 5; ++k) {
    const std::vector<float> ranges = world.scan({});
    tracker.update(world.view(ranges), {}, k * kScanPeriod);
  }
  EXPECT_EQ(tracker.clusters().size(), static_cast<std::size_t>(kMaxClusters));
  EXPECT_EQ(tracker.stats().small_clusters, 80);
  EXPECT_EQ(tracker.stats().dropped_clusters, 80 - kMaxClusters);
  EXPECT_EQ(tracker.tracks().size(), static_cast<std::size_t>(kMaxTracks));
  // Every kept cluster is at least as near as every post that was left out.
  double farthest_kept = 0.0;
  for (const Cluster& c : tracker.clusters())
    farthest_kept = std::max(farthest_kept, std::hypot(c.x, c.y));
  int nearer_than_farthest = 0;
  for (const sim::Circle& d : world.discs)
    nearer_than_farthest += std::hypot(d.x, d.y) < farthest_kept - 0.1;
  EXPECT_LE(nearer_than_farthest, kMaxClusters);
}

TEST(ObstacleTracker, MalformedInputGivesNoTracksAndNoCrash) {
  ObstacleTracker tracker(TrackerSettings{});
  World world;
  world.mount = {};
  world.discs = {{2.0, 0.0, 0.2, 0.0, 0.0}};
  const std::vector<float> good = world.scan({});
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  auto prime = [&] {
    tracker.reset();
    for (int k = 0; k < 5; ++k) tracker.update(world.view(good), {}, k * kScanPeriod);
    ASSERT_EQ(tracker.tracks().size(), 1u);
  };
  prime();
  ScanView v = world.view(good);
  v.angle_increment = 0.0;
  EXPECT_EQ(tracker.update(v, {}, 1.0), TrackerStatus::InvalidInput);
  EXPECT_TRUE(tracker.tracks().empty());
  for (double bad : {static_cast<double>(nan), static_cast<double>(inf)}) {
    prime();
    v = world.view(good);
    v.angle_min = bad;
    EXPECT_EQ(tracker.update(v, {}, 1.0), TrackerStatus::InvalidInput);
    EXPECT_TRUE(tracker.tracks().empty());
    prime();
    EXPECT_EQ(tracker.update(world.view(good), {bad, 0.0, 0.0}, 1.0), TrackerStatus::InvalidInput);
    EXPECT_TRUE(tracker.tracks().empty());
    prime();
    EXPECT_EQ(tracker.update(world.view(good), {}, bad), TrackerStatus::InvalidInput);
    EXPECT_TRUE(tracker.tracks().empty());
    prime();
    v = world.view(good);
    v.sensor_pose.yaw = bad;
    EXPECT_EQ(tracker.update(v, {}, 1.0), TrackerStatus::InvalidInput);
    EXPECT_TRUE(tracker.tracks().empty());
  }
  const std::vector<float> empty;
  EXPECT_EQ(tracker.update(world.view(empty), {}, 2.0), TrackerStatus::InvalidInput);
  // Garbage ranges are no returns: a valid scan without any cluster.
  tracker.reset();
  std::vector<float> garbage(1081);
  std::mt19937 rng(3);
  for (float& r : garbage) {
    const int kind = static_cast<int>(rng() % 4);
    r = kind == 0 ? nan : kind == 1 ? -inf : kind == 2 ? -1.0f : inf;
  }
  for (int k = 0; k < 10; ++k) {
    EXPECT_EQ(tracker.update(world.view(garbage), {}, k * kScanPeriod), TrackerStatus::Updated);
  }
  EXPECT_TRUE(tracker.tracks().empty());
  EXPECT_EQ(tracker.stats().clusters, 0);
  // Rows of a scan the tracker rejected get no velocity (and bad beam indices are harmless).
  ObstacleSet rows;
  rows.push({1.0, 0.0, 0.02, 5.0, 5.0});
  const std::array<int, 1> beams{-7};
  tracker.annotate(rows, beams);
  EXPECT_EQ(rows.items[0].vx, 0.0);
  tracker.annotate(rows, {});
  EXPECT_EQ(rows.items[0].vy, 0.0);
}

TEST(ObstacleTracker, TimeGoingBackwardsOrJumpingRestartsAndARepeatedScanChangesNothing) {
  World world;
  world.mount = {};
  world.discs = {{2.0, 0.0, 0.2, 0.0, 0.0}};
  const std::vector<float> ranges = world.scan({});
  ObstacleTracker tracker(TrackerSettings{});
  for (int k = 0; k < 5; ++k) tracker.update(world.view(ranges), {}, k * kScanPeriod);
  ASSERT_TRUE(tracker.tracks()[0].confirmed);
  const std::uint32_t id = tracker.tracks()[0].id;
  EXPECT_EQ(tracker.update(world.view(ranges), {}, 4 * kScanPeriod), TrackerStatus::Repeated);
  EXPECT_EQ(tracker.tracks()[0].age, 5);
  EXPECT_EQ(tracker.update(world.view(ranges), {}, 0.0), TrackerStatus::Restarted);
  ASSERT_EQ(tracker.tracks().size(), 1u);
  EXPECT_NE(tracker.tracks()[0].id, id);
  EXPECT_FALSE(tracker.tracks()[0].confirmed);
  EXPECT_EQ(tracker.update(world.view(ranges), {}, 10.0), TrackerStatus::Restarted);
}

TEST(ObstacleTracker, SettingsAreValidatedWithMessagesNamingFieldValueAndRule) {
  TrackerSettings s;
  s.confirm_hits = 6;
  EXPECT_THAT(
      validation_errors(s),
      testing::Contains(HasSubstr("confirm_hits = 6 is invalid: must be <= confirm_window")));
  s = {};
  s.gate = std::numeric_limits<double>::quiet_NaN();
  s.measurement_noise = -0.1;
  const auto errors = validation_errors(s);
  ASSERT_EQ(errors.size(), 2u);
  EXPECT_THAT(errors[0], HasSubstr("gate = nan m is invalid: must be finite"));
  EXPECT_THAT(errors[1], HasSubstr("measurement_noise = -0.1 m is invalid: must be >= 0.001 m"));
  try {
    ObstacleTracker tracker(s);
    FAIL() << "accepted invalid settings";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("gate = nan m"));
    EXPECT_THAT(e.what(), HasSubstr("measurement_noise = -0.1 m"));
  }
  EXPECT_TRUE(validation_errors(TrackerSettings{}).empty());
}

TEST(ObstacleTracker, EveryControllerParamsTrackFieldWithinItsRangeGivesValidSettings) {
  // The server validates ControllerParams' table; a value it accepts must not make the
  // tracker throw at run time.
  int fields = 0;
  for (const ParamField& f : param_fields()) {
    if (std::string(f.name).rfind("track_", 0) != 0) continue;
    ++fields;
    for (double value : {f.min, f.max}) {
      ControllerParams p;
      f.set(p, value);
      if (std::string(f.name) == "track_confirm_hits") p.track_confirm_window = 32;
      if (std::string(f.name) == "track_confirm_window") p.track_confirm_hits = 1;
      ASSERT_TRUE(validation_errors(p).empty()) << f.name << " = " << value;
      EXPECT_TRUE(validation_errors(tracker_settings(p)).empty()) << f.name << " = " << value;
    }
  }
  EXPECT_EQ(fields, 12);
  ControllerParams p;
  p.track_confirm_hits = 6;
  EXPECT_THAT(validation_errors(p),
              testing::Contains(HasSubstr("track_confirm_hits = 6 is invalid: must be <= "
                                          "track_confirm_window = 5")));
}

TEST(ObstacleTracker, UpdateAndAnnotateNeverAllocate) {
  World world;
  world.walls = room();
  for (int i = 0; i < 40; ++i)
    world.discs.push_back({1.0 + 0.15 * i, -3.0 + 0.15 * i, 0.05, 0.3, 0.1});
  ObstacleTracker tracker(TrackerSettings{});
  std::vector<std::vector<float>> scans;
  Pose2 robot{};
  for (int k = 0; k < 60; ++k) {
    scans.push_back(world.scan(robot));
    world.advance(kScanPeriod);
  }
  RowBeams beams;
  const long before = safenav::testing::g_allocations.load();
  for (int k = 0; k < 60; ++k) {
    robot.x = 0.01 * k;
    const ScanView view = world.view(scans[static_cast<std::size_t>(k)]);
    tracker.update(view, robot, k * kScanPeriod);
    ObstacleSet rows = extract_obstacles(view, {32, 4.0, 0.02}, &beams);
    tracker.annotate(rows, beams);
  }
  EXPECT_EQ(safenav::testing::g_allocations.load(), before);
  EXPECT_GT(tracker.stats().small_clusters, 0);
}

TEST(ExtrapolatePose, MatchesAFineEulerIntegrationForwardAndBackward) {
  for (const Twist2 v :
       {Twist2{0.7, 0.0}, Twist2{0.5, 0.8}, Twist2{-0.3, -1.2}, Twist2{0.0, 1.0}}) {
    for (double dt : {0.03, -0.05, 0.5}) {
      const Pose2 start{1.0, -2.0, 2.9};
      Pose2 p = start;
      const int n = 200000;
      const double h = dt / n;
      for (int i = 0; i < n; ++i) {
        p.x += v.v * std::cos(p.yaw) * h;
        p.y += v.v * std::sin(p.yaw) * h;
        p.yaw += v.omega * h;
      }
      const Pose2 e = extrapolate_pose(start, v, dt);
      EXPECT_NEAR(e.x, p.x, 1e-5);
      EXPECT_NEAR(e.y, p.y, 1e-5);
      EXPECT_NEAR(safenav::wrap_angle(e.yaw - p.yaw), 0.0, 1e-9);
    }
  }
}

TEST(ObstacleTracker, TrackedWalkerIsAtLeastAsSafeAsStaticPointsInClosedLoop) {
  // A representative subset of safenav_walking_person (docs/controller.md §9): a person at
  // 0.75 m/s crosses the robot's path, 26 crossing times and sides. With the robot's own
  // tracker no run may lose clearance while the robot drives (the static-point controller
  // does in 12 of 26), and no more runs may lose it at all than without velocities.
  int below_static = 0, below_tracked = 0, moving_tracked = 0, runs = 0;
  for (double cross_time = 3.0; cross_time <= 9.0; cross_time += 0.5) {
    for (double side : {-1.0, 1.0}) {
      for (int track : {0, 1}) {
        sim::Episode ep;
        ep.start = {0, 0, 0};
        ep.goal = {8, 0, 0};
        ep.time_limit = 40.0;
        ep.params.track_obstacles = track;
        ep.circles = {{4.0, -side * 0.75 * cross_time, 0.25, 0.0, side * 0.75}};
        const sim::EpisodeResult r = sim::run_episode(ep);
        EXPECT_TRUE(r.reached) << "cross_time " << cross_time << " side " << side;
        EXPECT_EQ(r.failed_steps, 0);
        (track ? below_tracked : below_static) += r.violated;
        if (track) {
          // Lost while the robot's own motion closes the gap (a person walking into a robot
          // that drives away from it, out of the laser's blind spot, does not count).
          moving_tracked +=
              r.min_clearance_approaching < ep.params.z_safe - sim::kClearanceTolerance;
        }
      }
      ++runs;
    }
  }
  EXPECT_EQ(runs, 26);
  EXPECT_EQ(moving_tracked, 0);
  EXPECT_LE(below_tracked, below_static);
  EXPECT_GT(below_static, 0);  // the scenario is hard enough to show a difference
}
