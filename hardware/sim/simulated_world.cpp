#include "hardware/sim/simulated_world.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>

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
      odom_rng_(config_.seed ^ 0x9e3779b97f4a7c15ULL) {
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
  move_people(0.0);  // sets the initial walking velocities
}

void SimulatedWorld::set_command(const Twist2& cmd) {
  if (!std::isfinite(cmd.v) || !std::isfinite(cmd.omega)) {
    command_ = {};  // a corrupt command means stop, as a real base would get no valid frame
  } else {
    command_ = cmd;
  }
  command_time_ = time_;
}

void SimulatedWorld::set_pose(const Pose2& pose) {
  if (!std::isfinite(pose.x) || !std::isfinite(pose.y) || !std::isfinite(pose.yaw)) {
    throw std::invalid_argument("set_pose: pose must be finite");
  }
  model_.reset({pose.x, pose.y, wrap_angle(pose.yaw)});
  odom_pose_ = model_.pose();
  command_ = {};
  collision_.reset();
  check_collision();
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
  // Events (physics steps, scan instants) are visited in time order so that a scan sees the
  // world exactly at its own instant, independent of how callers split dt.
  while (true) {
    if (next_scan_time_ <= time_ + 1e-12) {
      if (!latest_scan_) latest_scan_.emplace();
      scan_now(*latest_scan_);
      next_scan_time_ += config_.laser.scan_period;
      continue;
    }
    if (time_ >= end - 1e-12) break;
    const double h = std::min({config_.physics_step, end - time_, next_scan_time_ - time_});
    step(h);
  }
  time_ = std::max(time_, end);
}

void SimulatedWorld::step(double dt) {
  const Twist2 target = (collision_ || command_timed_out()) ? Twist2{} : command_;
  const Pose2 before = model_.pose();
  if (!collision_) model_.step(target, dt);  // a robot in contact stays put
  move_people(dt);
  time_ += dt;
  integrate_odometry(before, model_.pose());
  if (!collision_) check_collision();
}

void SimulatedWorld::integrate_odometry(const Pose2& before, const Pose2& after) {
  const OdometryNoise& n = config_.odometry_noise;
  const double c = std::cos(before.yaw), s = std::sin(before.yaw);
  double ds = c * (after.x - before.x) + s * (after.y - before.y);
  double dyaw = wrap_angle(after.yaw - before.yaw);
  if (n.linear_stddev > 0.0)
    ds *= 1.0 + std::normal_distribution<double>(0, n.linear_stddev)(odom_rng_);
  if (n.angular_stddev > 0.0)
    dyaw *= 1.0 + std::normal_distribution<double>(0, n.angular_stddev)(odom_rng_);
  const double mid = odom_pose_.yaw + 0.5 * dyaw;
  odom_pose_.x += ds * std::cos(mid);
  odom_pose_.y += ds * std::sin(mid);
  odom_pose_.yaw = wrap_angle(odom_pose_.yaw + dyaw);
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
  s.odom_pose = odom_pose_;
  s.velocity = model_.velocity();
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
}

}  // namespace safenav::hardware::sim
