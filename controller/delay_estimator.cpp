#include "controller/delay_estimator.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace safenav::controller {

namespace {

constexpr double kSubstep = 0.005;  // [s] model integration step
constexpr double kMaxGap = 1.0;     // [s] a longer gap between measurements restarts the bank

bool finite(const Twist2& t) { return std::isfinite(t.v) && std::isfinite(t.omega); }

/// One sub-step of the velocity loop: toward the target by the lag, clipped by the limit.
double slew(double v, double target, double follow, double max_step) {
  return v + std::clamp((target - v) * follow, -max_step, max_step);
}

}  // namespace

double delay_candidate(const DelayEstimatorSettings& s, int i) {
  return s.max_delay * i / (DelayEstimator::kDelays - 1);
}

double lag_candidate(int j) { return 0.05 * j; }

DelayEstimator::DelayEstimator(const DelayEstimatorSettings& settings) : settings_(settings) {
  auto positive = [](const char* name, double value) {
    if (!std::isfinite(value) || value <= 0.0) {
      throw std::invalid_argument(std::string("DelayEstimatorSettings::") + name + " = " +
                                  std::to_string(value) + " is invalid: must be finite and > 0");
    }
  };
  positive("max_delay", settings.max_delay);
  positive("forgetting_time", settings.forgetting_time);
  positive("rotation_radius", settings.rotation_radius);
  positive("min_discrimination", settings.min_discrimination);
  positive("min_response", settings.min_response);
  positive("limits.max_linear_acceleration", settings.limits.max_linear_acceleration);
  positive("limits.max_angular_acceleration", settings.limits.max_angular_acceleration);
}

void DelayEstimator::reset() {
  sent_count_ = 0;
  sent_head_ = 0;
  started_ = false;
  weight_ = 0.0;
  response_ = 0.0;
  last_measured_ = {};
  estimate_ = {};
  for (Model& m : models_) m = {};
}

void DelayEstimator::command_sent(double t, const Twist2& command) {
  if (!std::isfinite(t) || !finite(command)) return;
  if (sent_count_ > 0) {
    const Sent& newest = sent_[static_cast<std::size_t>((sent_head_ + kHistory - 1) % kHistory)];
    if (t < newest.t) return;  // time going backwards: ignore
  }
  sent_[static_cast<std::size_t>(sent_head_)] = {t, command};
  sent_head_ = (sent_head_ + 1) % kHistory;
  sent_count_ = std::min(sent_count_ + 1, kHistory);
}

bool DelayEstimator::applied(double s, double d, Twist2* command) const {
  for (int k = 1; k <= sent_count_; ++k) {
    const Sent& e = sent_[static_cast<std::size_t>((sent_head_ + kHistory - k) % kHistory)];
    if (e.t <= s - d) {
      *command = e.command;
      return true;
    }
  }
  return false;
}

void DelayEstimator::measured(double stamp, const Twist2& velocity) {
  if (!std::isfinite(stamp) || !finite(velocity)) return;
  if (started_ && stamp <= last_stamp_) return;
  if (!started_ || stamp - last_stamp_ > kMaxGap) {
    // (Re)start every model at the measured velocity; the forgotten errors are kept.
    for (Model& m : models_) m.velocity = velocity;
    started_ = true;
    last_stamp_ = stamp;
    last_measured_ = velocity;
    return;
  }
  const double dt = stamp - last_stamp_;
  const int n = std::max(1, static_cast<int>(std::ceil(dt / kSubstep)));
  const double h = dt / n;
  std::array<double, kLags> follow{};
  for (int j = 0; j < kLags; ++j) {
    const double tau = lag_candidate(j);
    follow[static_cast<std::size_t>(j)] = tau > 0.0 ? -std::expm1(-h / tau) : 1.0;
  }
  const double dv = settings_.limits.max_linear_acceleration * h;
  const double dw = settings_.limits.max_angular_acceleration * h;
  const double forget = std::exp(-dt / settings_.forgetting_time);
  const double R = settings_.rotation_radius;
  for (int i = 0; i < kDelays; ++i) {
    const double d = delay_candidate(settings_, i);
    for (int k = 0; k < n; ++k) {
      Twist2 target;
      // The command in effect during this sub-step (the one at its start).
      if (!applied(last_stamp_ + k * h, d, &target)) continue;
      for (int j = 0; j < kLags; ++j) {
        Model& m = models_[static_cast<std::size_t>(i * kLags + j)];
        const double f = follow[static_cast<std::size_t>(j)];
        m.velocity = {slew(m.velocity.v, target.v, f, dv),
                      slew(m.velocity.omega, target.omega, f, dw)};
      }
    }
    for (int j = 0; j < kLags; ++j) {
      Model& m = models_[static_cast<std::size_t>(i * kLags + j)];
      const double ev = velocity.v - m.velocity.v;
      const double ew = R * (velocity.omega - m.velocity.omega);
      m.error = forget * m.error + (ev * ev + ew * ew) * dt;
    }
  }
  weight_ = forget * weight_ + dt;
  response_ = forget * response_ + std::abs(velocity.v - last_measured_.v) +
              R * std::abs(velocity.omega - last_measured_.omega);
  last_measured_ = velocity;
  last_stamp_ = stamp;
  refit();
}

void DelayEstimator::refit() {
  int best = 0;
  double worst = 0.0;
  for (int i = 0; i < kDelays * kLags; ++i) {
    const double e = models_[static_cast<std::size_t>(i)].error;
    if (e < models_[static_cast<std::size_t>(best)].error) best = i;
    worst = std::max(worst, e);
  }
  const double best_error = models_[static_cast<std::size_t>(best)].error;
  // Until the commands have changed enough to tell the delays apart, hold what was found.
  if (worst - best_error < settings_.min_discrimination) return;
  if (response_ < settings_.min_response) return;
  const int i = best / kLags;
  const int j = best % kLags;
  double delay = delay_candidate(settings_, i);
  if (i > 0 && i < kDelays - 1) {
    // Parabola through the three errors around the best delay (same lag): its vertex.
    const double em = models_[static_cast<std::size_t>((i - 1) * kLags + j)].error;
    const double ep = models_[static_cast<std::size_t>((i + 1) * kLags + j)].error;
    const double curvature = em - 2.0 * best_error + ep;
    if (curvature > 0.0) {
      const double offset = std::clamp(0.5 * (em - ep) / curvature, -0.5, 0.5);
      delay += offset * (delay_candidate(settings_, 1) - delay_candidate(settings_, 0));
    }
  }
  estimate_.valid = true;
  estimate_.delay = delay;
  estimate_.lag = lag_candidate(j);
  estimate_.residual = weight_ > 0.0 ? std::sqrt(best_error / weight_) : 0.0;
}

}  // namespace safenav::controller
