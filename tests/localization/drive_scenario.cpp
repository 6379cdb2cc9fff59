#include "tests/localization/drive_scenario.hpp"

#include <time.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "controller/obstacles.hpp"
#include "maps/roadmap_planner.hpp"

namespace safenav::localization::test {
namespace {

double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

maps::PlannerConfig tour_planner_config(std::uint64_t seed) {
  maps::PlannerConfig c;
  c.milestones = 1500;
  c.seed = static_cast<unsigned>(seed);
  return c;
}

/// Pure pursuit along a polyline with a turn in place where the heading error is large.
class PathFollower {
 public:
  PathFollower(const std::vector<Pose2>& path, double speed) : path_(path), speed_(speed) {}

  bool done(const Pose2& pose) const {
    return path_.empty() || (segment_ + 1 >= path_.size() &&
                             std::hypot(path_.back().x - pose.x, path_.back().y - pose.y) < 0.15);
  }

  Twist2 command(const Pose2& pose) {
    // Advance past segments whose end is behind us.
    while (segment_ + 1 < path_.size()) {
      const Pose2& b = path_[segment_ + 1];
      if (std::hypot(b.x - pose.x, b.y - pose.y) > kLookahead) break;
      ++segment_;
    }
    const Pose2& target = segment_ + 1 < path_.size() ? path_[segment_ + 1] : path_.back();
    const double e = wrap_angle(std::atan2(target.y - pose.y, target.x - pose.x) - pose.yaw);
    Twist2 u;
    u.omega = std::clamp(2.5 * e, -1.5, 1.5);
    u.v = std::abs(e) > 0.6 ? 0.0 : speed_ * std::cos(e);
    return u;
  }

 private:
  static constexpr double kLookahead = 0.5;  // [m]
  const std::vector<Pose2>& path_;
  double speed_;
  std::size_t segment_{0};
};

}  // namespace

OdometrySimulator::OdometrySimulator(const OdometryErrors& errors, std::uint64_t seed)
    : e_(errors), rng_(seed ^ 0x6f646f6d65747279ULL) {}

const Pose2& OdometrySimulator::advance(const Pose2& before, const Pose2& after) {
  const double c = std::cos(before.yaw);
  const double s = std::sin(before.yaw);
  const double ds_true = c * (after.x - before.x) + s * (after.y - before.y);
  const double dyaw_true = wrap_angle(after.yaw - before.yaw);
  const double dist = std::abs(ds_true);
  double ds = ds_true * (1.0 + e_.linear_scale) + e_.linear_noise * std::sqrt(dist) * normal_(rng_);
  double dyaw = dyaw_true * (1.0 + e_.angular_scale) + e_.yaw_per_metre * ds_true +
                e_.angular_noise * std::sqrt(dist + std::abs(dyaw_true)) * normal_(rng_);
  if (e_.slips_per_metre > 0.0 && rng_.uniform() < e_.slips_per_metre * dist) {
    ds += e_.slip_distance * normal_(rng_);
    dyaw += e_.slip_yaw * normal_(rng_);
  }
  const double mid = odom_.yaw + 0.5 * dyaw;
  odom_.x += ds * std::cos(mid);
  odom_.y += ds * std::sin(mid);
  odom_.yaw = wrap_angle(odom_.yaw + dyaw);
  return odom_;
}

namespace {

std::vector<Pose2> tour_with(const maps::OccupancyMap& map, const maps::PlannerConfig& config,
                             double length, double min_leg, std::uint64_t seed,
                             std::optional<Pose2> start, double* driven) {
  const maps::RoadmapPlanner planner(map, config);
  maps::Xoshiro256pp rng(seed * 7919 + 3);
  const maps::GridFrame& f = map.frame();
  auto random_valid = [&]() -> std::optional<Pose2> {
    for (int attempt = 0; attempt < 20000; ++attempt) {
      const maps::Point2 p = f.grid_to_world(rng.uniform() * f.width, rng.uniform() * f.height);
      if (planner.is_valid(p.x, p.y))
        return Pose2{p.x, p.y, (2 * rng.uniform() - 1) * std::numbers::pi};
    }
    return std::nullopt;
  };
  *driven = 0.0;
  std::optional<Pose2> current = start ? start : random_valid();
  if (!current) return {};
  std::vector<Pose2> tour{*current};
  for (int goal = 0; goal < 400 && *driven < length; ++goal) {
    const std::optional<Pose2> next = random_valid();
    if (!next) break;
    const maps::PlanResult r = planner.plan(*current, *next);
    if (r.status != maps::PlanStatus::Exact || r.waypoints.size() < 2 || r.length < min_leg)
      continue;
    tour.insert(tour.end(), r.waypoints.begin() + 1, r.waypoints.end());
    *driven += r.length;
    current = r.waypoints.back();
  }
  return tour;
}

}  // namespace

std::vector<Pose2> plan_tour(const maps::OccupancyMap& map, double length, std::uint64_t seed,
                             std::optional<Pose2> start) {
  double driven = 0.0;
  std::vector<Pose2> tour =
      tour_with(map, tour_planner_config(seed), length, 3.0, seed, start, &driven);
  if (driven >= 0.5 * length) return tour;
  // Maps drawn for a TurtleBot leave the RMP 200 (0.55 m route clearance) little or no room:
  // tour them with a TurtleBot-sized disc (0.2 m + 0.05 m) and legs from 1 m.
  maps::PlannerConfig small = tour_planner_config(seed);
  small.robot_radius = 0.2;
  small.z_safe = 0.05;
  double small_driven = 0.0;
  std::vector<Pose2> small_tour = tour_with(map, small, length, 1.0, seed, start, &small_driven);
  return small_driven > driven ? small_tour : tour;
}

std::optional<Pose2> point_at_distance(const maps::OccupancyMap& map, const Pose2& from,
                                       double distance, std::uint64_t seed) {
  const maps::RoadmapPlanner planner(map, tour_planner_config(seed));
  maps::Xoshiro256pp rng(seed * 104729 + 11);
  for (int attempt = 0; attempt < 5000; ++attempt) {
    const double a = 2.0 * std::numbers::pi * rng.uniform();
    const double r = distance * (0.95 + 0.1 * rng.uniform());
    const double x = from.x + r * std::cos(a);
    const double y = from.y + r * std::sin(a);
    if (planner.is_valid(x, y)) return Pose2{x, y, (2 * rng.uniform() - 1) * std::numbers::pi};
  }
  return std::nullopt;
}

std::vector<DriveRecord> drive(const maps::OccupancyMap& map, const DriveConfig& cfg,
                               const std::function<void(const MonteCarloLocalizer&)>& observe) {
  if (cfg.legs.empty() || cfg.legs.front().empty()) throw std::invalid_argument("drive: no legs");
  const auto field = std::make_shared<const LikelihoodField>(
      map, cfg.params.max_distance, maps::UnknownPolicy::Blocking, cfg.params.spawn_clearance);
  MonteCarloLocalizer mcl(field, cfg.params, cfg.seed);
  maps::LaserSimulator laser(map, maps::LaserGeometry::utm_30lx(), cfg.laser_noise, cfg.seed + 17);
  const maps::LaserGeometry& g = laser.geometry();
  std::vector<float> ranges(static_cast<std::size_t>(g.beams()));
  OdometrySimulator odometry(cfg.odometry, cfg.seed);

  Pose2 truth = cfg.legs.front().front();
  const Pose2 start = truth;  // odometry starts at identity, so odometry-only = start o odom
  switch (cfg.start) {
    case DriveConfig::Start::AtTruth:
      mcl.set_pose(truth, odometry.odom(), cfg.initial_sigma_xy, cfg.initial_sigma_yaw);
      break;
    case DriveConfig::Start::Offset:
      mcl.set_pose(compose(truth, cfg.initial_offset), odometry.odom(), cfg.initial_sigma_xy,
                   cfg.initial_sigma_yaw);
      break;
    case DriveConfig::Start::Global:
      mcl.global_localization(odometry.odom());
      break;
  }

  std::vector<DriveRecord> out;
  out.reserve(static_cast<std::size_t>(cfg.time_limit / cfg.period) + 1);
  double t = 0.0;
  for (std::size_t leg = 0; leg < cfg.legs.size(); ++leg) {
    const std::vector<Pose2>& path = cfg.legs[leg];
    if (path.empty()) continue;
    if (leg > 0) truth = path.front();  // kidnapped: odometry does not see it
    PathFollower follower(path, cfg.speed);
    while (!follower.done(truth) && t < cfg.time_limit) {
      const Twist2 u = follower.command(truth);
      const Pose2 before = truth;
      // Exact unicycle arc over one period.
      const double dyaw = u.omega * cfg.period;
      const double mid = truth.yaw + 0.5 * dyaw;
      truth = {truth.x + u.v * cfg.period * std::cos(mid),
               truth.y + u.v * cfg.period * std::sin(mid), wrap_angle(truth.yaw + dyaw)};
      t += cfg.period;
      const Pose2& odom = odometry.advance(before, truth);
      DriveRecord rec;
      rec.t = t;
      rec.leg = static_cast<int>(leg);
      rec.truth = truth;
      if (mcl.wants_update(odom)) {
        laser.scan(compose(truth, cfg.laser_mount), {}, ranges);
        controller::ScanView view{ranges,      g.angle_min(), g.angle_increment(),
                                  g.range_min, g.range_max,   cfg.laser_mount};
        const double c0 = thread_cpu_seconds();
        rec.updated = mcl.update(odom, view);
        rec.update_seconds = thread_cpu_seconds() - c0;
      }
      rec.estimate = mcl.map_pose(odom);
      rec.odometry_only = compose(start, odom);
      rec.confidence = mcl.estimate().confidence;
      rec.particles = mcl.estimate().particles;
      out.push_back(rec);
      if (observe) observe(mcl);
    }
  }
  return out;
}

double position_error(const Pose2& a, const Pose2& b) { return std::hypot(a.x - b.x, a.y - b.y); }

double settle_time(const std::vector<DriveRecord>& recs, double tolerance, double yaw_tolerance,
                   double until) {
  double settled = std::numeric_limits<double>::infinity();
  for (const DriveRecord& r : recs) {
    if (r.t >= until) break;
    const bool ok = position_error(r.estimate, r.truth) < tolerance &&
                    std::abs(wrap_angle(r.estimate.yaw - r.truth.yaw)) < yaw_tolerance;
    if (!ok)
      settled = std::numeric_limits<double>::infinity();
    else if (!std::isfinite(settled))
      settled = r.t;
  }
  return settled;
}

ErrorStats errors_of(const std::vector<DriveRecord>& records, bool odometry_only, double from_time,
                     double to_time) {
  ErrorStats s;
  double sum_p = 0.0;
  double sum_y = 0.0;
  for (const DriveRecord& r : records) {
    if (r.t < from_time || r.t >= to_time) continue;
    const Pose2& e = odometry_only ? r.odometry_only : r.estimate;
    const double dp = position_error(e, r.truth);
    const double dy = std::abs(wrap_angle(e.yaw - r.truth.yaw));
    sum_p += dp * dp;
    sum_y += dy * dy;
    s.max_position = std::max(s.max_position, dp);
    s.max_yaw = std::max(s.max_yaw, dy);
    ++s.samples;
  }
  if (s.samples > 0) {
    s.rms_position = std::sqrt(sum_p / s.samples);
    s.rms_yaw = std::sqrt(sum_y / s.samples);
  }
  return s;
}

}  // namespace safenav::localization::test
