#include "hardware/rmp/rmp_model.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "hardware/rmp/status_words.hpp"
#include "hardware/sim/velocity_lag.hpp"

namespace safenav::hardware::rmp {
namespace {

class UnicyclePlant final : public RmpPlant {
 public:
  explicit UnicyclePlant(const RmpModelParams& p) : params_(p), model_(limits(1.0)) {}
  void step(const Twist2& target, double dt) override { model_.step(target, dt); }
  Pose2 pose() const override { return model_.pose(); }
  Twist2 velocity() const override { return model_.velocity(); }
  void set_acceleration_scale(double scale) override {
    model_ = controller::UnicycleModel(limits(scale), model_.pose(), model_.velocity());
  }

 private:
  controller::UnicycleLimits limits(double scale) const {
    controller::UnicycleLimits l;
    l.max_forward_speed = rmp200::kMaxVelocityCounts / rmp200::kCountsPerMps;
    l.max_reverse_speed = l.max_forward_speed;
    l.max_yaw_rate = rmp200::kMaxTurnCounts / rmp200::kTurnCountsPerRadPerSec;
    l.max_linear_acceleration = params_.linear_acceleration * scale;
    l.max_angular_acceleration = params_.angular_acceleration * scale;
    return l;
  }

  RmpModelParams params_;
  controller::UnicycleModel model_;
};

std::int16_t to_i16(double counts) {
  return static_cast<std::int16_t>(std::lround(std::clamp(counts, -32768.0, 32767.0)));
}

/// Low 32 bits of an accumulated count, as the base's free-running integrator would show it.
std::uint32_t wrap32(double counts) {
  return static_cast<std::uint32_t>(static_cast<std::int64_t>(std::llround(counts)));
}

std::uint16_t to_u16(double counts) {
  return static_cast<std::uint16_t>(std::lround(std::clamp(counts, 0.0, 65535.0)));
}

}  // namespace

std::unique_ptr<RmpPlant> make_unicycle_plant(const RmpModelParams& params) {
  return std::make_unique<UnicyclePlant>(params);
}

RmpModelParams RmpModelParams::ideal() {
  RmpModelParams p;
  p.command_delay = 0.0;
  p.velocity_time_constant = 0.0;
  p.odometry = sim::SimulationConfig::ideal().odometry_noise;
  return p;
}

void validate(const RmpModelParams& p) {
  auto positive = [](const char* field, double v, const char* unit) {
    if (!std::isfinite(v) || v <= 0.0) {
      std::ostringstream msg;
      msg << field << " = " << v << " " << unit << " is invalid: must be > 0";
      throw std::invalid_argument(msg.str());
    }
  };
  positive("linear_acceleration", p.linear_acceleration, "m/s^2");
  positive("angular_acceleration", p.angular_acceleration, "rad/s^2");
  positive("command_timeout", p.command_timeout, "s");
  positive("base_battery_voltage", p.base_battery_voltage, "V");
  positive("ui_battery_voltage", p.ui_battery_voltage, "V");
  auto in = [](const char* field, double v, double lo, double hi, const char* unit) {
    if (!std::isfinite(v) || v < lo || v > hi) {
      std::ostringstream msg;
      msg << field << " = " << v << " " << unit << " is invalid: must be in [" << lo << ", " << hi
          << "]";
      throw std::invalid_argument(msg.str());
    }
  };
  in("command_delay", p.command_delay, 0.0, 1.0, "s");
  in("velocity_time_constant", p.velocity_time_constant, 0.0, 10.0, "s");
  sim::SimulationConfig odometry_check = sim::SimulationConfig::ideal();
  odometry_check.odometry_noise = p.odometry;
  odometry_check.validate();  // names the field: odometry_noise.<field>
  if (p.initial_mode == OperationalMode::PowerDown) {
    throw std::invalid_argument(
        "initial_mode = power_down is invalid: must be disabled, tractor or balance");
  }
}

RmpModel::RmpModel(RmpModelParams params, std::unique_ptr<RmpPlant> plant)
    : params_((validate(params), params)),
      plant_(plant ? std::move(plant) : make_unicycle_plant(params_)),
      odometry_(params_.odometry, params_.seed),
      mode_(params.initial_mode),
      base_volts_(params.base_battery_voltage),
      ui_volts_(params.ui_battery_voltage) {
  fore_aft_counts_ = static_cast<std::int32_t>(params.initial_fore_aft);
  yaw_counts_ = static_cast<std::int32_t>(params.initial_yaw);
  left_counts_ = right_counts_ = static_cast<std::int32_t>(params.initial_wheels);
  status_.build_id = params.build_id;
  status_.cu_mode = 0x0005;  // as in the ORCA trace (slot 0 of 0x0680)
  refresh_status();
}

void RmpModel::inject_status_words(std::uint16_t word1, std::uint16_t word2) {
  injected_word1_ = word1;
  injected_word2_ = word2;
  refresh_status();
}

void RmpModel::set_batteries(double base_volts, double ui_volts) {
  base_volts_ = base_volts;
  ui_volts_ = ui_volts;
  refresh_status();
}

void RmpModel::on_frame(const CanFrame& frame, double t) {
  if (frame.id == can_id::kShutdown) {
    ++counters_.shutdowns;
    mode_ = OperationalMode::Disabled;
    return;
  }
  const auto cmd = decode_command(frame);
  if (!cmd) return;
  ++counters_.commands;
  command_ = cmd->motion;  // 0x0407 echoes it at once: the CU has it; the drives follow later
  if (params_.command_delay > 0.0) {
    in_flight_.push({t, motion_from_counts(command_)});
  } else {
    acting_ = motion_from_counts(command_);
  }
  last_command_time_ = t;
  timed_out_ = false;
  if (cmd->config_id != 0) apply_config(cmd->config_id, cmd->parameter);
}

void RmpModel::apply_config(std::uint16_t id, std::uint16_t p) {
  if (apply_config_value(id, p)) {
    ++counters_.configs_applied;
  } else {
    ++counters_.configs_rejected;
  }
}

bool RmpModel::apply_config_value(std::uint16_t id, std::uint16_t p) {
  switch (static_cast<ConfigId>(id)) {
    case ConfigId::MaxVelocityScale:
      if (p > 16) return false;
      velocity_scale_ = p / 16.0;
      return true;
    case ConfigId::MaxAccelerationScale:
      if (p > 16) return false;
      acceleration_scale_ = p / 16.0;
      // A zero scale would leave the base unable to stop; keep one 1/16 step.
      plant_->set_acceleration_scale(std::max(acceleration_scale_, 1.0 / 16.0));
      return true;
    case ConfigId::MaxTurnScale:
      if (p > 16) return false;
      turn_scale_ = p / 16.0;
      return true;
    case ConfigId::CurrentLimitScale:
      if (p > 256) return false;
      current_limit_scale_ = p / 256.0;
      return true;
    case ConfigId::GainSchedule:
      if (p > 2) return false;
      gain_ = static_cast<GainSchedule>(p);
      return true;
    case ConfigId::BalanceLockout:
      if (p > 1) return false;
      balance_lockout_ = p == 1;
      return true;
    case ConfigId::OperationalMode:
      if (p == 1)
        mode_ = OperationalMode::Tractor;
      else if (p == 2 && !balance_lockout_)
        mode_ = OperationalMode::Balance;
      else if (p == 3)
        mode_ = OperationalMode::Disabled;  // powered down
      else
        return false;
      return true;
    case ConfigId::ResetIntegrators:
      if (p == 0 || (p & ~integrator_bits::kAll) != 0) return false;
      if ((p & integrator_bits::kRightWheel) != 0) right_counts_ = 0;
      if ((p & integrator_bits::kLeftWheel) != 0) left_counts_ = 0;
      if ((p & integrator_bits::kYaw) != 0) yaw_counts_ = 0;
      if ((p & integrator_bits::kForeAft) != 0) fore_aft_counts_ = 0;
      return true;
    case ConfigId::None:
      break;
  }
  return false;
}

void RmpModel::step(double dt, double t) {
  if (!timed_out_ && t - last_command_time_ > params_.command_timeout) {
    timed_out_ = true;  // "slowed to zero": ramp down at the deceleration limit
    ++counters_.timeouts;
    command_ = {};
    acting_ = {};
    in_flight_.clear();
  }
  // The velocity loop samples what has got through the drives by the start of this frame.
  while (!in_flight_.empty() && in_flight_.front().sent + params_.command_delay <= t - dt + 1e-9) {
    acting_ = in_flight_.front().command;
    in_flight_.pop();
  }
  const bool driving = mode_ == OperationalMode::Tractor || mode_ == OperationalMode::Balance;
  Twist2 target;
  if (driving && !timed_out_) target = {acting_.v * velocity_scale_, acting_.omega * turn_scale_};
  const Pose2 before = plant_->pose();
  const Twist2 v_before = plant_->velocity();
  move_plant(target, dt);
  double ds = 0.0, dyaw = 0.0;
  if (odometry_.systematic()) {
    const auto measured = odometry_.measure(before, plant_->pose(), dt);
    ds = measured.distance;
    dyaw = measured.yaw;
  } else {
    // Distance along the path: the plant slews linearly within a frame, so the mean of the
    // start and end speeds is exact unless the target is reached part-way (error < a dt^2 / 8).
    ds = 0.5 * (v_before.v + plant_->velocity().v) * dt;
    dyaw = wrap_angle(plant_->pose().yaw - before.yaw);
  }

  const double half_track = 0.5 * rmp200::kWheelSeparation;
  fore_aft_counts_ += ds * rmp200::kCountsPerMetre;
  yaw_counts_ += dyaw / (2.0 * std::numbers::pi) * rmp200::kCountsPerRevolution;
  left_counts_ += (ds - dyaw * half_track) * rmp200::kCountsPerMetre;
  right_counts_ += (ds + dyaw * half_track) * rmp200::kCountsPerMetre;
  ++status_.servo_frames;
  refresh_status();
}

void RmpModel::move_plant(const Twist2& target, double dt) {
  const double tau = params_.velocity_time_constant;
  if (tau <= 0.0) {
    plant_->step(target, dt);
    return;
  }
  // dv/dt = (target − v) / τ per axis, exact over 1 ms sub-steps; the plant's acceleration
  // limits clip it. The target is within the hardware envelope already (scaled counts).
  const int n = std::max(1, static_cast<int>(std::ceil(dt / 1e-3)));
  const double h = dt / n;
  const double k = -std::expm1(-h / tau);
  for (int i = 0; i < n; ++i) {
    const Twist2 v = plant_->velocity();
    plant_->step({sim::lag_toward(v.v, target.v, k), sim::lag_toward(v.omega, target.omega, k)}, h);
  }
}

void RmpModel::refresh_status() {
  RawStatus& s = status_;
  const Twist2 vel = odometry_.reported_velocity(plant_->velocity());
  const double half_track = 0.5 * rmp200::kWheelSeparation;
  s.left_wheel_velocity = to_i16((vel.v - vel.omega * half_track) * rmp200::kCountsPerMps);
  s.right_wheel_velocity = to_i16((vel.v + vel.omega * half_track) * rmp200::kCountsPerMps);
  s.yaw_rate = to_i16(vel.omega * rmp200::kCountsPerRad);
  s.left_wheel_displacement = wrap32(left_counts_);
  s.right_wheel_displacement = wrap32(right_counts_);
  s.fore_aft_displacement = wrap32(fore_aft_counts_);
  s.yaw_displacement = wrap32(yaw_counts_);
  s.operational_mode = static_cast<std::uint16_t>(mode_);
  s.gain_schedule = static_cast<std::uint16_t>(gain_);
  s.ui_battery = to_u16((ui_volts_ - 1.4) / 0.0125);
  s.base_battery = to_u16(base_volts_ * 4.0);
  s.velocity_command = command_.velocity;
  s.turn_command = command_.turn;
  const bool driving = mode_ == OperationalMode::Tractor || mode_ == OperationalMode::Balance;
  std::uint16_t w1 = driving ? word1::kMotorsEnabled : 0;
  if (mode_ == OperationalMode::Balance) w1 |= word1::kBalanceMode;
  s.status_word1 = w1 | injected_word1_;
  s.status_word2 = injected_word2_;
}

}  // namespace safenav::hardware::rmp
