#include "server/nav/navigator.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <span>

#include "controller/controller.hpp"
#include "controller/delay_estimator.hpp"
#include "controller/obstacle_tracker.hpp"
#include "controller/obstacles.hpp"
#include "server/nav/back_off.hpp"
#include "server/nav/route_progress.hpp"

namespace safenav::server {

const char* to_string(EventLevel level) {
  switch (level) {
    case EventLevel::Info:
      return "info";
    case EventLevel::Warn:
      return "warn";
    case EventLevel::Error:
      return "error";
  }
  return "info";
}

const char* to_string(GoalResult result) {
  switch (result) {
    case GoalResult::Pending:
      return "pending";
    case GoalResult::Active:
      return "active";
    case GoalResult::Reached:
      return "reached";
    case GoalResult::Failed:
      return "failed";
    case GoalResult::Cancelled:
      return "cancelled";
  }
  return "pending";
}

namespace {

bool finite(const Pose2& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.yaw);
}
bool finite(const Twist2& v) { return std::isfinite(v.v) && std::isfinite(v.omega); }

controller::ExtractionSettings extraction(const controller::ControllerParams& p) {
  return {p.scan_sectors, p.scan_influence_range, p.point_radius};
}

// Tolerance on "clearance below z_safe" before a cycle counts as a violation [m].
constexpr double kViolationTolerance = 1e-3;
// [m] Route legs longer than this are followed through evenly spaced intermediate targets.
// Measured on depot_long.yaml (docs/architecture.md, "Stall recovery"): unsplit, a robot pushed
// off a 14 m aisle leg by z2 heads straight for the far waypoint past the posts; 6 m cut the
// recoveries from 17 to 8 over seeds 1..20 (2 m and 3 m each lost one seed).
constexpr double kMaxRouteLeg = 6.0;
// [s] A controller fault is reported again only after this long without one.
constexpr double kControlFaultRearm = 2.0;

}  // namespace

struct Navigator::Impl {
  explicit Impl(const controller::ControllerParams& p)
      : controller(p),
        tracker(controller::tracker_settings(p)),
        delay_estimator(delay_settings(p)) {}
  static controller::DelayEstimatorSettings delay_settings(const controller::ControllerParams& p) {
    controller::DelayEstimatorSettings s;
    s.limits = p.limits();
    s.rotation_radius = p.robot_radius;
    return s;
  }
  controller::Controller controller;
  controller::ObstacleTracker tracker;
  /// Fits the actuation delay from the commands sent and the velocity the base reports.
  controller::DelayEstimator delay_estimator;
  controller::RowBeams row_beams{};
  RouteProgress route;
  controller::ControlOutput last_output;
  controller::ObstacleSet obstacles;
  /// The commands this Navigator returned in the last cycles, oldest first, right-aligned
  /// (the controller predicts its state over the ones still in flight to the base). Kept here,
  /// not only in the controller, because pauses, stale scans and recovery send other commands
  /// than the controller's.
  std::array<Twist2, 16> sent{};
  int sent_count{0};
  bool stuck_reported{false};
  double scan_stamp{0.0};  ///< [s] time stamp of this cycle's scan (when it is fresh)
  void remember_sent(const Twist2& command) {
    std::copy(sent.begin() + 1, sent.end(), sent.begin());
    sent.back() = command;
    sent_count = std::min<int>(sent_count + 1, static_cast<int>(sent.size()));
  }
  std::span<const Twist2> sent_commands() const {
    return {sent.data() + (sent.size() - static_cast<std::size_t>(sent_count)),
            static_cast<std::size_t>(sent_count)};
  }
  bool control_fault_reported{false};
  double last_control_fault{-1e300};  ///< [s] last cycle the controller braked on a fault
  StallRecovery recovery;
  Trail trail;         ///< the path just driven (odom frame), for backing off
  double backed{0.0};  ///< [m] reversed so far in the current back-off
  Pose2 backoff_last;  ///< odometry at the last back-off cycle
  /// After a recovery resumes: which step it was and where the robot stalled, until the robot
  /// is reset_distance past that spot (the step helped) or stalls again (it did not).
  RecoveryStep watch_step{RecoveryStep::None};
  Pose2 watch_spot;
  bool has_carrot{false};
  Pose2 target;  ///< the controller's target in the last driving step
};

Navigator::Navigator(const ServerParams& params, NavigatorConfig config)
    : impl_(std::make_unique<Impl>(params.controller)), params_(params), config_(config) {
  impl_->recovery = StallRecovery(config_.recovery);  // validates the recovery settings
}

Navigator::~Navigator() = default;

void Navigator::emit(EventLevel level, double t, const char* fmt, ...) {
  NavEvent& e = events_[(event_head_ + event_count_) % events_.size()];
  if (event_count_ == events_.size()) {
    event_head_ = (event_head_ + 1) % events_.size();  // drop the oldest
  } else {
    ++event_count_;
  }
  e.level = level;
  e.t = t;
  va_list args;
  va_start(args, fmt);
  std::vsnprintf(e.message.text.data(), e.message.text.size(), fmt, args);
  va_end(args);
}

bool Navigator::take_event(NavEvent* out) {
  if (event_count_ == 0) return false;
  *out = events_[event_head_];
  event_head_ = (event_head_ + 1) % events_.size();
  --event_count_;
  return true;
}

std::span<const GoalRecord> Navigator::goal_records() const {
  return {goals_.data(), static_cast<std::size_t>(goal_count_)};
}

NavDiagnostics Navigator::diagnostics() const {
  const controller::ControlOutput& out = impl_->last_output;
  NavDiagnostics d;
  d.route_index = impl_->route.index();
  d.avoiding = out.mode == controller::SteeringMode::Avoid;
  d.active_rows = out.active_rows;
  d.perceived_clearance = out.min_clearance;
  d.recovery = impl_->recovery.phase();
  d.recoveries = recoveries_;
  d.recovery_heading = impl_->recovery.heading(pose_);
  d.recovery_step = impl_->recovery.step();
  d.has_carrot = impl_->has_carrot;
  d.target = impl_->target;
  return d;
}

bool Navigator::mission_done() const {
  for (int i = 0; i < goal_count_; ++i) {
    const GoalResult r = goals_[static_cast<std::size_t>(i)].result;
    if (r == GoalResult::Pending || r == GoalResult::Active) return false;
  }
  return true;
}

double Navigator::actuation_delay() const {
  const controller::DelayEstimator::Estimate& e = impl_->delay_estimator.estimate();
  const double configured = params_.controller.actuation_delay;
  return e.valid ? std::max(configured, e.delay) : configured;
}

void Navigator::set_params(const ServerParams& params) {
  params_ = params;
  impl_->controller.set_params(params.controller);
  const controller::TrackerSettings tracking = controller::tracker_settings(params.controller);
  if (!(tracking == impl_->tracker.settings()))
    impl_->tracker = controller::ObstacleTracker(tracking);
  impl_->delay_estimator = controller::DelayEstimator(Impl::delay_settings(params.controller));
}

void Navigator::halt(NavState state) {
  state_ = state;
  impl_->route.clear();
  impl_->recovery.reset();
  impl_->watch_step = RecoveryStep::None;
  route_count_ = 0;
  awaited_plan_ = 0;
  plan_wanted_ = false;
  impl_->controller.reset();
}

void Navigator::request_plan(double t) {
  plan_request_.id = next_plan_id_++;
  plan_request_.start = pose_;
  plan_request_.goal = goals_[static_cast<std::size_t>(mission_index_)].goal;
  // A recovery's escalation re-plans round its stall spot (the first step does not).
  const StallRecovery& recovery = impl_->recovery;
  const bool avoid =
      recovery.phase() == RecoveryPhase::Replanning && recovery.avoid_penalty() > 1.0;
  plan_request_.avoid_x = avoid ? recovery.stall_pose().x : 0.0;
  plan_request_.avoid_y = avoid ? recovery.stall_pose().y : 0.0;
  plan_request_.avoid_radius = avoid ? recovery.config().avoid_radius : 0.0;
  plan_request_.avoid_penalty = avoid ? recovery.avoid_penalty() : 1.0;
  awaited_plan_ = plan_request_.id;
  plan_wanted_ = true;
  if (state_ != NavState::Paused) state_ = NavState::Planning;
  (void)t;
}

bool Navigator::take_plan_request(PlanRequest* out) {
  if (!plan_wanted_) return false;
  plan_wanted_ = false;
  *out = plan_request_;
  return true;
}

void Navigator::start_goal(int index, double t) {
  mission_index_ = index;
  GoalRecord& g = goals_[static_cast<std::size_t>(index)];
  g.result = GoalResult::Active;
  g.t_start = t;
  recoveries_ = 0;
  impl_->recovery.reset();
  impl_->watch_step = RecoveryStep::None;
  impl_->trail.clear();
  impl_->controller.reset();
  request_plan(t);
}

void Navigator::finish_goal(GoalResult result, double t, const char* why) {
  if (goal_count_ == 0) return;
  GoalRecord& g = goals_[static_cast<std::size_t>(mission_index_)];
  if (g.result == GoalResult::Active && result == GoalResult::Reached &&
      impl_->watch_step != RecoveryStep::None) {
    ++g.helped[static_cast<std::size_t>(impl_->watch_step) - 1];
    emit(EventLevel::Info, t, "recovery step %s helped: the goal was reached after it",
         to_string(impl_->watch_step));
    impl_->watch_step = RecoveryStep::None;
  }
  if (g.result == GoalResult::Active) {
    g.result = result;
    g.t_end = t;
    g.message.assign(why);
  }
  if (result == GoalResult::Reached && mission_index_ + 1 < goal_count_) {
    emit(EventLevel::Info, t, "goal %d of %d reached", mission_index_ + 1, goal_count_);
    start_goal(mission_index_ + 1, t);
    return;
  }
  // The mission ends here: every goal not yet run is cancelled.
  for (int i = mission_index_ + 1; i < goal_count_; ++i) {
    GoalRecord& rest = goals_[static_cast<std::size_t>(i)];
    rest.result = GoalResult::Cancelled;
    rest.message.assign(why);
  }
  if (result == GoalResult::Reached) {
    emit(EventLevel::Info, t,
         goal_count_ > 1 ? "mission complete: %d goals reached" : "goal reached", goal_count_);
    halt(NavState::Reached);
  } else if (result == GoalResult::Failed) {
    emit(EventLevel::Error, t, "goal %d failed: %s", mission_index_ + 1, why);
    halt(NavState::Failed);
  } else {
    halt(estop_ ? NavState::EStop : NavState::Idle);
  }
}

void Navigator::latch_fault(double t, const char* what) {
  // A device fault stops the robot for good: the goal pauses and only an operator's resume
  // drives it again (issue #16: skipping the step let it drive off by itself once the data came
  // back). Planning counts too: the plan would otherwise start the drive unattended.
  if (estop_ || (state_ != NavState::Driving && state_ != NavState::Planning)) return;
  state_ = NavState::Paused;
  fault_.assign(what);
  emit(EventLevel::Error, t, "%s: navigation paused; fix it, then press Resume (op \"resume\")",
       what);
}

double Navigator::speed_zone_limit(const Twist2& velocity, double t) {
  if (zones_ == nullptr || zones_->empty()) {
    zone_speed_limit_ = INFINITY;
    return zone_speed_limit_;
  }
  // Nav2's SpeedFilter reads the mask at the robot's position (and, with its path look-ahead,
  // along the braking distance ahead): the limit here is the lowest at the position and at
  // points every 0.1 m along the heading up to the braking distance, so the robot is down to a
  // zone's speed when it enters it.
  const controller::ControllerParams& cp = params_.controller;
  const double v = std::max(0.0, velocity.v);
  const double braking = v * v / (2.0 * cp.max_linear_acceleration);
  const double top = cp.max_speed;
  double limit = INFINITY;
  bool unknown = false;
  const double c = std::cos(pose_.yaw), s = std::sin(pose_.yaw);
  for (double d = 0.0;; d += 0.1) {
    const double ahead = std::min(d, braking);
    const double here = zones_->speed_limit(pose_.x + c * ahead, pose_.y + s * ahead, top);
    if (std::isnan(here)) {
      unknown = unknown || ahead == 0.0;  // Nav2: an unknown cell keeps the previous limit
    } else {
      limit = std::min(limit, here);
    }
    if (ahead >= braking) break;
  }
  if (unknown) return zone_speed_limit_;
  if (limit != zone_speed_limit_ && std::abs(limit - zone_speed_limit_) > 1e-3) {
    if (std::isinf(limit)) {
      emit(EventLevel::Info, t, "speed zone: no limit");
    } else {
      emit(EventLevel::Info, t, "speed zone: limit %.2f m/s", limit);
    }
  }
  zone_speed_limit_ = limit;
  return limit;
}

void Navigator::handle(const NavCommand& cmd, double t) {
  // An operator's decision about the goal ends the fault latch (a resume into a fault that
  // persists latches again at the next step).
  if (cmd.op == NavOp::Resume || cmd.op == NavOp::Goal || cmd.op == NavOp::Mission ||
      cmd.op == NavOp::Cancel) {
    fault_.assign("");
  }
  // A new goal or a cancel ends a localization pause too (set_localization pauses a new goal
  // again while the pose is not trusted).
  // (Driving by hand does not: a goal paused for its pose stays paused under teleop.)
  if (cmd.op != NavOp::Resume && cmd.op != NavOp::Pause && cmd.op != NavOp::MapChanged &&
      cmd.op != NavOp::SetInitialPose && cmd.op != NavOp::Teleop) {
    localization_paused_ = false;
  }
  // Any other decision of an operator ends driving by hand first (the robot then brakes,
  // resumes the goal, drives the new one, or stays stopped).
  if (cmd.op != NavOp::Teleop && cmd.op != NavOp::SetInitialPose && cmd.op != NavOp::MapChanged &&
      teleop_active()) {
    end_teleop(t, cmd.op == NavOp::Estop ? nullptr : "teleop ended by another command");
  }
  switch (cmd.op) {
    case NavOp::Goal:
    case NavOp::Mission: {
      if (estop_) {
        emit(EventLevel::Warn, t, "goal ignored: emergency stop engaged (release it first)");
        return;
      }
      finish_goal(GoalResult::Cancelled, t, "superseded by a new goal");
      const int n = cmd.op == NavOp::Goal
                        ? 1
                        : std::clamp(cmd.goal_count, 0, static_cast<int>(goals_.size()));
      if (n == 0) return;
      goal_count_ = n;
      for (int i = 0; i < n; ++i) {
        goals_[static_cast<std::size_t>(i)] = GoalRecord{};
        goals_[static_cast<std::size_t>(i)].goal =
            cmd.op == NavOp::Goal ? cmd.pose : cmd.goals[static_cast<std::size_t>(i)];
      }
      start_goal(0, t);
      return;
    }
    case NavOp::Cancel:
      if (!mission_done()) emit(EventLevel::Info, t, "navigation cancelled");
      finish_goal(GoalResult::Cancelled, t, "cancelled by the operator");
      if (!estop_) halt(NavState::Idle);
      return;
    case NavOp::Pause:
      if (state_ == NavState::Driving || state_ == NavState::Planning) {
        state_ = NavState::Paused;
        emit(EventLevel::Info, t, "paused");
      }
      return;
    case NavOp::Resume:
      if (state_ == NavState::Paused && localization_paused_) {
        emit(EventLevel::Warn, t,
             "resume refused: localization %s (%s): navigation resumes by itself once the pose "
             "is trusted",
             to_string(localization_.state), localization_.reason.c_str());
        return;
      }
      if (state_ == NavState::Paused) {
        impl_->route.hold(pose_, t);
        state_ = awaited_plan_ != 0         ? NavState::Planning
                 : impl_->route.count() > 0 ? NavState::Driving
                                            : NavState::Planning;
        if (state_ == NavState::Planning && awaited_plan_ == 0) request_plan(t);
        emit(EventLevel::Info, t, "resumed");
      }
      return;
    case NavOp::Estop:
      estop_ = true;
      estop_reason_ = cmd.reason;
      emit(EventLevel::Warn, t, "emergency stop: %s", cmd.reason.c_str());
      finish_goal(GoalResult::Cancelled, t, "emergency stop");
      halt(NavState::EStop);
      return;
    case NavOp::Release:
      if (estop_) {
        estop_ = false;
        estop_reason_.assign("");
        emit(EventLevel::Info, t, "emergency stop released");
        halt(NavState::Idle);
      }
      return;
    case NavOp::SetInitialPose:
      initial_pose_pending_ = true;
      initial_pose_ = cmd.pose;
      return;
    case NavOp::MapChanged:
      if (state_ == NavState::Driving || state_ == NavState::Planning ||
          state_ == NavState::Paused) {
        emit(EventLevel::Info, t, "roadmap changed: re-planning");
        request_plan(t);
      }
      return;
    case NavOp::Teleop:
      start_teleop(cmd.twist, t);
      return;
  }
}

void Navigator::start_teleop(const Twist2& twist, double t) {
  if (estop_) return;  // (the Runtime refuses it first; a queued one is dropped here)
  if (!teleop_active()) {
    if (state_ == NavState::Driving || state_ == NavState::Planning) {
      // The goal is kept: Resume drives it again from wherever the operator left the robot.
      state_ = NavState::Paused;
      emit(EventLevel::Info, t,
           "paused: teleop took over (press Resume to continue the goal from here)");
    }
    emit(EventLevel::Info, t, "teleop: driving by hand through the safety filter");
    impl_->controller.reset();
  }
  teleop_request_ = twist;
  teleop_until_ = t + kTeleopValidity;
}

void Navigator::end_teleop(double t, const char* why) {
  teleop_until_ = -1e308;
  teleop_request_ = {};
  teleop_limit_ = "none";
  teleop_has_obstacle_ = false;
  impl_->controller.reset();
  if (why != nullptr) emit(EventLevel::Info, t, "%s", why);
}

Twist2 Navigator::teleop_step(const hardware::BaseState& base, bool inputs_ok, double t) {
  controller::ControlOutput& out = impl_->last_output;
  if (!inputs_ok) {
    // No fresh laser or base state: nothing can be shown safe, so nothing moves.
    teleop_limit_ = "fault";
    teleop_has_obstacle_ = false;
    return {};
  }
  controller::ControlInput in;
  in.pose = pose_;
  in.velocity = base.velocity;
  in.goal = pose_;  // (unused by the filter)
  in.obstacles = impl_->obstacles;
  // The same loop timing as navigation (see step()): odometry age plus actuation delay, the
  // scan's age at the odometry, the commands still in flight.
  in.command_delay = params_.controller.actuation_delay + std::max(0.0, t - base.stamp);
  in.scan_age = std::max(0.0, base.stamp - impl_->scan_stamp);
  in.sent_commands = impl_->sent_commands();
  in.speed_limit = speed_zone_limit(base.velocity, t);  // speed zones cap a driver too
  const controller::FilterOutput f = impl_->controller.filter(in, teleop_request_);
  out = f.control;
  teleop_limit_ = controller::to_string(f.limit);
  teleop_has_obstacle_ = f.obstacle >= 0 && f.obstacle < impl_->obstacles.size;
  if (teleop_has_obstacle_) {
    const auto& o = impl_->obstacles.items[static_cast<std::size_t>(f.obstacle)];
    teleop_obstacle_ = compose(pose_, Pose2{o.x, o.y, 0.0});
  }
  return finite(f.control.command) ? f.control.command : Twist2{};
}

void Navigator::on_plan_outcome(const PlanOutcome& outcome, double t) {
  if (outcome.id != awaited_plan_ || awaited_plan_ == 0) return;
  awaited_plan_ = 0;
  if (outcome.status != PlanOutcomeStatus::Ok) {
    finish_goal(GoalResult::Failed, t, outcome.message.c_str());
    return;
  }
  route_count_ = outcome.count;
  std::copy(outcome.waypoints.begin(), outcome.waypoints.begin() + outcome.count, route_.begin());
  impl_->route.reset(route_.data(), route_count_, pose_, t, kMaxRouteLeg);
  if (impl_->recovery.phase() == RecoveryPhase::Replanning) {
    // Out of the deadlock: forget the avoidance mode and tangent side that led into it, and
    // face the new route before driving it.
    impl_->controller.reset();
    impl_->recovery.route_ready(impl_->route, pose_, t);
  }
  if (state_ == NavState::Planning) state_ = NavState::Driving;
}

void Navigator::set_localization(const LocalizationVerdict& verdict, double t) {
  const LocalizationState before = localization_.state;
  localization_ = verdict;
  if (verdict.state == LocalizationState::Off) return;
  if (verdict.has_estimate) map_from_odom_ = verdict.map_to_odom;  // pose_ follows in step()
  const bool trusted = verdict.state == LocalizationState::Ok;
  const bool navigating = state_ == NavState::Driving || state_ == NavState::Planning;
  if (!trusted && navigating && !estop_) {
    // Never drive a route on a pose it does not trust: hold here (the barriers keep working,
    // they read the laser), and pick up again once the pose is trusted.
    state_ = NavState::Paused;
    localization_paused_ = true;
    if (verdict.state == LocalizationState::Lost) {
      emit(EventLevel::Error, t,
           "localization lost: %s: navigation paused until it re-converges (set a pose estimate "
           "or start global localization to help)",
           verdict.reason.c_str());
    } else {
      emit(EventLevel::Info, t, "localization %s (%s): navigation waits for a trusted pose",
           to_string(verdict.state), verdict.reason.c_str());
    }
  } else if (verdict.state == LocalizationState::Lost && before != LocalizationState::Lost) {
    emit(EventLevel::Error, t, "localization lost: %s", verdict.reason.c_str());
  }
  if (trusted && before != LocalizationState::Ok && before != LocalizationState::Off) {
    if (localization_paused_ && state_ == NavState::Paused) {
      localization_paused_ = false;
      impl_->recovery.reset();
      impl_->controller.reset();
      state_ = NavState::Planning;
      request_plan(t);  // the route was planned from a pose that was not trusted
      emit(EventLevel::Info, t,
           "localization trusted again (confidence ok): re-planning from the localized pose "
           "and resuming");
    } else {
      emit(EventLevel::Info, t, "localization trusted");
    }
  }
}

Twist2 Navigator::back_off(double t, const hardware::BaseState& base) {
  const controller::ControllerParams& cp = params_.controller;
  StallRecovery& recovery = impl_->recovery;
  impl_->route.hold(pose_, t);
  impl_->backed += std::hypot(base.odom_pose.x - impl_->backoff_last.x,
                              base.odom_pose.y - impl_->backoff_last.y);
  impl_->backoff_last = base.odom_pose;
  BackOffLimits limits;
  limits.speed = recovery.config().backoff_speed;
  limits.max_yaw_rate = cp.max_yaw_rate;
  limits.clearance = cp.robot_radius + cp.z_safe;
  const BackOffStep step = back_off_step(base.odom_pose, &impl_->trail, impl_->obstacles, limits);
  const bool far_enough = impl_->backed >= recovery.config().backoff_distance;
  const bool overdue = recovery.backoff_overdue(t);
  if (!step.blocked && !step.trail_end && !far_enough && !overdue) return step.command;
  emit(EventLevel::Info, t, "recovery %d: backed off %.2f m (%s): re-planning %s",
       recovery.attempts(), impl_->backed,
       far_enough       ? "done"
       : step.blocked   ? "a laser return behind"
       : step.trail_end ? "end of the path driven"
                        : "time out",
       recovery.step() == RecoveryStep::OtherSide ? "without the stall spot"
                                                  : "with the stall spot made costly");
  recovery.backed_off();
  request_plan(t);
  return {};
}

Twist2 Navigator::step(double t, const hardware::BaseState& base, const hardware::LaserScan* scan,
                       TelemetryFrame* frame) {
  const controller::ControllerParams& cp = params_.controller;
  Twist2 command{};

  // Localisation: odometry composed with the operator's initial pose.
  const bool base_ok =
      (base.link == hardware::LinkState::Ok || base.link == hardware::LinkState::Degraded) &&
      finite(base.odom_pose) && finite(base.velocity) &&
      t - base.stamp <= config_.base_state_timeout;
  if (base_ok) {
    if (initial_pose_pending_) {
      map_from_odom_ = compose(initial_pose_, inverse(base.odom_pose));
      initial_pose_pending_ = false;
      have_last_pose_ = false;
    }
    pose_ = compose(map_from_odom_, base.odom_pose);
    impl_->delay_estimator.measured(base.stamp, base.velocity);  // a repeated stamp is ignored
    if (base_lost_reported_) {
      emit(EventLevel::Info, t,
           fault_.empty() ? "base link restored" : "base link restored: press Resume to go on");
    }
    base_lost_reported_ = false;
  } else if (!base_lost_reported_) {
    emit(EventLevel::Error, t, "base link %s: robot stopped", hardware::to_string(base.link));
    base_lost_reported_ = true;
  }

  // The laser must be fresh: a scan older than a few laser periods means a blind robot.
  bool scan_ok = scan != nullptr && scan->scan_period > 0.0 && std::isfinite(scan->stamp);
  if (scan_ok) {
    const double age = t - (scan->stamp + scan->scan_period);
    scan_ok = age <= config_.stale_scan_periods * scan->scan_period;
  }
  if (scan_ok) {
    if (stale_reported_) {
      emit(EventLevel::Info, t,
           fault_.empty() ? "laser scans are arriving again"
                          : "laser scans are arriving again: press Resume to go on");
    }
    stale_reported_ = false;
  } else if (!stale_reported_ && (state_ == NavState::Driving || scan != nullptr)) {
    emit(EventLevel::Error, t,
         scan == nullptr ? "no laser scan yet: robot stopped"
                         : "laser scan is stale: robot stopped");
    stale_reported_ = true;
  }
  if (base_ok && scan_ok) {
    fault_since_ = -1.0;
  } else {
    if (fault_since_ < 0.0) fault_since_ = t;
    if (t - fault_since_ >= config_.fault_latch_after) {
      latch_fault(t, !base_ok          ? "base link lost"
                     : scan == nullptr ? "no laser scan"
                                       : "laser scan stale");
    }
  }

  impl_->obstacles = {};
  controller::ScanView view;
  if (scan_ok) {
    view.ranges = {scan->ranges.data(), scan->ranges.size()};
    view.angle_min = scan->angle_min;
    view.angle_increment = scan->angle_increment;
    view.range_min = scan->range_min;
    view.range_max = scan->range_max;
    view.sensor_pose = config_.laser_mount;
    impl_->obstacles = controller::extract_obstacles(view, extraction(cp), &impl_->row_beams);
    impl_->scan_stamp = scan->stamp;
  }
  if (scan_ok && base_ok && cp.track_obstacles != 0) {
    // Moving obstacles get their velocity. The tracker needs base_link in odom when the scan
    // was taken: odometry is newer (or older) by base.stamp - scan->stamp, same host clock.
    const Pose2 at_scan =
        controller::extrapolate_pose(base.odom_pose, base.velocity, scan->stamp - base.stamp);
    impl_->tracker.update(view, at_scan, scan->stamp);  // a repeated scan changes nothing
    impl_->tracker.annotate(impl_->obstacles, impl_->row_beams);
  } else {
    impl_->tracker.reset();  // no stale velocities once scans or odometry come back
  }

  controller::ControlOutput& out = impl_->last_output;
  out = controller::ControlOutput{};
  out.min_clearance = INFINITY;
  if (teleop_active() && t >= teleop_until_) {
    end_teleop(t, "teleop ended: no command for 0.5 s: robot stopped");
  }
  const bool backing_off = impl_->recovery.phase() == RecoveryPhase::BackingOff;
  if (teleop_active() && !estop_) {
    command = teleop_step(base, base_ok && scan_ok, t);
    if (state_ == NavState::Paused) impl_->route.hold(pose_, t);
  } else if (state_ == NavState::Driving && base_ok && scan_ok && !estop_ && backing_off) {
    command = back_off(t, base);
    double nearest = INFINITY;  // what the controller would report, for the goal's record
    for (const controller::Obstacle& o : impl_->obstacles.view())
      nearest = std::min(nearest, std::hypot(o.x, o.y) - o.radius - cp.robot_radius);
    impl_->last_output.min_clearance = nearest;
  } else if (state_ == NavState::Driving && base_ok && scan_ok && !estop_) {
    RouteProgress& route = impl_->route;
    StallRecovery& recovery = impl_->recovery;
    impl_->trail.record(base.odom_pose);
    route.update(pose_, cp.waypoint_pass_radius);
    if (impl_->watch_step != RecoveryStep::None &&
        std::hypot(pose_.x - impl_->watch_spot.x, pose_.y - impl_->watch_spot.y) >
            recovery.config().reset_distance) {
      GoalRecord& g = goals_[static_cast<std::size_t>(mission_index_)];
      ++g.helped[static_cast<std::size_t>(impl_->watch_step) - 1];
      emit(EventLevel::Info, t, "recovery step %s helped: %.1f m past the stall at (%.2f, %.2f)",
           to_string(impl_->watch_step), recovery.config().reset_distance, impl_->watch_spot.x,
           impl_->watch_spot.y);
      impl_->watch_step = RecoveryStep::None;
    }
    controller::ControlInput in;
    in.pose = pose_;
    in.velocity = base.velocity;
    in.goal = route.target();
    in.final_goal = route.final_target();
    impl_->has_carrot = false;
    if (!in.final_goal && config_.carrot_lookahead > 0.0 &&
        route.carrot(pose_, config_.carrot_lookahead, &in.goal)) {
      impl_->has_carrot = true;
    } else if (config_.carrot_lookahead > 0.0) {
      // Less than the look-ahead left: the goal pose itself (its slow-down zone and heading).
      in.goal = route.at(route.count() - 1);
      in.final_goal = true;
    }
    impl_->target = in.goal;
    in.obstacles = impl_->obstacles;
    // The loop as it really runs (docs/controller.md §3.3, docs/safety.md): the pose is
    // odometry from base.stamp and the command reaches the wheels actuation_delay after this
    // cycle, so the controller predicts over both; the obstacle rows are the scan's, from its
    // first beam's time stamp (the oldest, so the ego-motion compensation errs toward nearer
    // obstacles ahead).
    // The configured actuation delay is a floor: the measured one (fitted from commanded vs
    // reported velocity) can only raise it, and beyond max_actuation_delay the controller
    // refuses to move (DelayExceeded).
    in.command_delay = actuation_delay() + std::max(0.0, t - base.stamp);
    in.scan_age = std::max(0.0, base.stamp - scan->stamp);
    in.scan_period = scan->scan_period;  // a 10 Hz laser's scans are older: the bound follows
    in.sent_commands = impl_->sent_commands();
    in.speed_limit = speed_zone_limit(base.velocity, t);
    const bool turning = recovery.turning();
    if (turning) {
      // Recovery turn: the controller's own in-place turn (goal = here, with the route's
      // heading): v is its brake command, omega within the rate and acceleration limits, and a
      // disc turning in place moves no point of its footprint, so every barrier holds.
      in.goal = {pose_.x, pose_.y, recovery.heading(pose_)};
      in.final_goal = true;
    }
    out = impl_->controller.step(in);
    command = out.command;
    switch (out.status) {
      case controller::ControlStatus::Stuck:
        // A safe QP command that applies the controller's deadlock rule: sent like Ok; the
        // route's own progress watch decides about recovery.
        if (!impl_->stuck_reported) {
          emit(EventLevel::Info, t,
               "controller: at rest short of the target: steering around the nearest obstacle "
               "(deadlock rule)");
          impl_->stuck_reported = true;
        }
        [[fallthrough]];
      case controller::ControlStatus::Ok:
      case controller::ControlStatus::GoalReached:
        // Re-armed only after a quiet spell: at a barrier the braking bound flips between
        // feasible and not every few cycles, and one event per flip floods the operator.
        if (t - impl_->last_control_fault > kControlFaultRearm) {
          impl_->control_fault_reported = false;
        }
        break;
      default:
        impl_->last_control_fault = t;
        if (!impl_->control_fault_reported) {
          if (out.status == controller::ControlStatus::DelayExceeded) {
            emit(EventLevel::Error, t,
                 "command delay %.3f s exceeds max_actuation_delay %.3f s: refusing to move",
                 in.command_delay, cp.max_actuation_delay);
          } else if (out.status == controller::ControlStatus::ScanTooOld) {
            emit(EventLevel::Error, t,
                 "laser scan %.3f s old exceeds max_scan_age %.3f s: refusing to move", in.scan_age,
                 cp.max_scan_age);
          } else if (out.status == controller::ControlStatus::Infeasible &&
                     out.qp_status == controller::QpStatus::InvalidInput) {
            emit(EventLevel::Warn, t,
                 "controller Infeasible (no reachable speed keeps the braking distance): braking");
          } else {
            emit(EventLevel::Warn, t, "controller %s (QP %s): braking",
                 controller::to_string(out.status), controller::to_string(out.qp_status));
          }
          impl_->control_fault_reported = true;
        }
        break;
    }
    if (!finite(command)) {
      command = {};
      emit(EventLevel::Error, t, "controller produced a non-finite command: robot stopped");
    }
    if (turning) {
      route.hold(pose_, t);
      const bool aligned = out.status == controller::ControlStatus::GoalReached;
      if (recovery.advance(pose_, base.velocity.v, aligned, t)) {
        impl_->controller.reset();
        impl_->watch_step = recovery.step();
        impl_->watch_spot = recovery.stall_pose();
        emit(recovery.timed_out() ? EventLevel::Warn : EventLevel::Info, t,
             recovery.timed_out() ? "recovery %d: turn not finished in time: resuming the route"
                                  : "recovery %d: facing the new route: resuming",
             recovery.attempts());
      }
    } else if (out.status == controller::ControlStatus::GoalReached && in.final_goal) {
      command = {};
      finish_goal(GoalResult::Reached, t, "");
    } else if (out.aligning) {
      route.hold(pose_, t);
    } else if (route.stuck(pose_, t, cp.stuck_min_progress, cp.stuck_timeout,
                           cp.goal_position_tolerance)) {
      command = {};
      impl_->watch_step = RecoveryStep::None;  // the last recovery did not get past this
      if (recovery.begin(pose_, t)) {
        ++recoveries_;
        ++goals_[static_cast<std::size_t>(mission_index_)].recoveries;
        if (recovery.phase() == RecoveryPhase::BackingOff) {
          impl_->backed = 0.0;
          impl_->backoff_last = base.odom_pose;
          emit(EventLevel::Warn, t,
               "no progress for %.1f s at (%.2f, %.2f): recovery %d of %d (%s: back off up to "
               "%.2f m along the path driven, then re-plan %s)",
               cp.stuck_timeout, pose_.x, pose_.y, recovery.attempts(), recovery.max_attempts(),
               to_string(recovery.step()), recovery.config().backoff_distance,
               recovery.step() == RecoveryStep::OtherSide ? "leaving this spot out"
                                                          : "with this spot made costly");
        } else {
          emit(EventLevel::Warn, t,
               "no progress for %.1f s at (%.2f, %.2f): recovery %d of %d (%s: re-plan from "
               "here, turn toward the route)",
               cp.stuck_timeout, pose_.x, pose_.y, recovery.attempts(), recovery.max_attempts(),
               to_string(recovery.step()));
          request_plan(t);
        }
      } else {
        char why[160];
        if (recovery.total() >= recovery.config().max_total) {
          std::snprintf(why, sizeof why,
                        "stuck: no progress after %d recoveries on this goal (the bound per goal)",
                        recovery.total());
        } else {
          std::snprintf(why, sizeof why,
                        "stuck: no progress after %d recoveries at (%.2f, %.2f) (re-plan; back "
                        "off and avoid the spot; back off and the other side)",
                        recovery.max_attempts(), pose_.x, pose_.y);
        }
        finish_goal(GoalResult::Failed, t, why);
      }
    }
  } else if (state_ == NavState::Paused) {
    impl_->route.hold(pose_, t);
  }
  if (localization_.degraded && state_ == NavState::Driving) {
    // Trusted but below par: slower. Only |v| shrinks, so every barrier that held still holds
    // (a disc's distance to a point changes at a rate proportional to v).
    command.v = std::clamp(command.v, -localization_.degraded_speed, localization_.degraded_speed);
  }
  last_command_ = command;
  impl_->remember_sent(command);
  impl_->delay_estimator.command_sent(t, command);
  if (out.status != controller::ControlStatus::Stuck) impl_->stuck_reported = false;

  // Mission bookkeeping for the report.
  if (goal_count_ > 0 && base_ok) {
    GoalRecord& g = goals_[static_cast<std::size_t>(mission_index_)];
    if (g.result == GoalResult::Active) {
      if (have_last_pose_)
        g.path_length += std::hypot(pose_.x - last_pose_.x, pose_.y - last_pose_.y);
      if (out.min_clearance < g.min_clearance) g.min_clearance = out.min_clearance;
      if (out.min_clearance < cp.z_safe - kViolationTolerance) ++g.violations;
    }
  }
  last_pose_ = pose_;
  have_last_pose_ = base_ok;

  // Telemetry.
  TelemetryFrame& f = *frame;
  f.pose = pose_;
  f.velocity = base.velocity;
  f.command = command;
  f.nav = estop_ ? NavState::EStop : teleop_active() ? NavState::Teleop : state_;
  f.mode_z2 = impl_->controller.mode() == controller::SteeringMode::Avoid;
  f.qp_status = controller::to_string(out.qp_status);
  f.control_status = controller::to_string(out.status);
  f.qp_solve_us = out.solve_time_us;
  f.V1 = out.V1;
  f.V2 = out.V2;
  f.min_clearance = out.min_clearance;
  const controller::DelayEstimator::Estimate& delay = impl_->delay_estimator.estimate();
  f.measured_delay = delay.valid ? delay.delay : NAN;
  f.z_safe = cp.z_safe;
  f.robot_radius = cp.robot_radius;
  f.obstacle_count = std::min(impl_->obstacles.size, kMaxTelemetryObstacles);
  const double c = std::cos(pose_.yaw), s = std::sin(pose_.yaw);  // base_link -> map axes
  for (int i = 0; i < f.obstacle_count; ++i) {
    const auto& o = impl_->obstacles.items[static_cast<std::size_t>(i)];
    const Pose2 m = compose(pose_, Pose2{o.x, o.y, 0.0});
    f.obstacles[static_cast<std::size_t>(i)] = {m.x, m.y, o.radius, c * o.vx - s * o.vy,
                                                s * o.vx + c * o.vy};
  }
  // Confirmed people, from the tracker's odom frame into the map frame (Foxglove's scene).
  f.track_count = 0;
  if (base_ok && cp.track_obstacles != 0) {
    const Pose2 map_from_odom = compose(pose_, inverse(base.odom_pose));
    const double tc = std::cos(map_from_odom.yaw), ts = std::sin(map_from_odom.yaw);
    for (const controller::Track& t : impl_->tracker.tracks()) {
      if (!t.confirmed || f.track_count >= kMaxTelemetryTracks) continue;
      const Pose2 m = compose(map_from_odom, Pose2{t.x, t.y, 0.0});
      f.tracks[static_cast<std::size_t>(f.track_count++)] = {t.id, m.x, m.y, tc * t.vx - ts * t.vy,
                                                             ts * t.vx + tc * t.vy};
    }
  }
  if (scan != nullptr && scan->sequence + 1 != last_scan_seq_) {
    last_scan_seq_ = scan->sequence + 1;
    f.scan_seq = last_scan_seq_;
    f.scan_angle_min = scan->angle_min;
    f.scan_angle_increment = scan->angle_increment;
    f.scan_range_max = scan->range_max;
    f.laser_pose = compose(pose_, config_.laser_mount);
    f.beam_count = static_cast<int>(std::min<std::size_t>(scan->ranges.size(), kMaxTelemetryBeams));
    std::copy(scan->ranges.begin(), scan->ranges.begin() + f.beam_count, f.ranges.begin());
  }
  const bool active = goal_count_ > 0 &&
                      goals_[static_cast<std::size_t>(mission_index_)].result == GoalResult::Active;
  f.has_goal = active;
  if (active) {
    const GoalRecord& g = goals_[static_cast<std::size_t>(mission_index_)];
    f.goal = g.goal;
    const RouteProgress& route = impl_->route;
    f.remaining = route.count() > 0 ? route.remaining(pose_)
                                    : std::hypot(g.goal.x - pose_.x, g.goal.y - pose_.y);
    f.goal_elapsed = t - g.t_start;
    f.recoveries = recoveries_;
    f.route_index = route.index();
    f.route_targets = route.count();
    f.recovery_phase = to_string(impl_->recovery.phase());
    f.recovery_step = to_string(impl_->recovery.step());
    f.has_target = state_ == NavState::Driving && impl_->route.count() > 0;
    f.target = impl_->target;
    f.target_is_carrot = impl_->has_carrot;
  }
  f.route_count = route_count_;
  std::copy(route_.begin(), route_.begin() + route_count_, f.route.begin());
  f.mission_index = mission_index_;
  f.mission_count = goal_count_;
  f.estop = estop_;
  f.estop_reason = estop_reason_;
  f.fault = fault_;
  f.teleop = teleop_active() && !estop_;
  f.teleop_request = teleop_request_;
  f.teleop_limit = teleop_limit_;
  f.teleop_has_obstacle = teleop_has_obstacle_;
  f.teleop_obstacle_x = teleop_obstacle_.x;
  f.teleop_obstacle_y = teleop_obstacle_.y;
  f.teleop_expires_in = f.teleop ? std::max(0.0, teleop_until_ - t) : 0.0;
  return command;
}

}  // namespace safenav::server
