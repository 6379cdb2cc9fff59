#include "controller/tools/sim_world.hpp"

#include "controller/obstacle_tracker.hpp"
#include "controller/tools/baseline.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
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

namespace {

/// The base as it really answers (hardware/rmp's balancing base in one line each): commands
/// pass a rate limiter (the base's ramp), then a first-order lag, then the unicycle.
class RealBase {
 public:
  RealBase(const UnicycleLimits& limits, double lag, Pose2 pose)
      : lim_(limits), lag_(lag), pose_(pose) {}
  void step(Twist2 cmd, double dt) {
    cmd.v = std::clamp(cmd.v, -lim_.max_reverse_speed, lim_.max_forward_speed);
    cmd.omega = std::clamp(cmd.omega, -lim_.max_yaw_rate, lim_.max_yaw_rate);
    const int n = std::max(1, static_cast<int>(std::ceil(dt / 1e-3)));
    const double h = dt / n;
    const double follow = lag_ > 0.0 ? 1.0 - std::exp(-h / lag_) : 1.0;
    for (int i = 0; i < n; ++i) {
      limiter_.v += std::clamp(cmd.v - limiter_.v, -lim_.max_linear_acceleration * h,
                               lim_.max_linear_acceleration * h);
      limiter_.omega += std::clamp(cmd.omega - limiter_.omega, -lim_.max_angular_acceleration * h,
                                   lim_.max_angular_acceleration * h);
      const Twist2 before = vel_;
      vel_.v += (limiter_.v - vel_.v) * follow;
      vel_.omega += (limiter_.omega - vel_.omega) * follow;
      const double v = 0.5 * (before.v + vel_.v);
      const double w = 0.5 * (before.omega + vel_.omega);
      const double mid = pose_.yaw + 0.5 * w * h;
      pose_.x += v * h * std::cos(mid);
      pose_.y += v * h * std::sin(mid);
      pose_.yaw = wrap_angle(pose_.yaw + w * h);
    }
  }
  const Pose2& pose() const { return pose_; }
  const Twist2& velocity() const { return vel_; }

 private:
  UnicycleLimits lim_;
  double lag_;
  Pose2 pose_;
  Twist2 limiter_{};
  Twist2 vel_{};
};

struct Closest {
  double gap{std::numeric_limits<double>::infinity()};
  double dx{0.0}, dy{0.0};  ///< direction robot -> closest point (unnormalised)
};

Closest closest_on_segment(const Pose2& p, double R, const Segment& s) {
  const double ex = s.x1 - s.x0, ey = s.y1 - s.y0;
  const double len2 = ex * ex + ey * ey;
  const double t =
      len2 > 0.0 ? std::clamp(((p.x - s.x0) * ex + (p.y - s.y0) * ey) / len2, 0.0, 1.0) : 0.0;
  const double qx = s.x0 + t * ex, qy = s.y0 + t * ey;
  return {std::hypot(qx - p.x, qy - p.y) - R - kWallHalfThickness, qx - p.x, qy - p.y};
}

/// The robot's own motion closes the gap to a point in direction (dx, dy).
bool approaching(const Pose2& p, const Twist2& v, const Closest& c) {
  return std::abs(v.v) > 1e-3 && v.v * (std::cos(p.yaw) * c.dx + std::sin(p.yaw) * c.dy) > 0.0;
}

/// ... at more than `speed` [m/s] (the component of its velocity toward the point).
bool closing_faster_than(const Pose2& p, const Twist2& v, const Closest& c, double speed) {
  const double d = std::hypot(c.dx, c.dy);
  return d > 0.0 && v.v * (std::cos(p.yaw) * c.dx + std::sin(p.yaw) * c.dy) / d > speed;
}

}  // namespace

void simulate_scan(const Pose2& pose, const std::vector<Circle>& circles,
                   const std::vector<Segment>& walls, const LaserSpec& spec,
                   std::vector<float>& ranges) {
  // A capsule is its two end discs and the two sides offset by the half thickness.
  std::vector<Circle> all = circles;
  std::vector<Segment> sides;
  for (const Segment& w : walls) {
    all.push_back({w.x0, w.y0, kWallHalfThickness});
    all.push_back({w.x1, w.y1, kWallHalfThickness});
    const double len = std::hypot(w.x1 - w.x0, w.y1 - w.y0);
    if (len <= 0.0) continue;
    const double nx = -(w.y1 - w.y0) / len * kWallHalfThickness;
    const double ny = (w.x1 - w.x0) / len * kWallHalfThickness;
    sides.push_back({w.x0 + nx, w.y0 + ny, w.x1 + nx, w.y1 + ny});
    sides.push_back({w.x0 - nx, w.y0 - ny, w.x1 - nx, w.y1 - ny});
  }
  simulate_scan(pose, all, spec, ranges);
  for (int i = 0; i < spec.beams; ++i) {
    const double a = pose.yaw + spec.angle_min + spec.angle_increment * i;
    const double ux = std::cos(a), uy = std::sin(a);
    float& range = ranges[static_cast<std::size_t>(i)];
    for (const Segment& s : sides) {
      // pose + t u = s0 + r (s1 - s0): solve the 2x2 system.
      const double ex = s.x1 - s.x0, ey = s.y1 - s.y0;
      const double det = ux * (-ey) - uy * (-ex);
      if (std::abs(det) < 1e-12) continue;
      const double bx = s.x0 - pose.x, by = s.y0 - pose.y;
      const double t = (bx * (-ey) - by * (-ex)) / det;
      const double r = (ux * by - uy * bx) / det;
      if (r < 0.0 || r > 1.0 || t < spec.range_min || t > spec.range_max) continue;
      range = std::min(range, static_cast<float>(t));
    }
  }
}

double wall_clearance(const Pose2& pose, double robot_radius, const std::vector<Segment>& walls) {
  double gap = std::numeric_limits<double>::infinity();
  for (const Segment& s : walls) gap = std::min(gap, closest_on_segment(pose, robot_radius, s).gap);
  return gap;
}

EpisodeResult run_episode(const Episode& ep) {
  ControllerParams p = ep.params;
  Controller controller(p);
  Baseline baseline(p);
  const LoopConditions& loop = ep.loop;
  RealBase base(p.limits(), loop.velocity_lag, ep.start);
  std::vector<Circle> world = ep.circles;
  std::vector<bool> present(world.size());
  auto update_presence = [&](const Pose2& pose) {
    for (std::size_t i = 0; i < world.size(); ++i) {
      const Circle& c = world[i];
      present[i] =
          present[i] ||
          std::hypot(pose.x - c.x, pose.y - c.y) - p.robot_radius - c.radius < c.appear_within;
    }
  };
  update_presence(ep.start);
  const LaserSpec& laser = ep.laser;
  std::vector<float> ranges;
  const ExtractionSettings extraction{p.scan_sectors, p.scan_influence_range, p.point_radius};
  // As the server runs it (navigator.cpp): the tracker sees every scan with the pose at it.
  std::optional<ObstacleTracker> tracker;
  if (p.track_obstacles != 0) tracker.emplace(tracker_settings(p));
  RowBeams beams;
  EpisodeResult result;
  const double inf = std::numeric_limits<double>::infinity();
  result.min_clearance = inf;
  result.min_clearance_moving = inf;
  result.min_clearance_person = inf;
  result.min_clearance_person_moving = inf;
  result.min_clearance_approaching = inf;
  result.z_reference =
      ep.z_safe_change_time >= 0.0 ? std::min(p.z_safe, ep.z_safe_changed) : p.z_safe;
  const double z_person = std::max(p.z_safe, p.z_safe_person);
  const double sight = person_sight_distance(
      p, ep.person_speed_bound,
      std::max(p.max_scan_age,
               p.max_scan_age_periods * std::max(1, loop.scan_period_periods) * p.control_period));
  double check_time = 0.0;
  auto check = [&](const Pose2& pose, const Twist2& vel) {
    double gap = wall_clearance(pose, p.robot_radius, ep.walls);
    for (const Segment& s : ep.walls) {
      const Closest c = closest_on_segment(pose, p.robot_radius, s);
      if (approaching(pose, vel, c)) {
        result.min_clearance_approaching = std::min(result.min_clearance_approaching, c.gap);
      }
    }
    for (std::size_t i = 0; i < world.size(); ++i) {
      if (!present[i]) continue;
      const Circle& c = world[i];
      const Closest cl{std::hypot(pose.x - c.x, pose.y - c.y) - p.robot_radius - c.radius,
                       c.x - pose.x, c.y - pose.y};
      const bool closing = approaching(pose, vel, cl);
      if (closing) {
        result.min_clearance_approaching = std::min(result.min_clearance_approaching, cl.gap);
      }
      if (c.person) {
        if (closing) result.min_clearance_person = std::min(result.min_clearance_person, cl.gap);
        if (closing_faster_than(pose, vel, cl, kStoppedSpeed)) {
          result.min_clearance_person_moving = std::min(result.min_clearance_person_moving, cl.gap);
        }
        if (closing && cl.gap < z_person - kClearanceTolerance &&
            result.person_violation_time < 0.0) {
          result.person_violation_time = check_time;
          result.person_violation_speed = std::abs(vel.v);
        }
        // Passive safety is judged at the first contact: the simulated person then walks on
        // through the robot, and what follows means nothing.
        if (cl.gap <= 0.0 && !result.person_contact) {
          result.person_contact = true;
          result.person_contact_closing = closing_faster_than(pose, vel, cl, kStoppedSpeed);
        }
        // The people assumption: slow enough, and in view whenever it is near enough to matter.
        const double bearing = wrap_angle(std::atan2(c.y - pose.y, c.x - pose.x) - pose.yaw);
        const bool in_view = std::abs(bearing) <= -laser.angle_min &&
                             std::hypot(c.x - pose.x, c.y - pose.y) <=
                                 std::min<double>(p.track_range, laser.range_max);
        if (std::hypot(c.vx, c.vy) > ep.person_speed_bound || (cl.gap < sight && !in_view)) {
          result.person_assumption_held = false;
        }
        // ... and tracked on its own: farther than track_cluster_gap from everything else (any
        // two returns on two such surfaces are farther apart, so they never share a cluster).
        if (cl.gap < sight) {
          for (std::size_t j = 0; j < world.size(); ++j) {
            const Circle& o = world[j];
            if (j != i && present[j] &&
                std::hypot(o.x - c.x, o.y - c.y) - o.radius - c.radius <= p.track_cluster_gap) {
              result.person_assumption_held = false;
            }
          }
          if (wall_clearance({c.x, c.y, 0.0}, c.radius, ep.walls) <= p.track_cluster_gap) {
            result.person_assumption_held = false;
          }
        }
      } else {
        gap = std::min(gap, cl.gap);
      }
    }
    result.min_clearance = std::min(result.min_clearance, gap);
    if (std::abs(vel.v) > 1e-3)
      result.min_clearance_moving = std::min(result.min_clearance_moving, gap);
  };
  check(base.pose(), base.velocity());
  const double T = p.control_period;
  const int steps = static_cast<int>(std::ceil(ep.time_limit / T));
  // What the laser saw k periods ago: the robot's pose and the visible circles then.
  struct Snapshot {
    Pose2 pose;
    std::vector<Circle> circles;
  };
  std::deque<Snapshot> past;
  Snapshot seen;      // what the last scan showed
  int scan_step = 0;  // the control step whose world it shows
  std::deque<Twist2> in_flight;
  Twist2 applied{};
  bool changed = false;
  double path_length = 0.0;
  for (int k = 0; k < steps; ++k) {
    const double t = k * T;
    if (!changed && ep.z_safe_change_time >= 0.0 && t >= ep.z_safe_change_time) {
      changed = true;
      p.z_safe = ep.z_safe_changed;
      controller.set_params(p);
      baseline = Baseline(p);
    }
    if (ep.record_path) result.path.push_back(base.pose());
    Snapshot now{base.pose(), {}};
    for (std::size_t i = 0; i < world.size(); ++i) {
      if (present[i]) now.circles.push_back(world[i]);
    }
    past.push_back(std::move(now));
    while (static_cast<int>(past.size()) > loop.scan_age_periods + 1) past.pop_front();
    // A new scan every scan_period_periods; in between the last one, one period older each time.
    const bool new_scan = k % std::max(1, loop.scan_period_periods) == 0;
    if (new_scan) {
      seen = past.front();
      scan_step = k - (static_cast<int>(past.size()) - 1);
      simulate_scan(seen.pose, seen.circles, ep.walls, laser, ranges);
    }
    const int age_periods = k - scan_step;
    const ScanView view{ranges,          laser.angle_min, laser.angle_increment,
                        laser.range_min, laser.range_max, {}};
    ControlInput in;
    in.pose = base.pose();
    in.velocity = {base.velocity().v * (1.0 + loop.speed_error),
                   base.velocity().omega * (1.0 + loop.speed_error)};
    in.goal = ep.goal;
    in.obstacles = extract_obstacles(view, extraction, &beams);
    if (loop.inform_controller) {
      in.scan_age = age_periods * T;
      in.command_delay = loop.delay_periods * T;
      in.scan_period = std::max(1, loop.scan_period_periods) * T;
    } else if (loop.assumed_delay >= 0.0) {
      in.command_delay = loop.assumed_delay;
    }
    if (tracker) {
      tracker->update(view, seen.pose, scan_step * T);
      tracker->annotate(in.obstacles, beams);
    }
    if (ep.give_obstacle_velocity) {
      // A perfect tracker: each point takes the velocity of the circle it lies on.
      const double c = std::cos(seen.pose.yaw);
      const double s = std::sin(seen.pose.yaw);
      for (int i = 0; i < in.obstacles.size; ++i) {
        Obstacle& o = in.obstacles.items[static_cast<std::size_t>(i)];
        const double wx = seen.pose.x + c * o.x - s * o.y;
        const double wy = seen.pose.y + s * o.x + c * o.y;
        for (const Circle& circle : seen.circles) {
          if (std::abs(std::hypot(wx - circle.x, wy - circle.y) - circle.radius) < 0.02) {
            o.vx = c * circle.vx + s * circle.vy;
            o.vy = -s * circle.vx + c * circle.vy;
            o.person = circle.person;
          }
        }
      }
    }
    ControlOutput out;
    if (ep.baseline) {
      out = baseline.step(in);
    } else {
      out = controller.step(in);
    }
    result.max_solve_us = std::max(result.max_solve_us, out.solve_time_us);
    if (out.status == ControlStatus::Infeasible) ++result.infeasible_steps;
    if (out.status == ControlStatus::SolverFailed || out.status == ControlStatus::InvalidInput) {
      ++result.failed_steps;
    }
    if (out.status == ControlStatus::DelayExceeded || out.status == ControlStatus::ScanTooOld) {
      ++result.refused_steps;
    }
    if (out.status == ControlStatus::Stuck) ++result.stuck_steps;
    if (out.mode == SteeringMode::Avoid) ++result.avoid_steps;
    if (out.status == ControlStatus::GoalReached) {
      result.reached = true;
      result.time = t;
      break;
    }
    in_flight.push_back(out.command);
    while (static_cast<int>(in_flight.size()) > loop.delay_periods) {
      applied = in_flight.front();
      in_flight.pop_front();
    }
    constexpr int kChecks = 5;
    for (int j = 0; j < kChecks; ++j) {
      const Pose2 before = base.pose();
      base.step(applied, T / kChecks);
      path_length += std::hypot(base.pose().x - before.x, base.pose().y - before.y);
      for (Circle& circle : world) {
        circle.x += circle.vx * T / kChecks;
        circle.y += circle.vy * T / kChecks;
      }
      update_presence(base.pose());
      check_time = t + (j + 1) * T / kChecks;
      check(base.pose(), base.velocity());
    }
    result.time = (k + 1) * T;
  }
  result.mean_speed = result.time > 0.0 ? path_length / result.time : 0.0;
  result.violated = result.min_clearance < result.z_reference - kClearanceTolerance;
  result.violated_person = result.min_clearance_person < z_person - kClearanceTolerance;
  result.violated_person_moving =
      result.min_clearance_person_moving < z_person - kClearanceTolerance;
  return result;
}

double person_sight_distance(const ControllerParams& p, double person_speed_bound,
                             double max_scan_age) {
  constexpr double kTrackerSettling = 0.5;  // [s] confirmation and filter convergence (§3.2)
  const double age = max_scan_age >= 0.0 ? max_scan_age : p.max_scan_age;
  const double latency = p.control_period + p.max_actuation_delay + p.velocity_lag + age;
  const double stop_time = p.max_speed / p.max_linear_acceleration + latency;
  return std::max(p.z_safe, p.z_safe_person) + p.safety_margin +
         p.max_speed * p.max_speed / (2.0 * p.max_linear_acceleration) + p.max_speed * latency +
         person_speed_bound * (stop_time + kTrackerSettling);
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

namespace safenav::controller::sim {

const char* to_string(Scenario s) {
  switch (s) {
    case Scenario::Clutter:
      return "clutter";
    case Scenario::Walls:
      return "walls";
    case Scenario::Corridor:
      return "corridor";
    case Scenario::Doorway:
      return "doorway";
    case Scenario::Appearing:
      return "appearing";
    case Scenario::People:
      return "people";
    case Scenario::ZSafeChange:
      return "z_safe_change";
    case Scenario::kCount:
      break;
  }
  return "unknown";
}

Episode scenario_episode(Scenario kind, std::uint64_t seed, double max_person_speed) {
  if (kind == Scenario::Clutter) return random_episode(seed);
  std::mt19937_64 rng(seed * 7919 + static_cast<std::uint64_t>(kind));
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  auto uniform = [&](double lo, double hi) { return lo + (hi - lo) * unit(rng); };
  constexpr double kPi = std::numbers::pi;
  Episode ep;
  ep.params.z_safe = uniform(0.1, 0.5);
  const double R = ep.params.robot_radius;
  const double z = ep.params.z_safe;
  auto keep_clear = [&](const Circle& c, double extra) {
    const double need = R + std::max(z, ep.params.z_safe_person) + 0.3 + extra;
    return std::hypot(c.x - ep.start.x, c.y - ep.start.y) - c.radius > need &&
           std::hypot(c.x - ep.goal.x, c.y - ep.goal.y) - c.radius > need;
  };
  switch (kind) {
    case Scenario::Walls: {
      const double half = 5.0;
      ep.walls = {{-half, -half, half, -half},
                  {half, -half, half, half},
                  {half, half, -half, half},
                  {-half, half, -half, -half}};
      // An inner wall with a gap makes the room L-shaped half of the time.
      if (unit(rng) < 0.5) ep.walls.push_back({-half, 0.0, uniform(-1.0, 2.0), 0.0});
      do {
        ep.start = {uniform(-4, 4), uniform(-4, 4), uniform(-kPi, kPi)};
        ep.goal = {uniform(-4, 4), uniform(-4, 4), uniform(-kPi, kPi)};
      } while (std::hypot(ep.goal.x - ep.start.x, ep.goal.y - ep.start.y) < 2.0 ||
               (ep.walls.size() > 4 &&
                (std::abs(ep.start.y) < R + z + 0.3 || std::abs(ep.goal.y) < R + z + 0.3)));
      const int pillars = 2 + static_cast<int>(unit(rng) * 6);
      for (int a = 0; a < 200 && static_cast<int>(ep.circles.size()) < pillars; ++a) {
        const Circle c{uniform(-4.5, 4.5), uniform(-4.5, 4.5), uniform(0.1, 0.4)};
        if (keep_clear(c, 0.0)) ep.circles.push_back(c);
      }
      break;
    }
    case Scenario::Corridor: {
      const double width = 2.0 * (R + z) + uniform(0.1, 0.5);
      const double length = uniform(4.0, 8.0);
      const double y = 0.5 * width + kWallHalfThickness;  // width between the surfaces
      ep.walls = {{0.0, y, length, y}, {0.0, -y, length, -y}};
      ep.start = {uniform(-2.5, -1.0), uniform(-0.5, 0.5), uniform(-0.4, 0.4)};
      ep.goal = {length + uniform(1.0, 2.5), uniform(-0.5, 0.5), uniform(-0.4, 0.4)};
      break;
    }
    case Scenario::Doorway: {
      const double door = 2.0 * (R + z) + uniform(0.1, 0.4);
      const double centre = uniform(-1.0, 1.0);
      const double half = 0.5 * door + kWallHalfThickness;  // door width between the surfaces
      ep.walls = {{0.0, -5.0, 0.0, centre - half}, {0.0, centre + half, 0.0, 5.0}};
      ep.start = {uniform(-4.0, -2.0), uniform(-2.0, 2.0), uniform(-1.0, 1.0)};
      ep.goal = {uniform(2.0, 4.0), uniform(-2.0, 2.0), uniform(-1.0, 1.0)};
      break;
    }
    case Scenario::Appearing: {
      ep.start = {0.0, 0.0, 0.0};
      ep.goal = {uniform(8.0, 10.0), uniform(-1.0, 1.0), 0.0};
      // Each pillar appears when the robot's gap to it drops below a distance beyond what it
      // needs to stop (z_safe + 0.64 m braking at 0.8 m/s + travel over delay, lag, age).
      const int count = 1 + static_cast<int>(unit(rng) * 3);
      for (int i = 0; i < count; ++i) {
        Circle c{uniform(2.0, 7.0), uniform(-0.6, 0.6), uniform(0.1, 0.4)};
        c.appear_within = z + 1.0 + uniform(0.0, 1.0);
        if (keep_clear(c, 0.0)) ep.circles.push_back(c);
      }
      break;
    }
    case Scenario::People: {
      ep.start = {0.0, 0.0, 0.0};
      ep.goal = {10.0, uniform(-1.0, 1.0), 0.0};
      const int count = 1 + static_cast<int>(unit(rng) * 4);
      for (int i = 0; i < count; ++i) {
        const double speed = uniform(0.3, max_person_speed);
        const double cross_x = uniform(2.5, 8.0);
        const double cross_t = uniform(2.0, 14.0);
        const double side = unit(rng) < 0.5 ? -1.0 : 1.0;
        const double angle = uniform(-0.5, 0.5);  // off perpendicular
        const double vx = speed * std::sin(angle) * side;
        const double vy = speed * std::cos(angle) * side;
        Circle c{cross_x - vx * cross_t, -vy * cross_t, 0.25, vx, vy};
        c.person = true;
        ep.circles.push_back(c);
      }
      break;
    }
    case Scenario::ZSafeChange: {
      ep = random_episode(seed);
      ep.z_safe_change_time = uniform(2.0, 10.0);
      ep.z_safe_changed = std::min(1.0, ep.params.z_safe + uniform(0.1, 0.4));
      return ep;
    }
    case Scenario::Clutter:
    case Scenario::kCount:
      break;
  }
  ep.time_limit = 20.0 + 4.0 * std::hypot(ep.goal.x - ep.start.x, ep.goal.y - ep.start.y);
  return ep;
}

LoopConditions random_conditions(std::uint64_t seed, int max_delay_periods, double max_lag,
                                 double max_speed_error, int max_age_periods) {
  std::mt19937_64 rng(seed ^ 0x9e3779b97f4a7c15ULL);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  LoopConditions c;
  c.delay_periods = static_cast<int>(unit(rng) * (max_delay_periods + 1));
  c.velocity_lag = max_lag * unit(rng);
  c.speed_error = max_speed_error * (2.0 * unit(rng) - 1.0);
  c.scan_age_periods = static_cast<int>(unit(rng) * (max_age_periods + 1));
  return c;
}

}  // namespace safenav::controller::sim
