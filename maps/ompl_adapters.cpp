// OMPL adapters: the free space as a StateValidityChecker, an exact MotionValidator and a
// seeded ValidStateSampler. All const methods are thread safe, as OMPL requires.

#include <algorithm>
#include <atomic>
#include <cmath>
#include <random>

#include <ompl/base/MotionValidator.h>
#include <ompl/base/StateValidityChecker.h>
#include <ompl/base/ValidStateSampler.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>

#include "maps/roadmap_impl.hpp"

namespace safenav::maps {
namespace {

namespace ob = ompl::base;

Point2 xy(const ob::State* s) {
  const auto* v = s->as<ob::RealVectorStateSpace::StateType>();
  return {v->values[0], v->values[1]};
}

class ClearanceChecker final : public ob::StateValidityChecker {
 public:
  ClearanceChecker(const ob::SpaceInformationPtr& si, const FreeSpace& space)
      : ob::StateValidityChecker(si), space_(space) {
    specs_.clearanceComputationType = ob::StateValidityCheckerSpecs::EXACT;
  }
  bool isValid(const ob::State* s) const override {
    const Point2 p = xy(s);
    return space_.valid_point(p.x, p.y);
  }
  double clearance(const ob::State* s) const override {
    const Point2 p = xy(s);
    return space_.clearance().clearance(p.x, p.y) - space_.required_clearance();
  }

 private:
  const FreeSpace& space_;
};

class GridMotionValidator final : public ob::MotionValidator {
 public:
  GridMotionValidator(ob::SpaceInformation* si, const FreeSpace& space, bool lazy)
      : ob::MotionValidator(si), space_(space), lazy_(lazy) {}
  bool checkMotion(const ob::State* s1, const ob::State* s2) const override {
    return lazy_ || space_.valid_segment(xy(s1), xy(s2));
  }
  bool checkMotion(const ob::State* s1, const ob::State* s2,
                   std::pair<ob::State*, double>& last_valid) const override {
    if (checkMotion(s1, s2)) return true;
    const double f = space_.valid_fraction(xy(s1), xy(s2));
    // Back off a little so that the reported state lies inside the last valid cell.
    last_valid.second = std::max(0.0, f - 1e-6);
    if (last_valid.first != nullptr) {
      si_->getStateSpace()->interpolate(s1, s2, last_valid.second, last_valid.first);
    }
    return false;
  }

 private:
  const FreeSpace& space_;
  bool lazy_;
};

/// Two samples in three are uniform over the valid cells (a uniformly drawn valid cell, no
/// rejection, then a uniform point inside it: every point of a valid cell is valid). The
/// third is a bridge-test sample (Hsu et al. 2003): two blocked points whose midpoint is valid
/// straddle a narrow passage, such as a door barely wider than the robot, which uniform samples
/// rarely hit. Deterministic for a given seed.
class FreeCellSampler final : public ob::ValidStateSampler {
 public:
  FreeCellSampler(const ob::SpaceInformation* si, const FreeSpace& space, std::uint64_t seed)
      : ob::ValidStateSampler(si), space_(space), rng_(seed) {
    name_ = "safenav_free_cell";
  }
  bool sample(ob::State* state) override {
    if (space_.valid_cells() == 0) return false;
    if (++count_ % 3 == 0 && sample_bridge(state)) return true;
    std::uniform_int_distribution<std::uint64_t> cell(0, space_.valid_cells() - 1);
    std::uniform_real_distribution<double> inside(0.0, 1.0);
    for (unsigned k = 0; k < attempts_; ++k) {
      int col = 0, row = 0;
      space_.nth_valid_cell(cell(rng_), &col, &row);
      const Point2 p = space_.frame().grid_to_world(col + inside(rng_), row + inside(rng_));
      // Rounding in the grid-to-map transform can move a point on a cell's edge next door.
      if (space_.valid_point(p.x, p.y)) {
        set(state, p);
        return true;
      }
    }
    return false;
  }
  bool sampleNear(ob::State* state, const ob::State* near, double distance) override {
    const Point2 c = xy(near);
    std::uniform_real_distribution<double> u(-distance, distance);
    for (unsigned k = 0; k < attempts_ * 100u; ++k) {
      const Point2 p{c.x + u(rng_), c.y + u(rng_)};
      if (std::hypot(p.x - c.x, p.y - c.y) <= distance && space_.valid_point(p.x, p.y)) {
        set(state, p);
        return true;
      }
    }
    return false;
  }

 private:
  bool sample_bridge(ob::State* state) {
    const double reach = space_.required_clearance() / space_.frame().resolution;  // [cells]
    std::uniform_real_distribution<double> gx(space_.col0() - reach, space_.col1() + reach);
    std::uniform_real_distribution<double> gy(space_.row0() - reach, space_.row1() + reach);
    std::normal_distribution<double> offset(0.0, 1.5 * reach + 1.0);
    auto valid = [this](double x, double y) {
      return x >= 0.0 && y >= 0.0 && space_.valid_cell(static_cast<int>(x), static_cast<int>(y));
    };
    for (int k = 0; k < 1000; ++k) {
      const double ax = gx(rng_), ay = gy(rng_);
      if (valid(ax, ay)) continue;
      const double bx = ax + offset(rng_), by = ay + offset(rng_);
      if (valid(bx, by)) continue;
      const double mx = 0.5 * (ax + bx), my = 0.5 * (ay + by);
      if (valid(mx, my)) {
        set(state, space_.frame().grid_to_world(mx, my));
        return true;
      }
    }
    return false;
  }
  static void set(ob::State* s, Point2 p) {
    auto* v = s->as<ob::RealVectorStateSpace::StateType>();
    v->values[0] = p.x;
    v->values[1] = p.y;
  }
  const FreeSpace& space_;
  std::mt19937_64 rng_;
  std::uint64_t count_{0};
};

}  // namespace

ob::SpaceInformationPtr make_space_information(const FreeSpace& space, bool lazy_edges,
                                               unsigned seed) {
  const GridFrame& f = space.frame();
  // Bounds: the map's corners in the map frame (the grid may be rotated by origin.yaw).
  double lo_x = INFINITY, lo_y = INFINITY, hi_x = -INFINITY, hi_y = -INFINITY;
  for (const auto& [gx, gy] :
       {std::pair{0.0, 0.0}, std::pair{1.0 * f.width, 0.0}, std::pair{0.0, 1.0 * f.height},
        std::pair{1.0 * f.width, 1.0 * f.height}}) {
    const Point2 p = f.grid_to_world(gx, gy);
    lo_x = std::min(lo_x, p.x);
    lo_y = std::min(lo_y, p.y);
    hi_x = std::max(hi_x, p.x);
    hi_y = std::max(hi_y, p.y);
  }
  auto state_space = std::make_shared<ob::RealVectorStateSpace>(2);
  ob::RealVectorBounds bounds(2);
  bounds.setLow(0, lo_x);
  bounds.setLow(1, lo_y);
  bounds.setHigh(0, hi_x);
  bounds.setHigh(1, hi_y);
  state_space->setBounds(bounds);
  auto si = std::make_shared<ob::SpaceInformation>(state_space);
  si->setStateValidityChecker(std::make_shared<ClearanceChecker>(si, space));
  si->setMotionValidator(std::make_shared<GridMotionValidator>(si.get(), space, lazy_edges));
  // Each sampler OMPL allocates gets its own deterministic stream derived from the seed.
  auto counter = std::make_shared<std::atomic<std::uint64_t>>(0);
  const FreeSpace* sp = &space;
  si->setValidStateSamplerAllocator([sp, seed, counter](const ob::SpaceInformation* s) {
    const std::uint64_t n = counter->fetch_add(1);
    return std::make_shared<FreeCellSampler>(s, *sp, (std::uint64_t{seed} << 20) ^ n);
  });
  si->setup();
  return si;
}

}  // namespace safenav::maps
