#include "server/nav/control_loop.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <stdexcept>

namespace safenav::server {

double steady_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

ControlLoop::ControlLoop(Navigator& navigator, hardware::MobileBase& base,
                         hardware::RangeScanner& laser, PlannerWorker& planner,
                         const ParamStore& params, double period)
    : navigator_(navigator),
      base_(base),
      laser_(laser),
      planner_(planner),
      params_(params),
      period_(period) {
  if (!std::isfinite(period) || period <= 0.0 || period > 1.0) {
    throw std::invalid_argument("control period = " + std::to_string(period) +
                                " s is invalid: must be in (0, 1]");
  }
  outcome_ = outcome_storage_.get();
  scan_.ranges.reserve(kMaxTelemetryBeams);
}

ControlLoop::~ControlLoop() { stop(); }

void ControlLoop::start() {
  if (thread_.joinable()) return;
  start_time_ = steady_now();
  thread_ = std::jthread([this](std::stop_token stop) { run(stop); });
}

void ControlLoop::stop() {
  if (!thread_.joinable()) return;
  thread_.request_stop();
  thread_.join();
  base_.stop();
}

LoopStats ControlLoop::stats() const {
  return {cycles_.load(), overruns_.load(), last_cycle_ms_.load(), max_cycle_ms_.load()};
}

void ControlLoop::period_samples(std::vector<double>* out) const {
  std::lock_guard lock(samples_mutex_);
  // Oldest first: once the ring has wrapped, the oldest sample sits at the write position.
  const std::size_t n = std::min(sample_count_, samples_.size());
  const std::size_t first = sample_count_ > samples_.size() ? sample_count_ % samples_.size() : 0;
  out->clear();
  for (std::size_t i = 0; i < n; ++i) out->push_back(samples_[(first + i) % samples_.size()]);
}

std::string ControlLoop::realtime_summary() const {
  return realtime_applied_.load(std::memory_order_acquire) ? realtime_outcome_.summary : "";
}

void ControlLoop::run(std::stop_token stop) {
  // Before the first cycle: from here on a cycle is not preempted by the lws or planner threads.
  realtime_outcome_ = make_current_thread_realtime(realtime_);
  realtime_applied_.store(true, std::memory_order_release);
  const bool memory_ok = realtime_outcome_.memory_locked || !realtime_.lock_memory;
  if (realtime_.enabled && !(realtime_outcome_.scheduling && memory_ok)) {
    spdlog::warn("control thread real-time: {}", realtime_outcome_.summary);
  } else {
    spdlog::info("control thread real-time: {}", realtime_outcome_.summary);
  }
  using clock = std::chrono::steady_clock;
  const auto period =
      std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>(period_));
  auto next = clock::now();
  while (!stop.stop_requested()) {
    const auto start = clock::now();
    const double t = std::chrono::duration<double>(start.time_since_epoch()).count();
    try {
      cycle(t);
    } catch (const std::exception& e) {
      // The Navigator does not throw by design; if something below it does, stop the robot
      // and keep the loop alive so the operator sees why.
      base_.stop();
      spdlog::error("control cycle failed, robot stopped: {}", e.what());
    }
    const auto end = clock::now();
    const double ms = std::chrono::duration<double, std::milli>(end - start).count();
    last_cycle_ms_.store(ms);
    if (ms > max_cycle_ms_.load()) max_cycle_ms_.store(ms);
    cycles_.fetch_add(1);
    {
      std::unique_lock lock(samples_mutex_, std::try_to_lock);
      if (lock.owns_lock()) {
        if (last_start_ != 0.0) samples_[sample_count_++ % samples_.size()] = t - last_start_;
      }
    }
    last_start_ = t;
    next += period;
    if (end > next) {
      overruns_.fetch_add(1);
      next = end;  // skip the missed cycles instead of bursting to catch up
    }
    std::this_thread::sleep_until(next);
  }
}

void ControlLoop::cycle(double t) {
  NavCommand cmd;
  for (int i = 0; i < 8 && commands_.try_pop(&cmd); ++i) navigator_.handle(cmd, t);

  if (params_.try_get_if_newer(&params_seen_, params_copy_.get())) {
    navigator_.set_params(*params_copy_);
  }
  const std::uint64_t roadmap = planner_.roadmap_version();
  if (roadmap != roadmap_seen_) {
    if (roadmap_seen_ != 0) {
      NavCommand changed;
      changed.op = NavOp::MapChanged;
      navigator_.handle(changed, t);
    }
    roadmap_seen_ = roadmap;
  }
  while (planner_.try_take_outcome(outcome_)) navigator_.on_plan_outcome(*outcome_, t);
  // Zones loaded on the planner thread: a pointer swap, no lock, no allocation.
  navigator_.set_zones(planner_.zones_for_control());

  const hardware::BaseState base = base_.state();
  // Copied into a buffer the loop owns: no allocation per cycle.
  const bool have_scan = laser_.copy_latest_scan(&scan_);
  if (localization_) {
    navigator_.set_localization(localization_->cycle(t, base, have_scan ? &scan_ : nullptr), t);
  }
  const Twist2 command = navigator_.step(t, base, have_scan ? &scan_ : nullptr, frame_.get());
  if (localization_) localization_->fill(frame_.get());
  base_.command(command);
  // Driving by hand is a state of its own for the front end (set_initial_pose and load_map
  // refuse it, as they refuse navigation).
  nav_state_.store(navigator_.teleop_active() && !navigator_.estop_engaged() ? NavState::Teleop
                                                                             : navigator_.state());

  if (!have_pending_request_)
    have_pending_request_ = navigator_.take_plan_request(&pending_request_);
  if (have_pending_request_ && planner_.try_request_plan(pending_request_)) {
    have_pending_request_ = false;
  }

  NavEvent event;
  while (pending_event_count_ < static_cast<int>(pending_events_.size()) &&
         navigator_.take_event(&event)) {
    event.t -= start_time_;
    pending_events_[static_cast<std::size_t>(pending_event_count_++)] = event;
  }
  int sent = 0;
  while (sent < pending_event_count_ &&
         events_.try_push(pending_events_[static_cast<std::size_t>(sent)])) {
    ++sent;
  }
  for (int i = sent; i < pending_event_count_; ++i) {
    pending_events_[static_cast<std::size_t>(i - sent)] =
        pending_events_[static_cast<std::size_t>(i)];
  }
  pending_event_count_ -= sent;

  frame_->seq = ++seq_;
  frame_->t = t - start_time_;
  frame_->loop_period_ms = period_ * 1e3;
  frame_->overruns = overruns_.load();
  frame_->last_cycle_ms = last_cycle_ms_.load();
  telemetry_.try_publish(*frame_);
  if (frame_ring_ != nullptr && frame_ring_->enabled()) (void)frame_ring_->try_push(*frame_);
  if (wake_) wake_();
}

}  // namespace safenav::server
