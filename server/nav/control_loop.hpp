#pragma once
// The control thread: a fixed-period loop (steady clock, sleep_until) that owns the Navigator.
// Each cycle it drains commands (try-pop), picks up a new parameter snapshot (try-lock), takes
// planner outcomes, reads the base and the laser, steps the Navigator, commands the base,
// forwards plan requests and events, and publishes a TelemetryFrame, then wakes the network
// thread. Nothing here waits on the network, the disk or another thread's lock.

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <thread>

#include "hardware/mobile_base.hpp"
#include "hardware/range_scanner.hpp"
#include "server/nav/frame_ring.hpp"
#include "server/nav/localization_link.hpp"
#include "server/nav/localization_port.hpp"
#include "server/nav/mailbox.hpp"
#include "server/nav/nav_types.hpp"
#include "server/nav/navigator.hpp"
#include "server/nav/planner_worker.hpp"
#include "server/nav/realtime.hpp"
#include "server/params/param_store.hpp"
#include "server/protocol/telemetry.hpp"

namespace safenav::server {

/// [s] on the host steady clock (the clock of device stamps).
double steady_now();

struct LoopStats {
  std::uint64_t cycles{0};
  std::uint64_t overruns{0};  ///< cycles that ended after the next cycle's start
  double last_cycle_ms{0.0};
  double max_cycle_ms{0.0};
};

class ControlLoop {
 public:
  /// All references must outlive the loop. period [s] in (0, 1].
  ControlLoop(Navigator& navigator, hardware::MobileBase& base, hardware::RangeScanner& laser,
              PlannerWorker& planner, const ParamStore& params, double period);
  ~ControlLoop();
  ControlLoop(const ControlLoop&) = delete;
  ControlLoop& operator=(const ControlLoop&) = delete;

  void start();
  /// Commands zero velocity and joins the thread (idempotent).
  void stop();

  /// Any thread but the control thread: queues a command; false if the queue is full.
  bool submit(const NavCommand& cmd) { return commands_.push(cmd); }
  /// Any thread: the newest frame if newer than *seen.
  bool read_telemetry(std::uint64_t* seen, TelemetryFrame* out) const {
    return telemetry_.read_if_newer(seen, out);
  }
  /// Any thread but the control thread: the oldest undelivered event.
  bool take_event(NavEvent* out) { return events_.pop(out); }
  /// Set before start(): called once per cycle after publishing (must not block).
  void set_wake(std::function<void()> wake) { wake_ = std::move(wake); }
  /// Set before start(): while the ring is enabled, every cycle's frame is also copied into it
  /// (the recorder's feed: one frame per cycle, try_push, a full ring drops). Must outlive the
  /// loop; null = none.
  void set_frame_ring(FrameRing* ring) { frame_ring_ = ring; }
  /// Set before start(): each cycle hands scans to `port` and steers the Navigator by its
  /// estimate (LocalizationLink). Not set: odometry from the initial pose. `port` must outlive
  /// the loop.
  void set_localization(LocalizationPort* port, const Pose2& laser_mount,
                        LocalizationGuardConfig config = {}) {
    localization_ = port ? std::make_unique<LocalizationLink>(*port, laser_mount, config) : nullptr;
  }
  /// Set before start(): the control thread applies it to itself first thing (realtime.hpp).
  void set_realtime(const RealtimeConfig& config) { realtime_ = config; }
  /// Any thread: what the OS granted the control thread; "" until the thread has started.
  std::string realtime_summary() const;

  LoopStats stats() const;
  /// Any thread: the Navigator's state after the last cycle.
  NavState nav_state() const { return nav_state_.load(); }
  double period() const { return period_; }
  /// Per-cycle start-to-start periods [s] of the last 4096 cycles (benchmarks).
  void period_samples(std::vector<double>* out) const;

 private:
  void run(std::stop_token stop);
  void cycle(double t);

  Navigator& navigator_;
  hardware::MobileBase& base_;
  hardware::RangeScanner& laser_;
  PlannerWorker& planner_;
  const ParamStore& params_;
  double period_;

  BoundedQueue<NavCommand, 32> commands_;
  BoundedQueue<NavEvent, 64> events_;
  LatestSlot<TelemetryFrame> telemetry_;
  std::function<void()> wake_;
  FrameRing* frame_ring_{nullptr};
  RealtimeConfig realtime_;
  RealtimeOutcome realtime_outcome_;  // written once by the control thread, then published
  std::atomic<bool> realtime_applied_{false};

  // Control thread only.
  std::unique_ptr<TelemetryFrame> frame_{std::make_unique<TelemetryFrame>()};
  hardware::LaserScan scan_;  ///< the newest scan, copied into this buffer (reserved once)
  std::unique_ptr<LocalizationLink> localization_;  ///< null: odometry only
  std::unique_ptr<ServerParams> params_copy_{std::make_unique<ServerParams>()};
  std::uint64_t params_seen_{0};
  std::uint64_t roadmap_seen_{0};
  std::uint64_t seq_{0};
  PlanOutcome* outcome_{nullptr};
  std::unique_ptr<PlanOutcome> outcome_storage_{std::make_unique<PlanOutcome>()};
  bool have_pending_request_{false};
  PlanRequest pending_request_;
  std::array<NavEvent, 16> pending_events_{};
  int pending_event_count_{0};

  std::atomic<NavState> nav_state_{NavState::Idle};
  std::atomic<std::uint64_t> cycles_{0};
  std::atomic<std::uint64_t> overruns_{0};
  std::atomic<double> last_cycle_ms_{0.0};
  std::atomic<double> max_cycle_ms_{0.0};
  mutable std::mutex samples_mutex_;
  std::array<double, 4096> samples_{};  // GUARDED_BY(samples_mutex_), written with try_lock
  std::size_t sample_count_{0};         // GUARDED_BY(samples_mutex_)
  double last_start_{0.0};
  double start_time_{0.0};  ///< [s] steady clock at start(); frames carry t - start_time_
  std::jthread thread_;
};

}  // namespace safenav::server
