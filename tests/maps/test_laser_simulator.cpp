// LaserSimulator against a brute-force ray/cell-square intersection, Hokuyo geometry from the
// SCIP 2.0 parameters (docs/design devices.md §2.6-2.7), people, noise statistics and errors.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <numbers>
#include <random>

#include "maps/default_map.hpp"
#include "maps/laser_random.hpp"
#include "maps/laser_simulator.hpp"
#include "test_support.hpp"

namespace safenav::maps {
namespace {

using testing::HasSubstr;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPi = std::numbers::pi;

/// Nearest intersection [m] of a map-frame ray with any blocking cell square, by testing every
/// cell: the ray is moved into the grid frame (origin, yaw) and clipped against each square.
double brute_force_range(const OccupancyMap& map, double x, double y, double angle,
                         double max_range, bool unknown_blocks = true) {
  const Pose2 o = map.origin();
  const double res = map.resolution();
  const double c = std::cos(o.yaw), s = std::sin(o.yaw);
  const double gx = (c * (x - o.x) + s * (y - o.y)) / res;
  const double gy = (-s * (x - o.x) + c * (y - o.y)) / res;
  const double ux = std::cos(angle - o.yaw), uy = std::sin(angle - o.yaw);
  double best = kInf;
  for (int r = 0; r < map.height(); ++r) {
    for (int col = 0; col < map.width(); ++col) {
      const CellState st = map.at(col, r);
      if (!(st == CellState::Occupied || (unknown_blocks && st == CellState::Unknown))) continue;
      double t0 = 0.0, t1 = kInf;
      bool hit = true;
      for (const auto& [p, u, lo] : {std::tuple{gx, ux, col}, std::tuple{gy, uy, r}}) {
        if (u == 0.0) {
          hit = hit && p >= lo && p <= lo + 1;
          continue;
        }
        double a = (lo - p) / u, b = (lo + 1 - p) / u;
        if (a > b) std::swap(a, b);
        t0 = std::max(t0, a);
        t1 = std::min(t1, b);
      }
      if (hit && t0 <= t1) best = std::min(best, t0 * res);
    }
  }
  return best <= max_range ? best : kInf;
}

Point2 random_free_point(const OccupancyMap& map, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (;;) {
    const double gx = u(rng) * map.width(), gy = u(rng) * map.height();
    const int c = static_cast<int>(gx), r = static_cast<int>(gy);
    if (map.at(c, r) == CellState::Free) {
      const Pose2 o = map.origin();
      const double res = map.resolution();
      return {o.x + res * (std::cos(o.yaw) * gx - std::sin(o.yaw) * gy),
              o.y + res * (std::sin(o.yaw) * gx + std::cos(o.yaw) * gy)};
    }
  }
}

TEST(LaserSimulator, CastMatchesBruteForceOnRandomMaps) {
  for (unsigned seed = 1; seed <= 6; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937 rng(seed);
    const Pose2 origin{-1.5, 0.7, seed % 2 == 0 ? 0.4 : 0.0};
    const OccupancyMap map = test::random_map(rng, 45, 31, 0.1, origin, 25);
    const LaserSimulator sim(map, LaserGeometry::utm_30lx(), {0.0, 0.0}, seed);
    std::uniform_real_distribution<double> angle(-kPi, kPi);
    for (int k = 0; k < 300; ++k) {
      const Point2 p = random_free_point(map, rng);
      const double a = angle(rng);
      const double want = brute_force_range(map, p.x, p.y, a, 3.0);
      const double got = sim.cast(p.x, p.y, a, 3.0);
      if (std::isinf(want)) {
        EXPECT_TRUE(std::isinf(got)) << "from " << p.x << "," << p.y << " angle " << a;
      } else {
        EXPECT_NEAR(got, want, 1e-9) << "from " << p.x << "," << p.y << " angle " << a;
      }
    }
  }
}

TEST(LaserSimulator, ScanMatchesBruteForceForEveryBeam) {
  std::mt19937 rng(11);
  const OccupancyMap map = test::random_map(rng, 60, 40, 0.05, {0.0, 0.0, 0.0}, 30);
  const LaserGeometry geometry = LaserGeometry::urg_04lx();
  LaserSimulator sim(map, geometry, {0.0, 0.0}, 3);
  std::vector<float> ranges(static_cast<std::size_t>(geometry.beams()));
  for (int k = 0; k < 5; ++k) {
    const Point2 p = random_free_point(map, rng);
    const Pose2 pose{p.x, p.y, std::uniform_real_distribution<double>(-kPi, kPi)(rng)};
    sim.scan(pose, {}, ranges);
    for (int i = 0; i < geometry.beams(); ++i) {
      // Beam i is step first_step + i at (step - front) * 2 pi / ARES (SCIP 2.0 geometry).
      const double a = pose.yaw + (geometry.first_step + i - geometry.front_step) * 2 * kPi / 1024;
      double want = brute_force_range(map, pose.x, pose.y, a, geometry.range_max);
      if (want < geometry.range_min) want = kInf;
      if (std::isinf(want)) {
        EXPECT_TRUE(std::isinf(ranges[static_cast<std::size_t>(i)])) << "beam " << i;
      } else {
        EXPECT_NEAR(ranges[static_cast<std::size_t>(i)], want, 1e-5) << "beam " << i;
      }
    }
  }
}

TEST(LaserSimulator, UnknownCellsBlockUnlessToldOtherwise) {
  std::vector<CellState> cells(20 * 5, CellState::Free);
  for (int r = 0; r < 5; ++r) cells[static_cast<std::size_t>(r) * 20 + 10] = CellState::Unknown;
  for (int r = 0; r < 5; ++r) cells[static_cast<std::size_t>(r) * 20 + 15] = CellState::Occupied;
  const OccupancyMap map = OccupancyMap::from_cells(cells, 20, 5, 0.1);
  const LaserSimulator blocking(map, LaserGeometry::ust_10lx(), {0.0, 0.0}, 1);
  const LaserSimulator seeing(map, LaserGeometry::ust_10lx(), {0.0, 0.0}, 1, UnknownPolicy::Free);
  EXPECT_NEAR(blocking.cast(0.05, 0.25, 0.0, 10.0), 0.95, 1e-9);
  EXPECT_NEAR(seeing.cast(0.05, 0.25, 0.0, 10.0), 1.45, 1e-9);
  // Beams that leave the map see nothing.
  EXPECT_TRUE(std::isinf(blocking.cast(0.05, 0.25, kPi, 10.0)));
}

TEST(LaserGeometry, ModelsMatchTheScipParameters) {
  // devices.md §2.7: AMIN/AMAX/AFRT/ARES, DMIN/DMAX [mm], SCAN [rpm].
  struct Expected {
    LaserGeometry g;
    int amin, amax, afrt, ares;
    double dmin_mm, dmax_mm, rpm, fov_deg;
  };
  const Expected models[] = {
      {LaserGeometry::urg_04lx(), 44, 725, 384, 1024, 20, 5600, 600, 239.77},
      {LaserGeometry::utm_30lx(), 0, 1080, 540, 1440, 23, 60000, 2400, 270.25},
      {LaserGeometry::ust_10lx(), 0, 1080, 540, 1440, 20, 30000, 2400, 270.25},
  };
  for (const Expected& m : models) {
    SCOPED_TRACE(m.g.model);
    EXPECT_NO_THROW(m.g.validate());
    EXPECT_EQ(m.g.beams(), m.amax - m.amin + 1);
    EXPECT_DOUBLE_EQ(m.g.angle_of(m.afrt), 0.0);
    EXPECT_NEAR(m.g.angle_of(m.amin), (m.amin - m.afrt) * 2 * kPi / m.ares, 1e-12);
    EXPECT_NEAR(m.g.angle_of(m.amax), (m.amax - m.afrt) * 2 * kPi / m.ares, 1e-12);
    EXPECT_NEAR(m.g.angle_increment(), 2 * kPi / m.ares, 1e-15);
    // Field of view including one step's width, as the spec tables quote it.
    EXPECT_NEAR(m.g.beams() * 360.0 / m.ares, m.fov_deg, 0.01);
    EXPECT_DOUBLE_EQ(m.g.range_min, m.dmin_mm / 1000.0);
    EXPECT_DOUBLE_EQ(m.g.range_max, m.dmax_mm / 1000.0);
    EXPECT_DOUBLE_EQ(m.g.scan_period, 60.0 / m.rpm);
    EXPECT_DOUBLE_EQ(m.g.time_increment(), 60.0 / (m.rpm * m.ares));
  }
  // UTM-30LX: 1081 beams from -135 deg to +135 deg in 0.25 deg steps.
  const LaserGeometry utm = LaserGeometry::utm_30lx();
  EXPECT_EQ(utm.beams(), 1081);
  EXPECT_NEAR(utm.angle_min(), -135.0 * kPi / 180.0, 1e-12);
}

OccupancyMap empty_map(int cells = 400, double res = 0.05) {
  return OccupancyMap::from_cells(
      std::vector<CellState>(static_cast<std::size_t>(cells) * cells, CellState::Free), cells,
      cells, res, {-10.0, -10.0, 0.0});
}

TEST(LaserSimulator, PeopleAppearInTheScanAndMoveDuringIt) {
  const OccupancyMap map = empty_map();
  const LaserGeometry g = LaserGeometry::utm_30lx();
  LaserSimulator sim(map, g, {0.0, 0.0}, 1);
  std::vector<float> ranges(static_cast<std::size_t>(g.beams()));
  // A person 3 m ahead (radius 0.25): the front beam reads 2.75 m.
  const MovingCircle still{3.0, 0.0, 0.25, 0.0, 0.0};
  sim.scan({0.0, 0.0, 0.0}, std::span(&still, 1), ranges);
  const std::size_t front = static_cast<std::size_t>(g.front_step - g.first_step);
  EXPECT_NEAR(ranges[front], 2.75, 1e-5);
  // Beams whose line misses the circle by more than its radius see nothing (empty map).
  const std::size_t side = front + 40;  // 10 deg left: passes 3 sin(10 deg) = 0.52 m > 0.25 m
  EXPECT_TRUE(std::isinf(ranges[side]));
  // Moving at 4 m/s along +y: when the front beam fires (front * dt after the first step) the
  // person has moved 4 * tau; the beam hits the circle at x = 3 - sqrt(0.25^2 - (4 tau)^2).
  const MovingCircle walking{3.0, 0.0, 0.25, 0.0, 4.0};
  sim.scan({0.0, 0.0, 0.0}, std::span(&walking, 1), ranges);
  const double tau = static_cast<double>(front) * g.scan_period / g.steps_per_revolution;
  const double dy = 4.0 * tau;
  ASSERT_LT(dy, 0.25);
  EXPECT_NEAR(ranges[front], 3.0 - std::sqrt(0.25 * 0.25 - dy * dy), 1e-5);
  // A person behind a wall is hidden by it.
  std::vector<CellState> cells(400 * 400, CellState::Free);
  for (int r = 0; r < 400; ++r)
    cells[static_cast<std::size_t>(r) * 400 + 240] = CellState::Occupied;
  const OccupancyMap walled = OccupancyMap::from_cells(cells, 400, 400, 0.05, {-10.0, -10.0, 0.0});
  LaserSimulator behind(walled, g, {0.0, 0.0}, 1);
  behind.scan({0.0, 0.0, 0.0}, std::span(&still, 1), ranges);
  EXPECT_NEAR(ranges[front], 2.0, 1e-5);  // wall cell 240 starts at x = -10 + 240 * 0.05 = 2.0
}

TEST(LaserSimulator, NoiseHasTheRequestedStatisticsAndIsSeeded) {
  const OccupancyMap map = empty_map();
  const LaserGeometry g = LaserGeometry::utm_30lx();
  // A circle of radius 1 centred 4 m ahead: the front beam's true range is 3 m.
  const MovingCircle target{4.0, 0.0, 1.0, 0.0, 0.0};
  const double sigma = 0.03;
  LaserSimulator sim(map, g, {sigma, 0.0}, 42);
  std::vector<float> ranges(static_cast<std::size_t>(g.beams()));
  const std::size_t front = static_cast<std::size_t>(g.front_step - g.first_step);
  const int n = 4000;
  double sum = 0.0, sum2 = 0.0;
  for (int k = 0; k < n; ++k) {
    sim.scan({0.0, 0.0, 0.0}, std::span(&target, 1), ranges);
    const double e = ranges[front] - 3.0;
    sum += e;
    sum2 += e * e;
  }
  const double mean = sum / n;
  const double stddev = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 4.0 * sigma / std::sqrt(n));  // 4-sigma band of the sample mean
  EXPECT_NEAR(stddev, sigma, 4.0 * sigma / std::sqrt(2.0 * n));

  // Dropouts: fraction of missing front returns within a 4-sigma binomial band.
  const double p = 0.2;
  LaserSimulator lossy(map, g, {0.0, p}, 7);
  int dropped = 0;
  for (int k = 0; k < n; ++k) {
    lossy.scan({0.0, 0.0, 0.0}, std::span(&target, 1), ranges);
    dropped += std::isinf(ranges[front]);
  }
  EXPECT_NEAR(static_cast<double>(dropped) / n, p, 4.0 * std::sqrt(p * (1 - p) / n));

  // Same seed, same scans; another seed, other scans.
  LaserSimulator a(map, g, {sigma, 0.1}, 5), b(map, g, {sigma, 0.1}, 5), c(map, g, {sigma, 0.1}, 6);
  std::vector<float> ra(ranges.size()), rb(ranges.size()), rc(ranges.size());
  a.scan({0.0, 0.0, 0.0}, std::span(&target, 1), ra);
  b.scan({0.0, 0.0, 0.0}, std::span(&target, 1), rb);
  c.scan({0.0, 0.0, 0.0}, std::span(&target, 1), rc);
  EXPECT_EQ(ra, rb);
  EXPECT_NE(ra, rc);
}

TEST(LaserSimulator, RangeLimitsGiveInfinity) {
  std::vector<CellState> cells(200 * 10, CellState::Free);
  for (int r = 0; r < 10; ++r) cells[static_cast<std::size_t>(r) * 200 + 150] = CellState::Occupied;
  const OccupancyMap map = OccupancyMap::from_cells(cells, 200, 10, 0.05);
  const LaserGeometry g = LaserGeometry::urg_04lx();  // 5.6 m
  LaserSimulator sim(map, g, {0.0, 0.0}, 1);
  std::vector<float> ranges(static_cast<std::size_t>(g.beams()));
  const std::size_t front = static_cast<std::size_t>(g.front_step - g.first_step);
  sim.scan({0.5, 0.25, 0.0}, {}, ranges);  // wall 7.0 m ahead: beyond 5.6 m
  EXPECT_TRUE(std::isinf(ranges[front]));
  sim.scan({2.0, 0.25, 0.0}, {}, ranges);  // 5.5 m: inside
  EXPECT_NEAR(ranges[front], 5.5, 1e-5);
  sim.scan({7.51, 0.25, 0.0}, {}, ranges);  // inside the wall cell: 0 m < range_min
  EXPECT_TRUE(std::isinf(ranges[front]));
  sim.scan({NAN, 0.25, 0.0}, {}, ranges);
  for (float r : ranges) EXPECT_TRUE(std::isinf(r));
}

TEST(LaserSimulator, RejectsBadArguments) {
  const OccupancyMap map = empty_map(20);
  LaserSimulator sim(map, LaserGeometry::utm_30lx(), {}, 1);
  std::vector<float> wrong(10);
  try {
    sim.scan({}, {}, wrong);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("1081"));
  }
  try {
    LaserSimulator bad(map, LaserGeometry::utm_30lx(), {-0.1, 0.0}, 1);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("range_stddev = -0.1"));
  }
  try {
    sim.set_noise({0.01, 1.5});
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("dropout_probability = 1.5"));
  }
  LaserGeometry g = LaserGeometry::utm_30lx();
  g.range_max = NAN;
  try {
    LaserSimulator bad(map, g, {}, 1);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("range_max"));
  }
  g = LaserGeometry::utm_30lx();
  g.last_step = -3;
  EXPECT_THROW(g.validate(), std::invalid_argument);
}

/// Entry distance [cells] of a grid-frame ray into the first blocking cell, by walking the grid
/// cell by cell; each boundary crossing is computed directly from its boundary index (no
/// incremental sums, no distance field). +infinity if the ray leaves the map or passes t_max.
double dda_entry(const OccupancyMap& map, bool unknown_blocks, double gx, double gy, double ux,
                 double uy, double t_max) {
  const double n[2] = {static_cast<double>(map.width()), static_cast<double>(map.height())};
  const double p[2] = {gx, gy};
  const double u[2] = {ux, uy};
  double t0 = 0.0, t1 = t_max;
  for (int a = 0; a < 2; ++a) {
    if (u[a] == 0.0) {
      if (p[a] < 0.0 || p[a] >= n[a]) return kInf;
      continue;
    }
    const double lo = -p[a] / u[a], hi = (n[a] - p[a]) / u[a];
    t0 = std::max(t0, std::min(lo, hi));
    t1 = std::min(t1, std::max(lo, hi));
  }
  if (t0 > t1) return kInf;
  int cell[2];
  for (int a = 0; a < 2; ++a) {
    const int limit = static_cast<int>(n[a]) - 1;
    cell[a] = std::clamp(static_cast<int>(std::floor(p[a] + t0 * u[a])), 0, limit);
  }
  double entry = t0;
  for (;;) {
    const CellState st = map.at(cell[0], cell[1]);
    if (st == CellState::Occupied || (unknown_blocks && st == CellState::Unknown)) return entry;
    double next[2];
    for (int a = 0; a < 2; ++a) {
      next[a] = u[a] == 0.0 ? kInf : ((u[a] > 0.0 ? cell[a] + 1 : cell[a]) - p[a]) / u[a];
    }
    const int a = next[0] < next[1] ? 0 : 1;
    cell[a] += u[a] > 0.0 ? 1 : -1;
    entry = next[a];
    if (entry > t1 || cell[a] < 0 || cell[a] >= static_cast<int>(n[a])) return kInf;
  }
}

/// The tracers this machine runs (the scalar one always; AVX-512 where the CPU has it).
std::vector<LaserSimulator::Tracer> tracers(const LaserSimulator& sim) {
  std::vector<LaserSimulator::Tracer> all{LaserSimulator::Tracer::Scalar};
  if (sim.avx512_available()) all.push_back(LaserSimulator::Tracer::Avx512);
  return all;
}

/// Every beam of many seeded random poses (a tenth of them outside the map) on real maps, with
/// noise off, against the DDA oracle: scan() to float rounding with each tracer, cast() to 1e-9 m.
TEST(LaserSimulator, EveryBeamMatchesACellByCellWalkOnRealMaps) {
  // The depot (no unknown cells), Willow (walls in the unknown band) and the warehouse (shelves
  // drawn unknown): the two policies see different walls on the last two.
  const std::filesystem::path maps[] = {
      default_map_yaml(), test::test_map("willow_garage_2010/willow-2010-02-18-0.10.yaml"),
      test::test_map("nav2_warehouse/warehouse.yaml")};
  for (const std::filesystem::path& path : maps) {
    const std::string name = path.filename().string();
    ASSERT_TRUE(std::filesystem::exists(path)) << "missing test map " << path;
    const OccupancyMap map = OccupancyMap::load(path);
    for (const UnknownPolicy policy : {UnknownPolicy::Blocking, UnknownPolicy::Free}) {
      const bool unknown_blocks = policy == UnknownPolicy::Blocking;
      const unsigned seed = 1000u + static_cast<unsigned>(unknown_blocks);
      SCOPED_TRACE(std::string(name) + (unknown_blocks ? " unknown blocks" : " unknown free") +
                   ", seed " + std::to_string(seed));
      const LaserGeometry g = LaserGeometry::utm_30lx();
      LaserSimulator sim(map, g, {0.0, 0.0}, seed, policy);
      for (const LaserSimulator::Tracer tracer : tracers(sim)) {
        sim.set_tracer(tracer);
        SCOPED_TRACE(tracer == LaserSimulator::Tracer::Scalar ? "scalar tracer" : "AVX-512 tracer");
        std::vector<float> ranges(static_cast<std::size_t>(g.beams()));
        std::mt19937 rng(seed);
        std::uniform_real_distribution<double> unit(0.0, 1.0);
        const Pose2 o = map.origin();
        const double res = map.resolution();
        int mismatches = 0;
        for (int k = 0; k < 12 && mismatches < 10; ++k) {
          Point2 p;
          if (k % 10 == 9) {  // outside the map: beams enter it from its edge
            const double gx = -0.2 * map.width(), gy = unit(rng) * map.height();
            p = {o.x + res * (std::cos(o.yaw) * gx - std::sin(o.yaw) * gy),
                 o.y + res * (std::sin(o.yaw) * gx + std::cos(o.yaw) * gy)};
          } else {
            p = random_free_point(map, rng);
          }
          const Pose2 pose{p.x, p.y, (2.0 * unit(rng) - 1.0) * kPi};
          sim.scan(pose, {}, ranges);
          // The oracle's own map-to-grid transform.
          const double gx = (std::cos(o.yaw) * (p.x - o.x) + std::sin(o.yaw) * (p.y - o.y)) / res;
          const double gy = (-std::sin(o.yaw) * (p.x - o.x) + std::cos(o.yaw) * (p.y - o.y)) / res;
          for (int i = 0; i < g.beams() && mismatches < 10; ++i) {
            const double a = pose.yaw + (g.first_step + i - g.front_step) * 2.0 * kPi / 1440.0;
            const double t = dda_entry(map, unknown_blocks, gx, gy, std::cos(a - o.yaw),
                                       std::sin(a - o.yaw), g.range_max / res);
            const double want = t * res;
            const float got = ranges[static_cast<std::size_t>(i)];
            const bool valid = want >= g.range_min && want <= g.range_max;
            const double cast = sim.cast(p.x, p.y, a, g.range_max);
            const bool scan_ok =
                valid ? std::abs(got - want) <= 1e-6 * std::max(1.0, want) : std::isinf(got);
            const bool cast_ok = std::isinf(want) ? std::isinf(cast) : std::abs(cast - want) < 1e-9;
            if (!scan_ok || !cast_ok) {
              ++mismatches;
              ADD_FAILURE() << "pose " << pose.x << ", " << pose.y << ", " << pose.yaw << " beam "
                            << i << ": oracle " << want << " m, scan " << got << " m, cast " << cast
                            << " m";
            }
          }
        }
      }
    }
  }
}

TEST(LaserRandom, XoshiroIsSeededAndUniform) {
  Xoshiro256pp a(7), b(7), c(8);
  bool differs = false;
  for (int k = 0; k < 100; ++k) {
    const std::uint64_t x = a();
    EXPECT_EQ(x, b());
    differs = differs || x != c();
  }
  EXPECT_TRUE(differs);
  a.reseed(7);
  b.reseed(7);
  EXPECT_EQ(a(), b());
  // Uniform [0, 1): mean 1/2 and variance 1/12 within 5 standard errors of n samples.
  const int n = 200000;
  double sum = 0.0, sum2 = 0.0, lo = 1.0, hi = 0.0;
  for (int k = 0; k < n; ++k) {
    const double u = a.uniform();
    const double v = a.uniform_positive();
    ASSERT_TRUE(u >= 0.0 && u < 1.0) << u;
    ASSERT_TRUE(v > 0.0 && v <= 1.0) << v;
    sum += u;
    sum2 += u * u;
    lo = std::min(lo, u);
    hi = std::max(hi, u);
  }
  const double mean = sum / n, var = sum2 / n - mean * mean;
  EXPECT_NEAR(mean, 0.5, 5.0 * std::sqrt(1.0 / 12.0 / n));
  EXPECT_NEAR(var, 1.0 / 12.0, 5.0 * std::sqrt(1.0 / 180.0 / n));  // Var((U - 1/2)^2) = 1/180
  EXPECT_LT(lo, 1e-3);
  EXPECT_GT(hi, 1.0 - 1e-3);
}

/// The ziggurat sampler against the normal law: moments, tail fractions and a chi-square over
/// bins, all with bands derived from the sample size (5 standard errors; seed printed).
TEST(LaserRandom, ZigguratSamplesTheStandardNormal) {
  const std::uint64_t seed = 12345;
  SCOPED_TRACE("seed " + std::to_string(seed));
  Xoshiro256pp rng(seed);
  const ZigguratNormal normal;
  const int n = 1000000;
  const double tails[] = {0.5, 1.0, 2.0, 3.0, ZigguratNormal::kTailStart, 4.0};
  int beyond[6] = {};
  constexpr int kBins = 32;  // width 0.25 over [-4, 4)
  int bins[kBins] = {};
  double sum = 0.0, sum2 = 0.0, sum3 = 0.0, sum4 = 0.0;
  for (int k = 0; k < n; ++k) {
    const double z = normal(rng);
    ASSERT_TRUE(std::isfinite(z));
    sum += z;
    sum2 += z * z;
    sum3 += z * z * z;
    sum4 += z * z * z * z;
    for (int j = 0; j < 6; ++j) beyond[j] += std::abs(z) > tails[j];
    const int b = static_cast<int>(std::floor((z + 4.0) / 0.25));
    if (b >= 0 && b < kBins) ++bins[b];
  }
  // Standard errors of the sample moments of N(0, 1): sqrt(Var(Z^k) / n).
  EXPECT_NEAR(sum / n, 0.0, 5.0 * std::sqrt(1.0 / n));
  EXPECT_NEAR(sum2 / n, 1.0, 5.0 * std::sqrt(2.0 / n));
  EXPECT_NEAR(sum3 / n, 0.0, 5.0 * std::sqrt(15.0 / n));
  EXPECT_NEAR(sum4 / n, 3.0, 5.0 * std::sqrt(96.0 / n));
  for (int j = 0; j < 6; ++j) {
    const double p = std::erfc(tails[j] / std::numbers::sqrt2);  // P(|Z| > x)
    EXPECT_NEAR(static_cast<double>(beyond[j]) / n, p, 5.0 * std::sqrt(p * (1.0 - p) / n))
        << "P(|z| > " << tails[j] << ")";
  }
  // Chi-square against the normal CDF; under the null it has mean df and variance 2 df.
  double chi2 = 0.0;
  for (int b = 0; b < kBins; ++b) {
    const double x0 = -4.0 + 0.25 * b, x1 = x0 + 0.25;
    const double p =
        0.5 * (std::erf(x1 / std::numbers::sqrt2) - std::erf(x0 / std::numbers::sqrt2));
    const double expected = p * n;
    chi2 += (bins[b] - expected) * (bins[b] - expected) / expected;
  }
  const double df = kBins - 1;
  EXPECT_LT(chi2, df + 5.0 * std::sqrt(2.0 * df)) << "chi-square over " << kBins << " bins";
}

}  // namespace
}  // namespace safenav::maps
