#pragma once
// The Segway RMP 200 driver: a MobileBase over an RmpTransport (USB serial or SocketCAN).
// Its own I/O thread sends 0x0413 at a steady rate (50 Hz default, inside the base's
// 10-300 ms window), zeroes the command if command() is not refreshed (host watchdog), turns
// the 100 Hz status cycle into BaseState (odometry from the integrators), tracks link health
// and reconnects with exponential backoff. command(), stop(), state() and the configuration
// calls never block on I/O.

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "hardware/mobile_base.hpp"
#include "hardware/priority_inheritance_mutex.hpp"
#include "hardware/rmp/command_codec.hpp"
#include "hardware/rmp/integrator_odometry.hpp"
#include "hardware/rmp/status_codec.hpp"
#include "hardware/rmp/transport.hpp"

namespace safenav::hardware::rmp {

struct RmpDriverConfig {
  double command_period{0.02};        ///< [s] 0x0413 interval; must lie in [0.01, 0.3]
  double command_watchdog{0.3};       ///< [s] send zero if command() is older; in (0, 0.4)
  double link_timeout{0.2};           ///< [s] no valid frame for this long -> Lost, reopen
  double degraded_window{1.0};        ///< [s] corrupt/incomplete traffic this recent -> Degraded
  double backoff_initial{0.1};        ///< [s] first reopen delay
  double backoff_max{2.0};            ///< [s] reopen delay cap (doubles per failure)
  double max_speed{3.54};             ///< [m/s] |v| clamp (<= 1176/332)
  double max_yaw_rate{2.29};          ///< [rad/s] |omega| clamp (<= 1024 counts)
  bool invert_yaw{false};             ///< firmware that reports/obeys clockwise-positive yaw
  std::size_t config_queue_size{32};  ///< pending configuration commands kept at most
};

/// Throws std::invalid_argument naming the first bad field, its value, unit and rule.
void validate(const RmpDriverConfig& config);

/// Counters for diagnostics and tests (monotonic over the driver's life).
struct RmpDiagnostics {
  TransportCounters transport;
  std::uint64_t commands_sent{0};
  std::uint64_t configs_sent{0};
  std::uint64_t complete_cycles{0};
  std::uint64_t incomplete_cycles{0};
  std::uint64_t opens{0};  ///< successful opens (first connect included)
  std::uint64_t failed_opens{0};
  std::uint64_t link_losses{0};  ///< Ok/Degraded -> Lost transitions
  std::uint64_t odometry_discontinuities{0};
  bool watchdog_zeroing{false};  ///< the last 0x0413 was zeroed by the host watchdog
  double current_backoff{0.0};   ///< [s]
  RawStatus raw;                 ///< last decoded values
  MotionCounts last_sent;        ///< motion of the last 0x0413
};

class RmpDriver final : public MobileBase {
 public:
  /// Validates `config`, then starts the I/O thread (which opens the transport).
  RmpDriver(std::unique_ptr<RmpTransport> transport, RmpDriverConfig config = {});
  ~RmpDriver() override;
  RmpDriver(const RmpDriver&) = delete;
  RmpDriver& operator=(const RmpDriver&) = delete;
  RmpDriver(RmpDriver&&) = delete;
  RmpDriver& operator=(RmpDriver&&) = delete;

  /// Holds `cmd` (clamped to max_speed / max_yaw_rate) until the watchdog expires. A
  /// non-finite component stops the base and is reported in faults.
  void command(const Twist2& cmd) override;
  void stop() override;
  BaseState state() const override;
  RmpDiagnostics diagnostics() const;

  // Configuration commands, queued and sent one per 0x0413 (carrying the current motion).
  // Arguments are validated here (std::invalid_argument); returns false if the queue is full.
  bool set_max_velocity_scale(double scale);
  bool set_max_acceleration_scale(double scale);
  bool set_max_turn_scale(double scale);
  bool set_current_limit_scale(double scale);
  bool set_gain_schedule(GainSchedule schedule);
  bool set_balance_lockout(bool locked);
  bool set_operational_mode(OperationalMode mode);
  /// Resets the base's integrators; odometry stays continuous.
  bool reset_integrators(std::uint16_t mask = integrator_bits::kAll);

 private:
  using Clock = std::chrono::steady_clock;
  void run();
  bool enqueue(const ConfigRequest& request);
  void connect_or_wait();
  void send_command(double now);
  void handle_frame(const CanFrame& frame, double now);
  void finish_cycle(double now);
  void update_link(double now);
  void drop_link(double now, const std::string& reason);
  void publish(double now);
  void wait_for(double seconds);
  /// The reopen delay after one more failure: backoff_initial, then doubling to backoff_max.
  double next_backoff() const;
  double now() const;

  const RmpDriverConfig config_;
  const std::unique_ptr<RmpTransport> transport_;
  const Clock::time_point epoch_;

  // Guarded by mutex_: inputs from the API, outputs to it.
  mutable PriorityInheritanceMutex mutex_;
  std::condition_variable_any wake_;
  bool stopping_{false};
  Twist2 command_;
  double command_time_{-1e9};
  std::string rejected_command_;
  std::deque<ConfigRequest> config_queue_;
  BaseState published_;
  RmpDiagnostics diagnostics_;

  // Owned by the I/O thread.
  RawStatus raw_;
  std::uint16_t seen_mask_{0};
  IntegratorOdometry odometry_;
  LinkState link_{LinkState::Connecting};
  std::string link_reason_;
  double last_valid_rx_{0.0};
  double last_corruption_{-1e9};
  double last_incomplete_{-1e9};
  std::uint64_t last_error_count_{0};
  double backoff_{0.0};
  double next_send_{0.0};
  bool ever_connected_{false};
  RmpDiagnostics io_diag_;

  std::thread thread_;
};

}  // namespace safenav::hardware::rmp
