// The laser's two ray tracers (maps/laser_trace.hpp): the AVX-512 kernel must return the scalar
// kernel's scans bit for bit, the field must never claim more clearance than a cell has, its tiled
// layout must place every block once, and poses far off the map must see nothing of it. Accuracy
// against an independent grid walk is tested for both tracers in test_laser_simulator.cpp.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <numbers>
#include <random>
#include <set>
#include <tuple>

#include "maps/distance_field.hpp"
#include "maps/laser_simulator.hpp"
#include "maps/laser_trace.hpp"
#include "test_support.hpp"

namespace safenav::maps {
namespace {

using Tracer = LaserSimulator::Tracer;
constexpr double kPi = std::numbers::pi;

/// A map of random blocks and unknown patches whose sides are not multiples of the 128-cell
/// pages or the 4-cell blocks, so rays cross partial pages and blocks and the map's edges.
OccupancyMap cluttered_map(int width, int height, unsigned seed, double yaw = 0.4) {
  std::mt19937 rng(seed);
  std::vector<CellState> cells(static_cast<std::size_t>(width) * static_cast<std::size_t>(height),
                               CellState::Free);
  std::uniform_int_distribution<int> col(0, width - 1), row(0, height - 1), side(1, 12);
  for (int k = 0; k < width * height / 400; ++k) {
    const int c0 = col(rng), r0 = row(rng), w = side(rng), h = side(rng);
    const CellState st = k % 4 == 0 ? CellState::Unknown : CellState::Occupied;
    for (int r = r0; r < std::min(height, r0 + h); ++r) {
      for (int c = c0; c < std::min(width, c0 + w); ++c) {
        cells[static_cast<std::size_t>(r) * static_cast<std::size_t>(width) +
              static_cast<std::size_t>(c)] = st;
      }
    }
  }
  return OccupancyMap::from_cells(std::move(cells), width, height, 0.05, {-3.0, 2.0, yaw});
}

/// Scans of the same poses by both tracers, with the same noise seed, compared bit for bit.
void expect_identical_scans(const OccupancyMap& map, unsigned seed) {
  const LaserGeometry g = LaserGeometry::utm_30lx();
  LaserSimulator scalar(map, g, {0.01, 0.02}, seed);
  LaserSimulator vector(map, g, {0.01, 0.02}, seed);
  if (!vector.avx512_available()) GTEST_SKIP() << "this CPU has no AVX-512F/VL";
  scalar.set_tracer(Tracer::Scalar);
  vector.set_tracer(Tracer::Avx512);
  std::vector<float> a(static_cast<std::size_t>(g.beams())), b(a.size());
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const Pose2 o = map.origin();
  const double w = map.width() * map.resolution(), h = map.height() * map.resolution();
  const std::vector<MovingCircle> people{{o.x + 0.3 * w, o.y + 0.4 * h, 0.25, 0.8, -0.3}};
  int differing_scans = 0;
  for (int k = 0; k < 60; ++k) {
    // Poses over and around the map (a quarter beyond its edges), axis-aligned headings too.
    const double u = -0.25 + 1.5 * unit(rng), v = -0.25 + 1.5 * unit(rng);
    const Pose2 pose{o.x + std::cos(o.yaw) * u * w - std::sin(o.yaw) * v * h,
                     o.y + std::sin(o.yaw) * u * w + std::cos(o.yaw) * v * h,
                     k % 5 == 0 ? (k % 4) * kPi / 2 - o.yaw : (2.0 * unit(rng) - 1.0) * kPi};
    scalar.scan(pose, people, a);
    vector.scan(pose, people, b);
    if (std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) != 0) {
      for (std::size_t i = 0; i < a.size(); ++i) {
        if (std::memcmp(&a[i], &b[i], sizeof(float)) != 0) {
          ADD_FAILURE() << "seed " << seed << " pose " << pose.x << ", " << pose.y << ", "
                        << pose.yaw << " beam " << i << ": scalar " << a[i] << " m, AVX-512 "
                        << b[i] << " m";
          break;
        }
      }
      if (++differing_scans >= 3) return;
    }
  }
}

TEST(LaserTracers, Avx512EqualsScalarBitForBitOnClutteredMaps) {
  expect_identical_scans(cluttered_map(301, 203, 7), 7);
  expect_identical_scans(cluttered_map(1000, 77, 8), 8);
}

TEST(LaserTracers, Avx512EqualsScalarBitForBitOnRealMaps) {
  // Willow's shaded SLAM walls, and the maze's one-cell walls (thinner than a 4 x 4 block).
  for (const char* name :
       {"willow_garage_2010/willow-2010-02-18-0.10.yaml", "turtlebot_stage_maze/maze.yaml"}) {
    SCOPED_TRACE(name);
    const std::filesystem::path path = test::test_map(name);
    ASSERT_TRUE(std::filesystem::exists(path)) << "missing test map " << path;
    expect_identical_scans(OccupancyMap::load(path), 11);
  }
}

/// The kernels themselves, on doubles: an arbitrary field (any field is traced by the same rule),
/// fans of rays from origins on, near and off the field, every queued array and every hit
/// compared bit for bit.
TEST(LaserTracers, Avx512KernelsEqualTheScalarKernelsBitForBit) {
  if (!detail::avx512_available()) GTEST_SKIP() << "this CPU has no AVX-512F/VL";
  const int w = 517, h = 389;
  const auto layout = detail::FieldLayout::of(w, h);
  std::vector<std::uint32_t> field(layout.words());
  std::mt19937 rng(5);
  std::uniform_int_distribution<std::uint32_t> bits(0, 0xffffu), classes(0, 0xffu), low(0, 31);
  for (std::uint32_t& word : field) {
    // Sparse blocking cells, any classes, small block minima: every kind of step is taken.
    word = (bits(rng) & bits(rng) & bits(rng) & bits(rng)) | classes(rng) << 16 | low(rng) << 24;
  }
  const detail::TraceField f{field.data(), layout};
  const int beams = 1081;
  std::vector<double> beam_cos(beams), beam_sin(beams);
  for (int i = 0; i < beams; ++i) {
    beam_cos[static_cast<std::size_t>(i)] = std::cos((i - 540) * 2.0 * kPi / 1440.0);
    beam_sin[static_cast<std::size_t>(i)] = std::sin((i - 540) * 2.0 * kPi / 1440.0);
  }
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int k = 0; k < 40; ++k) {
    const double yaw = k % 4 == 0 ? k * kPi / 8 : (2.0 * unit(rng) - 1.0) * kPi;
    const detail::BeamFan fan{(-0.3 + 1.6 * unit(rng)) * w,
                              (-0.3 + 1.6 * unit(rng)) * h,
                              std::cos(yaw),
                              std::sin(yaw),
                              std::cos(0.3),
                              std::sin(0.3),
                              k % 3 == 0 ? 60.0 : 1200.0,
                              beam_cos.data(),
                              beam_sin.data(),
                              beams};
    SCOPED_TRACE("fan " + std::to_string(k));
    std::vector<double> ca(beams), sa(beams), hit(beams), ca2(beams), sa2(beams), hit2(beams);
    detail::RayQueue q(beams), q2(beams);
    detail::queue_rays(layout, fan, ca.data(), sa.data(), hit.data(), q);
    detail::queue_rays_avx512(layout, fan, ca2.data(), sa2.data(), hit2.data(), q2);
    ASSERT_EQ(q.count, q2.count);
    const auto n = static_cast<std::size_t>(q.count);
    const auto same = [](const std::vector<double>& a, const std::vector<double>& b,
                         std::size_t count) {
      return std::memcmp(a.data(), b.data(), count * sizeof(double)) == 0;
    };
    ASSERT_TRUE(same(ca, ca2, beams) && same(sa, sa2, beams));
    ASSERT_TRUE(same(q.t0, q2.t0, n) && same(q.t1, q2.t1, n) && same(q.ux, q2.ux, n) &&
                same(q.uy, q2.uy, n) && same(q.inv_ux, q2.inv_ux, n) &&
                same(q.inv_uy, q2.inv_uy, n));
    ASSERT_EQ(0, std::memcmp(q.out.data(), q2.out.data(), n * sizeof(std::int32_t)));
    detail::trace(f, q, hit.data());
    detail::trace_avx512(f, q, hit2.data());
    int finite = 0;
    for (std::size_t i = 0; i < hit.size(); ++i) {
      ASSERT_EQ(0, std::memcmp(&hit[i], &hit2[i], sizeof(double)))
          << "beam " << i << ": scalar " << hit[i] << ", AVX-512 " << hit2[i] << " cells";
      finite += std::isfinite(hit[i]) ? 1 : 0;
    }
    if (n > 0) {
      EXPECT_GT(finite, 0);  // the fan reached the field and met blocking cells
    }
  }
}

TEST(LaserTracers, FieldLayoutPlacesEveryBlockOnceInsideTheBuffer) {
  for (const auto& [w, h] :
       {std::pair{1, 1}, std::pair{128, 128}, std::pair{129, 260}, std::pair{301, 203}}) {
    const auto layout = detail::FieldLayout::of(w, h);
    std::set<std::size_t> seen;
    for (int r = 0; r < h; ++r) {
      for (int c = 0; c < w; ++c) {
        const std::size_t word = layout.word(c, r);
        ASSERT_LT(word, layout.words()) << w << "x" << h << " cell " << c << "," << r;
        // The cells of a 4 x 4 block share a word, and no other block has it.
        ASSERT_EQ(word, layout.word(c & ~3, r & ~3));
        if (c % 4 == 0 && r % 4 == 0) {
          ASSERT_TRUE(seen.insert(word).second) << w << "x" << h << " cell " << c << "," << r;
        }
        // Cells of one 16 x 16 square share a 64-byte line.
        ASSERT_EQ(word / 16, layout.word(c & ~15, r & ~15) / 16);
      }
    }
  }
}

/// The sphere step's safety rests on step_distance never exceeding a cell's own distance (laser_
/// trace.cpp); and the field must be tight where it can be, or the tracer takes needless steps.
TEST(LaserTracers, FieldStepDistancesAreLowerBoundsOfTheCellDistances) {
  for (const auto& [w, h, seed] : {std::tuple{301, 203, 7u}, std::tuple{130, 67, 9u}}) {
    const OccupancyMap map = cluttered_map(w, h, seed);
    const std::vector<float> exact = distance_to_blocking(map, {true, false});
    const auto layout = detail::FieldLayout::of(w, h);
    const std::vector<std::uint32_t> field = detail::make_field(layout, exact);
    auto cell_distance = [&](int c, int r) {
      return static_cast<int>(std::min(255.0f, std::floor(exact[map.frame().index(c, r)])));
    };
    int walks = 0, spheres = 0;
    for (int r = 0; r < h; ++r) {
      for (int c = 0; c < w; ++c) {
        const int d = cell_distance(c, r);
        const int s = detail::step_distance(field[layout.word(c, r)], c, r);
        ASSERT_EQ(s == 0, d == 0) << "cell " << c << "," << r;
        ASSERT_LE(s, d) << "cell " << c << "," << r;
        // Tight: the block's smallest distance, raised to the sub-block's class floor.
        int block_min = 255, sub_min = 255;
        for (int rr = r & ~3; rr < std::min(h, (r & ~3) + 4); ++rr) {
          for (int cc = c & ~3; cc < std::min(w, (c & ~3) + 4); ++cc) {
            block_min = std::min(block_min, cell_distance(cc, rr));
            if ((rr >> 1) == (r >> 1) && (cc >> 1) == (c >> 1)) {
              sub_min = std::min(sub_min, cell_distance(cc, rr));
            }
          }
        }
        // A walk exactly where the sub-block is within 3 cells of a blocking one.
        ASSERT_EQ(s < detail::kSphereFrom, sub_min < detail::kSphereFrom)
            << "cell " << c << "," << r;
        if (d > 0) {
          const int floor = sub_min >= 6 ? 6 : sub_min >= 4 ? 4 : sub_min >= 3 ? 3 : 1;
          ASSERT_EQ(s, std::max(block_min, floor)) << "cell " << c << "," << r;
        }
        walks += s > 0 && s < detail::kSphereFrom;
        spheres += s >= detail::kSphereFrom;
      }
    }
    EXPECT_GT(walks, 0);
    EXPECT_GT(spheres, 0);
  }
}

TEST(LaserTracers, APoseFarOffTheMapSeesNothingOfIt) {
  const OccupancyMap map = cluttered_map(120, 90, 3, 0.0);
  LaserSimulator sim(map, LaserGeometry::utm_30lx(), {0.0, 0.0}, 1);
  std::vector<float> ranges(static_cast<std::size_t>(sim.geometry().beams()));
  for (const Tracer tracer : {Tracer::Scalar, Tracer::Avx512}) {
    if (tracer == Tracer::Avx512 && !sim.avx512_available()) continue;
    sim.set_tracer(tracer);
    // 61 m left of the map: just beyond the UTM-30LX's 60 m; then absurdly far (grid
    // coordinates overflow to infinity at 1e300 m).
    for (const double x : {-3.0 - 61.0, 1e12, -1e300}) {
      sim.scan({x, 2.0, 0.0}, {}, ranges);
      for (float r : ranges) ASSERT_TRUE(std::isinf(r)) << "x = " << x;
      EXPECT_TRUE(std::isinf(sim.cast(x, 2.0, 0.0, 60.0)));
      EXPECT_TRUE(std::isinf(sim.cast(x, 2.0, 0.0, 1e300)));
    }
    // A person next to a far-away laser is still seen.
    const std::vector<MovingCircle> person{{1e12 + 2.0, 2.0, 0.25, 0.0, 0.0}};
    sim.scan({1e12, 2.0, 0.0}, person, ranges);
    EXPECT_NEAR(ranges[540], 1.75, 1e-3);
  }
}

TEST(LaserTracers, AskingForAnUnavailableTracerIsAnError) {
  const OccupancyMap map = cluttered_map(50, 40, 1);
  LaserSimulator sim(map, LaserGeometry::utm_30lx(), {}, 1);
  EXPECT_EQ(sim.tracer(), sim.avx512_available() ? Tracer::Avx512 : Tracer::Scalar);
  if (sim.avx512_available()) {
    sim.set_tracer(Tracer::Scalar);
    EXPECT_EQ(sim.tracer(), Tracer::Scalar);
  } else {
    EXPECT_THAT([&] { sim.set_tracer(Tracer::Avx512); },
                testing::ThrowsMessage<std::invalid_argument>(testing::HasSubstr("AVX-512")));
  }
}

}  // namespace
}  // namespace safenav::maps
