#include "controller/tools/sim_world.hpp"

#include "controller/obstacle_tracker.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <random>

namespace safenav::controller::sim {

void simulate_scan(const Pose2& pose, const std::vector<Circle>& circles, const LaserSpec& spec,
                   std::vector<float>& ranges) {
  ranges.assign(static_cast<std::size_t>(spec.beams), std::numeric_limits<float>::infinity());
  for (const Circle& c : circles) {
    const double ox = pose.x - c.x;
    const double oy = pose.y - c.y;
    const double q = ox * ox + oy * oy - c.radius * c.radius;
    // Only the beams within the circle's angular extent can hit it (all of them from inside).
    int first = 0, last = spec.beams - 1;
    if (q > 0.0) {
      const double centre = std::atan2(-oy, -ox) - pose.yaw;
      const double half_width = std::asin(c.radius / std::sqrt(ox * ox + oy * oy));
      const double lo =
          std::remainder(centre - half_width - spec.angle_min, 2.0 * std::numbers::pi);
      const double span = 2.0 * half_width;
      // Beam index range, handling the wrap of the circle's interval around the scan start.
      const double start = lo < 0.0 ? lo + 2.0 * std::numbers::pi : lo;
      first = static_cast<int>(std::floor(start / spec.angle_increment));
      last = static_cast<int>(std::ceil((start + span) / spec.angle_increment));
    }
    for (int k = first; k <= last; ++k) {
      // Map indices beyond one turn back into the scan.
      const int turn = static_cast<int>(std::lround(2.0 * std::numbers::pi / spec.angle_increment));
      const int i = q > 0.0 ? ((k % turn) + turn) % turn : k;
      if (i < 0 || i >= spec.beams) continue;
      const double a = pose.yaw + spec.angle_min + spec.angle_increment * i;
      const double ux = std::cos(a);
      const double uy = std::sin(a);
      // |o + t u|^2 = r^2 with o relative to the centre: smallest t > 0.
      const double b = ox * ux + oy * uy;
      const double disc = b * b - q;
      if (disc < 0.0) continue;
      const double root = std::sqrt(disc);
      const double t = q > 0.0 ? -b - root : -b + root;
      if (t >= spec.range_min && t <= spec.range_max) {
        float& range = ranges[static_cast<std::size_t>(i)];
        range = std::min(range, static_cast<float>(t));
      }
    }
  }
}

double true_clearance(const Pose2& pose, double robot_radius, const std::vector<Circle>& circles) {
  double gap = std::numeric_limits<double>::infinity();
  for (const Circle& c : circles) {
    gap = std::min(gap, std::hypot(pose.x - c.x, pose.y - c.y) - robot_radius - c.radius);
  }
  return gap;
}

EpisodeResult run_episode(const Episode& ep) {
  const ControllerParams& p = ep.params;
  Controller controller(p);
  UnicycleModel base(p.limits(), ep.start);
  std::vector<Circle> circles = ep.circles;
  const LaserSpec laser;
  std::vector<float> ranges;
  const ExtractionSettings extraction{p.scan_sectors, p.scan_influence_range, p.point_radius};
  // As the server runs it (navigator.cpp): the tracker sees every scan with the pose at it.
  std::optional<ObstacleTracker> tracker;
  if (p.track_obstacles != 0) tracker.emplace(tracker_settings(p));
  RowBeams beams;
  EpisodeResult result;
  result.min_clearance = true_clearance(base.pose(), p.robot_radius, circles);
  result.min_clearance_moving = std::numeric_limits<double>::infinity();
  const double T = p.control_period;
  const int steps = static_cast<int>(std::ceil(ep.time_limit / T));
  for (int k = 0; k < steps; ++k) {
    if (ep.record_path) result.path.push_back(base.pose());
    simulate_scan(base.pose(), circles, laser, ranges);
    const ScanView view{ranges,          laser.angle_min, laser.angle_increment,
                        laser.range_min, laser.range_max, {}};
    ControlInput in;
    in.pose = base.pose();
    in.velocity = base.velocity();
    in.goal = ep.goal;
    in.obstacles = extract_obstacles(view, extraction, &beams);
    if (tracker) {
      tracker->update(view, base.pose(), k * T);
      tracker->annotate(in.obstacles, beams);
    }
    if (ep.give_obstacle_velocity) {
      // A perfect tracker: each point takes the velocity of the circle it lies on.
      const double c = std::cos(base.pose().yaw);
      const double s = std::sin(base.pose().yaw);
      for (int i = 0; i < in.obstacles.size; ++i) {
        Obstacle& o = in.obstacles.items[static_cast<std::size_t>(i)];
        const double wx = base.pose().x + c * o.x - s * o.y;
        const double wy = base.pose().y + s * o.x + c * o.y;
        for (const Circle& circle : circles) {
          if (std::abs(std::hypot(wx - circle.x, wy - circle.y) - circle.radius) < 0.02) {
            o.vx = c * circle.vx + s * circle.vy;
            o.vy = -s * circle.vx + c * circle.vy;
          }
        }
      }
    }
    const ControlOutput out = controller.step(in);
    result.max_solve_us = std::max(result.max_solve_us, out.solve_time_us);
    if (out.status == ControlStatus::Infeasible) ++result.infeasible_steps;
    if (out.status == ControlStatus::SolverFailed || out.status == ControlStatus::InvalidInput) {
      ++result.failed_steps;
    }
    if (out.mode == SteeringMode::Avoid) ++result.avoid_steps;
    if (out.status == ControlStatus::GoalReached) {
      result.reached = true;
      result.time = k * T;
      break;
    }
    constexpr int kChecks = 5;
    for (int j = 0; j < kChecks; ++j) {
      base.step(out.command, T / kChecks);
      for (Circle& circle : circles) {
        circle.x += circle.vx * T / kChecks;
        circle.y += circle.vy * T / kChecks;
      }
      const double gap = true_clearance(base.pose(), p.robot_radius, circles);
      result.min_clearance = std::min(result.min_clearance, gap);
      if (std::abs(base.velocity().v) > 1e-3) {
        result.min_clearance_moving = std::min(result.min_clearance_moving, gap);
      }
    }
    result.time = (k + 1) * T;
  }
  result.violated = result.min_clearance < p.z_safe - kClearanceTolerance;
  return result;
}

Episode random_episode(std::uint64_t seed, double arena) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  auto uniform = [&](double lo, double hi) { return lo + (hi - lo) * unit(rng); };
  Episode ep;
  ep.params.z_safe = uniform(0.1, 0.5);
  const double half = 0.5 * arena;
  do {
    ep.start = {uniform(-half, half), uniform(-half, half),
                uniform(-std::numbers::pi, std::numbers::pi)};
    ep.goal = {uniform(-half, half), uniform(-half, half),
               uniform(-std::numbers::pi, std::numbers::pi)};
  } while (std::hypot(ep.goal.x - ep.start.x, ep.goal.y - ep.start.y) < 2.0);
  const int count = 1 + static_cast<int>(unit(rng) * 20.0) % 20;
  const double keep_out = ep.params.robot_radius + ep.params.z_safe + ep.params.safety_margin + 0.2;
  for (int attempts = 0; static_cast<int>(ep.circles.size()) < count && attempts < 1000;
       ++attempts) {
    const Circle c{uniform(-half, half), uniform(-half, half), uniform(0.1, 0.6), 0.0, 0.0};
    if (std::hypot(c.x - ep.start.x, c.y - ep.start.y) - c.radius < keep_out) continue;
    if (std::hypot(c.x - ep.goal.x, c.y - ep.goal.y) - c.radius < keep_out) continue;
    ep.circles.push_back(c);
  }
  // Enough time for a detour at a cautious speed.
  ep.time_limit = 20.0 + 4.0 * std::hypot(ep.goal.x - ep.start.x, ep.goal.y - ep.start.y);
  return ep;
}

}  // namespace safenav::controller::sim
