#include "hardware/sim/simulated_world.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "hardware/sim/velocity_lag.hpp"

namespace safenav::hardware::sim {
namespace {

std::string format_point(double x, double y) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(2);
  s << "(" << x << ", " << y << ") m";
  return s.str();
}

}  // namespace

SimulatedWorld::SimulatedWorld(const maps::OccupancyMap& map, SimulationConfig config)
    : map_(&map),
      config_((config.validate(), std::move(config))),
      model_(config_.limits),
      laser_(
          map, config_.laser, config_.laser_noise, config_.seed,
          config_.unknown_cells_block ? maps::UnknownPolicy::Blocking : maps::UnknownPolicy::Free),
      odometry_(config_.odometry_noise, config_.seed),
      sweep_(config_.laser, config_.laser_noise, config_.laser_timing, config_.seed) {
  for (const auto& p : config_.people) {
    maps::MovingCircle c;
    c.x = p.start.x;
    c.y = p.start.y;
    c.radius = p.radius;
    if (p.motion == PersonConfig::Motion::Bounce) {
      c.vx = p.velocity.x;
      c.vy = p.velocity.y;
    }
    people_.push_back(c);
    next_waypoint_.push_back(0);
  }
  people_before_ = people_;
  move_people(0.0);  // sets the initial walking velocities
}

void SimulatedWorld::set_command(const Twist2& cmd) {
  // A corrupt command means stop, as a real base would get no valid frame.
  const Twist2 c = std::isfinite(cmd.v) && std::isfinite(cmd.omega) ? cmd : Twist2{};
  if (config_.response.command_delay > 0.0) {
    in_flight_.push({time_, c});
    return;
  }
  command_ = c;
  command_time_ = time_;
}

void SimulatedWorld::set_pose(const Pose2& pose) {
  if (!std::isfinite(pose.x) || !std::isfinite(pose.y) || !std::isfinite(pose.yaw)) {
    throw std::invalid_argument("set_pose: pose must be finite");
  }
  model_.reset({pose.x, pose.y, wrap_angle(pose.yaw)});
  odometry_.reset(model_.pose());
  command_ = {};
  in_flight_.clear();
  sweep_.clear();  // a teleport: the sweep in progress would mix two places
  collision_.reset();
  check_collision();
}

void SimulatedWorld::kidnap(const Pose2& pose) {
  const Pose2 odometry = odometry_.pose();
  set_pose(pose);
  odometry_.reset(odometry);
}

void SimulatedWorld::set_map(const maps::OccupancyMap& map, const Pose2& pose) {
  if (!std::isfinite(pose.x) || !std::isfinite(pose.y) || !std::isfinite(pose.yaw)) {
    throw std::invalid_argument("set_map: pose must be finite");
  }
  // Same geometry, noise and seed: only the world the rays and the footprint meet changes.
  laser_ = maps::LaserSimulator(
      map, config_.laser, config_.laser_noise, config_.seed,
      config_.unknown_cells_block ? maps::UnknownPolicy::Blocking : maps::UnknownPolicy::Free);
  map_ = &map;
  set_pose(pose);
}

void SimulatedWorld::clear_collision() { collision_.reset(); }

bool SimulatedWorld::command_timed_out() const {
  return time_ - command_time_ > config_.command_timeout;
}

Pose2 SimulatedWorld::laser_pose() const { return compose(model_.pose(), config_.laser_mount); }

void SimulatedWorld::advance(double dt) {
  if (!std::isfinite(dt) || dt < 0.0) {
    throw std::invalid_argument("advance: dt = " + std::to_string(dt) +
                                " s is invalid: must be finite and >= 0");
  }
  const double end = time_ + dt;
  const double delay = config_.response.command_delay;
  // Events (physics steps, scan starts and ends, command arrivals, scan deliveries) are visited
  // in time order so that each happens at its own instant, independent of how callers split dt.
  while (true) {
    if (next_scan_time_ <= time_ + 1e-12) {
      begin_scan();
      next_scan_time_ += config_.laser.scan_period;
      continue;
    }
    if (sweep_.next_delivery() <= time_ + 1e-12) {
      sweep_.deliver(time_, latest_scan_);
      continue;
    }
    if (time_ >= end - 1e-12) break;
    double h = std::min({config_.physics_step, end - time_, next_scan_time_ - time_});
    if (!in_flight_.empty()) h = std::min(h, in_flight_.front().sent + delay - time_);
    if (sweep_.measuring()) h = std::min(h, sweep_.sweep_end() - time_);
    h = std::min(h, sweep_.next_delivery() - time_);
    step(std::max(h, 0.0));
  }
  time_ = std::max(time_, end);
}

void SimulatedWorld::begin_scan() {
  const LaserTiming& timing = config_.laser_timing;
  if (!timing.sweep && timing.delivery_latency == 0.0) {  // the ideal laser: at once, now
    if (!latest_scan_) latest_scan_.emplace();
    scan_now(*latest_scan_);
    return;
  }
  if (!timing.sweep) {
    scan_now(sweep_.next_slot());
    sweep_.commit(time_ + timing.delivery_latency);
    return;
  }
  sweep_.begin(time_, scan_sequence_++);
  const Pose2 here = laser_pose();
  sweep_.measure(laser_, time_, here, people_, time_, here, people_);  // the beam at time_
}

void SimulatedWorld::step(double dt) {
  // Commands whose flight is over reach the base at the start of this step (advance() ends a
  // step at each arrival, so this is their exact arrival instant).
  const double delay = config_.response.command_delay;
  while (!in_flight_.empty() && in_flight_.front().sent + delay <= time_ + 1e-12) {
    command_ = in_flight_.front().command;
    command_time_ = in_flight_.front().sent + delay;
    in_flight_.pop();
  }
  const Twist2 target = (collision_ || command_timed_out()) ? Twist2{} : command_;
  const Pose2 before = model_.pose();
  const bool measuring = sweep_.measuring();
  Pose2 laser_before;
  if (measuring) {
    laser_before = laser_pose();
    std::copy(people_.begin(), people_.end(), people_before_.begin());
  }
  if (!collision_) move_base(target, dt);  // a robot in contact stays put
  move_people(dt);
  const double t0 = time_;
  time_ += dt;
  odometry_.integrate(before, model_.pose(), dt);
  if (!collision_) check_collision();
  if (measuring) {
    sweep_.measure(laser_, t0, laser_before, people_before_, time_, laser_pose(), people_);
  }
}

void SimulatedWorld::move_base(const Twist2& target, double dt) {
  const double tau = config_.response.velocity_time_constant;
  if (tau <= 0.0) {
    model_.step(target, dt);
    return;
  }
  // Each axis' velocity loop: dv/dt = (target − v) / τ, exact over each 1 ms sub-step, and the
  // model's acceleration limits clip it (a saturated drive).
  const controller::UnicycleLimits& l = config_.limits;
  const Twist2 goal{std::clamp(target.v, -l.max_reverse_speed, l.max_forward_speed),
                    std::clamp(target.omega, -l.max_yaw_rate, l.max_yaw_rate)};
  const int n = std::max(1, static_cast<int>(std::ceil(dt / 1e-3)));
  const double h = dt / n;
  const double k = -std::expm1(-h / tau);  // 1 − e^{−h/τ}
  for (int i = 0; i < n; ++i) {
    const Twist2 v = model_.velocity();
    model_.step({lag_toward(v.v, goal.v, k), lag_toward(v.omega, goal.omega, k)}, h);
  }
}

void SimulatedWorld::move_people(double dt) {
  for (std::size_t i = 0; i < people_.size(); ++i) {
    const PersonConfig& cfg = config_.people[i];
    maps::MovingCircle& p = people_[i];
    switch (cfg.motion) {
      case PersonConfig::Motion::Still:
        p.vx = p.vy = 0.0;
        break;
      case PersonConfig::Motion::Waypoints: {
        double budget = cfg.speed * dt;  // [m] left to walk this step, possibly past waypoints
        bool walking = false;
        for (std::size_t hop = 0; hop <= cfg.waypoints.size() && !cfg.waypoints.empty(); ++hop) {
          const Point2& w = cfg.waypoints[next_waypoint_[i]];
          const double dx = w.x - p.x, dy = w.y - p.y, d = std::hypot(dx, dy);
          if (d > budget) {
            p.vx = cfg.speed * dx / d;
            p.vy = cfg.speed * dy / d;
            p.x += budget * dx / d;
            p.y += budget * dy / d;
            walking = true;
            break;
          }
          p.x = w.x;
          p.y = w.y;
          budget -= d;
          next_waypoint_[i] = (next_waypoint_[i] + 1) % cfg.waypoints.size();
        }
        if (!walking) p.vx = p.vy = 0.0;  // every waypoint is here: stand still
        break;
      }
      case PersonConfig::Motion::Bounce: {
        int col = 0, row = 0;
        if (disc_blocked(p.x + p.vx * dt, p.y, p.radius, &col, &row))
          p.vx = -p.vx;
        else
          p.x += p.vx * dt;
        if (disc_blocked(p.x, p.y + p.vy * dt, p.radius, &col, &row))
          p.vy = -p.vy;
        else
          p.y += p.vy * dt;
        break;
      }
    }
  }
}

bool SimulatedWorld::disc_blocked(double x, double y, double radius, int* col, int* row) const {
  // Work in grid coordinates [cells]: the map origin may be rotated, distances are preserved.
  const maps::GridFrame& f = map_->frame();
  const maps::Point2 g = f.world_to_grid(x, y);
  const double r = radius / f.resolution;
  const int c0 = static_cast<int>(std::floor(g.x - r)), c1 = static_cast<int>(std::floor(g.x + r));
  const int r0 = static_cast<int>(std::floor(g.y - r)), r1 = static_cast<int>(std::floor(g.y + r));
  for (int rr = r0; rr <= r1; ++rr) {
    for (int c = c0; c <= c1; ++c) {
      // Nearest point of the cell square to the disc centre.
      const double nx = std::clamp(g.x, double(c), c + 1.0),
                   ny = std::clamp(g.y, double(rr), rr + 1.0);
      // Squared distances: this runs for every cell under the disc in every physics step, and
      // std::hypot's overflow-safe path cost 5 % of an offline mission.
      const double dx = nx - g.x, dy = ny - g.y;
      if (dx * dx + dy * dy > r * r) continue;
      bool blocked = true;  // outside the map counts as a wall
      if (f.contains(c, rr)) {
        const maps::CellState s = map_->at(c, rr);
        blocked = s == maps::CellState::Occupied ||
                  (s == maps::CellState::Unknown && config_.unknown_cells_block);
      }
      if (blocked) {
        *col = c;
        *row = rr;
        return true;
      }
    }
  }
  return false;
}

void SimulatedWorld::check_collision() {
  const Pose2& pose = model_.pose();
  int col = 0, row = 0;
  if (disc_blocked(pose.x, pose.y, config_.robot_radius, &col, &row)) {
    const maps::Point2 c = map_->cell_center(col, row);
    collision_ =
        Collision{time_, pose,
                  std::string(map_->contains(col, row) ? "blocking cell at " : "map edge at ") +
                      format_point(c.x, c.y)};
  } else {
    for (std::size_t i = 0; i < people_.size(); ++i) {
      const auto& p = people_[i];
      if (std::hypot(p.x - pose.x, p.y - pose.y) < p.radius + config_.robot_radius) {
        collision_ =
            Collision{time_, pose, "person " + std::to_string(i) + " at " + format_point(p.x, p.y)};
        break;
      }
    }
  }
  if (collision_) {
    model_.reset(collision_->pose);  // contact stops the base at once
  }
}

BaseState SimulatedWorld::base_state() const {
  BaseState s;
  s.stamp = time_;
  s.odom_pose = odometry_.pose();
  s.velocity = odometry_.reported_velocity(model_.velocity());
  s.last_command = command_timed_out() ? Twist2{} : command_;
  s.link = LinkState::Ok;
  s.motors_enabled = true;
  s.mode = "simulated";
  if (collision_) {
    s.faults.push_back("collision at t = " + std::to_string(collision_->time) + " s with " +
                       collision_->what + "; base stopped");
  }
  return s;
}

void SimulatedWorld::scan_now(LaserScan& out) {
  const maps::LaserGeometry& g = config_.laser;
  out.ranges.resize(static_cast<std::size_t>(g.beams()));
  laser_.scan(laser_pose(), people_, out.ranges);
  out.sequence = scan_sequence_++;
  out.stamp = time_;
  out.angle_min = g.angle_min();
  out.angle_increment = g.angle_increment();
  out.scan_period = g.scan_period;
  out.range_min = g.range_min;
  out.range_max = g.range_max;
  out.time_increment = 0.0;  // one robot pose for all beams (people still move along the sweep)
}

}  // namespace safenav::hardware::sim
