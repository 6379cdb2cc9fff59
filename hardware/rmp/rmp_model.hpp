#pragma once
// The emulated RMP 200 itself, without I/O: obeys 0x0413 (motion + configuration) and 0x0412,
// zeroes motion 0.4 s after the last command (ramping down at its deceleration limit), passes
// each command to its velocity loop after the drives' delay, follows it with a first-order lag
// and acceleration limits, reads its odometry through imperfect wheels, and produces the wire
// status of each 10 ms servo frame. Deterministic: the caller supplies time (and the seed).

#include <cstdint>
#include <memory>

#include "controller/pose.hpp"
#include "controller/unicycle_model.hpp"
#include "hardware/rmp/can_frame.hpp"
#include "hardware/rmp/command_codec.hpp"
#include "hardware/rmp/rmp_constants.hpp"
#include "hardware/rmp/status_codec.hpp"
#include "hardware/sim/command_fifo.hpp"
#include "hardware/sim/wheel_odometry.hpp"

namespace safenav::hardware::rmp {

struct RmpModelParams {
  double linear_acceleration{1.0};   ///< [m/s^2] at acceleration scale 1 (not published by
                                     ///< Segway; chosen for the emulator, see docs/hardware.md)
  double angular_acceleration{3.0};  ///< [rad/s^2] at acceleration scale 1
  double command_timeout{rmp200::kCommandTimeout};  ///< [s]
  double base_battery_voltage{76.0};                ///< [V] (ORCA trace)
  double ui_battery_voltage{9.3};                   ///< [V]
  std::uint16_t build_id{0x07F0};                   ///< firmware build (ORCA trace)
  OperationalMode initial_mode{OperationalMode::Tractor};
  /// Integrator start values [counts]: non-zero values exercise the 32-bit wrap.
  std::uint32_t initial_fore_aft{0};
  std::uint32_t initial_yaw{0};
  std::uint32_t initial_wheels{0};
  /// [s] from a motion frame's arrival to the base's velocity loop acting on it, beyond the
  /// emulator's own wait for the next 10 ms servo frame (the real link, pty or CAN, adds its
  /// own latency): the motor drives. Part of the simulator's 50 ms chain (docs/hardware.md).
  double command_delay{0.02};
  /// [s] first-order time constant of the velocity loop (0 = acceleration limits only).
  double velocity_time_constant{0.15};
  /// Wheel-scale, wheel-separation, yaw-drift and slip errors of the integrators the base
  /// reports (the simulator's model and defaults; the multiplicative noise fields are ignored).
  sim::OdometryNoise odometry{};
  std::uint64_t seed{1};  ///< slip events

  /// Commands act at once with no lag; the integrators read the true motion (the emulator as it
  /// was before the realistic models).
  static RmpModelParams ideal();
};

/// Throws std::invalid_argument naming the bad field.
void validate(const RmpModelParams& params);

/// What moves when the emulated base obeys: by default its own acceleration-limited unicycle;
/// the device emulator plugs in a shared simulated world instead.
class RmpPlant {
 public:
  virtual ~RmpPlant() = default;
  /// Slews toward `target` (already scaled, zero after a timeout) for `dt` [s].
  virtual void step(const Twist2& target, double dt) = 0;
  virtual Pose2 pose() const = 0;
  virtual Twist2 velocity() const = 0;
  /// The base's acceleration scale (config 11) in [1/16, 1]; a plant may ignore it.
  virtual void set_acceleration_scale(double scale) = 0;
};

/// controller::UnicycleModel with the RMP 200 speed limits and `params`' accelerations.
std::unique_ptr<RmpPlant> make_unicycle_plant(const RmpModelParams& params);

struct RmpModelCounters {
  std::uint64_t commands{0};  ///< 0x0413 frames obeyed
  std::uint64_t configs_applied{0};
  std::uint64_t configs_rejected{0};  ///< unknown id, bad parameter, balance while locked out
  std::uint64_t shutdowns{0};         ///< 0x0412 frames
  std::uint64_t timeouts{0};          ///< times the 0.4 s command timeout fired
};

class RmpModel {
 public:
  /// `plant` = nullptr: make_unicycle_plant(params).
  explicit RmpModel(RmpModelParams params = {}, std::unique_ptr<RmpPlant> plant = nullptr);

  /// Applies a host frame received at host time `t` [s]; other ids are ignored.
  void on_frame(const CanFrame& frame, double t);

  /// Advances one servo frame of `dt` [s] ending at host time `t` [s].
  void step(double dt, double t);

  /// The wire status of the current servo frame.
  const RawStatus& status() const { return status_; }

  /// Sets extra CU status flags (e.g. e-stop) ORed into words 1 and 2.
  void inject_status_words(std::uint16_t word1, std::uint16_t word2);
  void set_batteries(double base_volts, double ui_volts);

  // Ground truth, for tests and the simulated world.
  Pose2 pose() const { return plant_->pose(); }
  Twist2 velocity() const { return plant_->velocity(); }
  OperationalMode mode() const { return mode_; }
  double velocity_scale() const { return velocity_scale_; }
  double acceleration_scale() const { return acceleration_scale_; }
  double turn_scale() const { return turn_scale_; }
  double current_limit_scale() const { return current_limit_scale_; }
  GainSchedule gain() const { return gain_; }
  bool balance_locked_out() const { return balance_lockout_; }
  bool timed_out() const { return timed_out_; }
  double last_command_time() const { return last_command_time_; }
  const RmpModelCounters& counters() const { return counters_; }

 private:
  void apply_config(std::uint16_t id, std::uint16_t parameter);
  /// False for an unknown id or an out-of-range parameter (the base ignores both).
  bool apply_config_value(std::uint16_t id, std::uint16_t parameter);
  void refresh_status();

  void move_plant(const Twist2& target, double dt);

  RmpModelParams params_;
  RawStatus status_;
  std::unique_ptr<RmpPlant> plant_;
  sim::WheelOdometry odometry_;
  sim::CommandFifo in_flight_;  // motion received, not yet at the velocity loop
  Twist2 acting_;               // [m/s, rad/s] the motion the velocity loop follows
  MotionCounts command_;
  double last_command_time_{-1e9};
  bool timed_out_{true};
  OperationalMode mode_;
  double velocity_scale_{1.0};
  double acceleration_scale_{1.0};
  double turn_scale_{1.0};
  double current_limit_scale_{1.0};
  GainSchedule gain_{GainSchedule::Light};
  bool balance_lockout_{false};
  double fore_aft_counts_{0.0};  // accumulated [counts]; wrapped to 32 bits on output
  double yaw_counts_{0.0};
  double left_counts_{0.0};
  double right_counts_{0.0};
  std::uint16_t injected_word1_{0};
  std::uint16_t injected_word2_{0};
  double base_volts_;
  double ui_volts_;
  RmpModelCounters counters_;
};

}  // namespace safenav::hardware::rmp
