#include "hardware/sim/simulation_config.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace safenav::hardware::sim {
namespace {

[[noreturn]] void reject(const std::string& field, double value, const char* unit,
                         const std::string& rule) {
  std::ostringstream s;
  s << field << " = " << value << " " << unit << " is invalid: " << rule;
  throw std::invalid_argument(s.str());
}

void require(bool ok, const std::string& field, double value, const char* unit,
             const std::string& rule) {
  if (!ok || !std::isfinite(value)) reject(field, value, unit, rule);
}

}  // namespace

controller::UnicycleLimits default_operating_limits() {
  controller::UnicycleLimits l;
  l.max_forward_speed = 1.0;
  l.max_reverse_speed = 0.3;
  l.max_yaw_rate = 1.5;
  l.max_linear_acceleration = 1.0;
  l.max_angular_acceleration = 3.0;
  return l;
}

SimulationConfig SimulationConfig::ideal() {
  SimulationConfig c;
  c.response = {.command_delay = 0.0, .velocity_time_constant = 0.0};
  c.odometry_noise = {};
  c.odometry_noise.left_wheel_scale_error = 0.0;
  c.odometry_noise.right_wheel_scale_error = 0.0;
  c.odometry_noise.wheel_separation_error = 0.0;
  c.odometry_noise.yaw_drift_rate = 0.0;
  c.odometry_noise.slip_rate = 0.0;
  c.odometry_noise.slip_yaw_stddev = 0.0;
  c.odometry_noise.slip_distance_stddev = 0.0;
  c.laser_timing = {.sweep = false, .delivery_latency = 0.0};
  return c;
}

void SimulationConfig::validate() const {
  const std::string hw = std::to_string(kRmp200MaxSpeed);
  try {
    controller::validate(limits);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("limits.") + e.what());
  }
  require(limits.max_forward_speed <= kRmp200MaxSpeed, "limits.max_forward_speed",
          limits.max_forward_speed, "m/s", "must be <= " + hw + " (RMP 200 hardware maximum)");
  require(limits.max_reverse_speed <= kRmp200MaxSpeed, "limits.max_reverse_speed",
          limits.max_reverse_speed, "m/s", "must be <= " + hw + " (RMP 200 hardware maximum)");
  require(command_timeout > 0.0, "command_timeout", command_timeout, "s", "must be > 0");
  require(physics_step > 0.0 && physics_step <= 0.05, "physics_step", physics_step, "s",
          "must be in (0, 0.05]");
  require(robot_radius > 0.0, "robot_radius", robot_radius, "m", "must be > 0");
  require(std::isfinite(laser_mount.y) && std::isfinite(laser_mount.yaw), "laser_mount.x",
          laser_mount.x, "m", "laser_mount must be finite");
  require(laser.scan_period > 0.0, "laser.scan_period", laser.scan_period, "s", "must be > 0");
  require(laser.last_step >= laser.first_step, "laser.last_step", laser.last_step, "steps",
          "must be >= laser.first_step");
  require(laser.steps_per_revolution > 0, "laser.steps_per_revolution", laser.steps_per_revolution,
          "steps", "must be > 0");
  require(odometry_noise.linear_stddev >= 0.0, "odometry_noise.linear_stddev",
          odometry_noise.linear_stddev, "", "must be >= 0");
  require(odometry_noise.angular_stddev >= 0.0, "odometry_noise.angular_stddev",
          odometry_noise.angular_stddev, "", "must be >= 0");
  const OdometryNoise& o = odometry_noise;
  require(o.left_wheel_scale_error > -0.5 && o.left_wheel_scale_error < 0.5,
          "odometry_noise.left_wheel_scale_error", o.left_wheel_scale_error, "",
          "must be in (-0.5, 0.5)");
  require(o.right_wheel_scale_error > -0.5 && o.right_wheel_scale_error < 0.5,
          "odometry_noise.right_wheel_scale_error", o.right_wheel_scale_error, "",
          "must be in (-0.5, 0.5)");
  require(o.wheel_separation > 0.0, "odometry_noise.wheel_separation", o.wheel_separation, "m",
          "must be > 0");
  require(o.wheel_separation_error > -0.5 && o.wheel_separation_error < 0.5,
          "odometry_noise.wheel_separation_error", o.wheel_separation_error, "",
          "must be in (-0.5, 0.5)");
  require(true, "odometry_noise.yaw_drift_rate", o.yaw_drift_rate, "rad/s", "must be finite");
  require(o.slip_rate >= 0.0, "odometry_noise.slip_rate", o.slip_rate, "1/m", "must be >= 0");
  require(o.slip_yaw_stddev >= 0.0, "odometry_noise.slip_yaw_stddev", o.slip_yaw_stddev, "rad",
          "must be >= 0");
  require(o.slip_distance_stddev >= 0.0, "odometry_noise.slip_distance_stddev",
          o.slip_distance_stddev, "m", "must be >= 0");
  // An upper bound keeps the command FIFO (fixed capacity) and the scan queue small.
  require(response.command_delay >= 0.0 && response.command_delay <= 1.0, "response.command_delay",
          response.command_delay, "s", "must be in [0, 1]");
  require(response.velocity_time_constant >= 0.0 && response.velocity_time_constant <= 10.0,
          "response.velocity_time_constant", response.velocity_time_constant, "s",
          "must be in [0, 10]");
  require(laser_timing.delivery_latency >= 0.0 && laser_timing.delivery_latency <= 1.0,
          "laser_timing.delivery_latency", laser_timing.delivery_latency, "s", "must be in [0, 1]");
  for (std::size_t i = 0; i < people.size(); ++i) {
    const PersonConfig& p = people[i];
    const std::string f = "people[" + std::to_string(i) + "].";
    require(p.radius > 0.0, f + "radius", p.radius, "m", "must be > 0");
    require(std::isfinite(p.start.y), f + "start.x", p.start.x, "m", "start must be finite");
    require(p.speed >= 0.0, f + "speed", p.speed, "m/s", "must be >= 0");
    require(std::isfinite(p.velocity.y), f + "velocity.x", p.velocity.x, "m/s",
            "velocity must be finite");
    for (std::size_t k = 0; k < p.waypoints.size(); ++k) {
      require(std::isfinite(p.waypoints[k].y), f + "waypoints[" + std::to_string(k) + "].x",
              p.waypoints[k].x, "m", "waypoints must be finite");
    }
  }
}

}  // namespace safenav::hardware::sim
