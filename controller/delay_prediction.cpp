#include "controller/delay_prediction.hpp"

#include <algorithm>
#include <cmath>

namespace safenav::controller {

void CommandHistory::push(const Twist2& command) {
  items_[static_cast<std::size_t>(head_)] = command;
  head_ = (head_ + 1) % kCapacity;
  size_ = std::min(size_ + 1, kCapacity);
}

const Twist2& CommandHistory::ago(int k) const {
  return items_[static_cast<std::size_t>((head_ - k + 2 * kCapacity) % kCapacity)];
}

namespace {

/// Substep of the prediction [s]: each is an exact arc at the substep's mean velocity, so the
/// error against the 1 ms plant integration stays well below a millimetre over 0.1 s.
constexpr double kPredictionStep = 0.005;

double slew(double from, double to, double max_change) {
  return from + std::clamp(to - from, -max_change, max_change);
}

void integrate_arc(Pose2& pose, double v, double omega, double h) {
  const double dyaw = omega * h;
  const double sinc = std::abs(dyaw) < 1e-6 ? 1.0 - dyaw * dyaw / 6.0 : std::sin(dyaw) / dyaw;
  const double cosc = std::abs(dyaw) < 1e-6 ? 0.5 * dyaw : (1.0 - std::cos(dyaw)) / dyaw;
  const double c = std::cos(pose.yaw);
  const double s = std::sin(pose.yaw);
  pose.x += v * h * (c * sinc - s * cosc);
  pose.y += v * h * (s * sinc + c * cosc);
  pose.yaw += dyaw;
}

/// The command in force at time s after now: the newest one that has arrived by then.
template <class Ago>
Twist2 command_at(double s, double delay, double period, int count, const Twist2& hold,
                  const Ago& ago) {
  // Sent k periods ago, it arrives at -k T + delay <= s, i.e. k >= (delay - s)/T.
  const int k = std::max(1, static_cast<int>(std::ceil((delay - s) / period - 1e-9)));
  return k <= count ? ago(k) : hold;
}

template <class Ago>
Prediction predict(const Twist2& velocity, int count, const Ago& ago, double delay, double period,
                   const UnicycleLimits& limits) {
  Prediction p{{0.0, 0.0, 0.0}, velocity};
  if (!(delay > 0.0)) return p;
  // Substeps divide the period, so none straddles the arrival of a command.
  const double h = period / std::max(1.0, std::ceil(period / kPredictionStep - 1e-9));
  const int steps = std::max(1, static_cast<int>(std::ceil(delay / h - 1e-9)));
  for (int i = 0; i < steps; ++i) {
    const double hi = std::min(h, delay - i * h);
    if (hi <= 0.0) break;
    Twist2 cmd = command_at(i * h + 0.5 * hi, delay, period, count, velocity, ago);
    cmd.v = std::clamp(cmd.v, -limits.max_reverse_speed, limits.max_forward_speed);
    cmd.omega = std::clamp(cmd.omega, -limits.max_yaw_rate, limits.max_yaw_rate);
    const Twist2 before = p.velocity;
    p.velocity.v = slew(p.velocity.v, cmd.v, limits.max_linear_acceleration * h);
    p.velocity.omega = slew(p.velocity.omega, cmd.omega, limits.max_angular_acceleration * h);
    integrate_arc(p.pose, 0.5 * (before.v + p.velocity.v), 0.5 * (before.omega + p.velocity.omega),
                  h);
  }
  p.pose.yaw = wrap_angle(p.pose.yaw);
  return p;
}

}  // namespace

Prediction predict_over_delay(const Twist2& velocity, std::span<const Twist2> sent, double delay,
                              double period, const UnicycleLimits& limits) {
  const int n = static_cast<int>(sent.size());
  return predict(
      velocity, n, [&](int k) { return sent[static_cast<std::size_t>(n - k)]; }, delay, period,
      limits);
}

Prediction predict_over_delay(const Twist2& velocity, const CommandHistory& history, double delay,
                              double period, const UnicycleLimits& limits) {
  return predict(
      velocity, history.size(), [&](int k) { return history.ago(k); }, delay, period, limits);
}

ObstacleSet compensate_obstacles(const ObstacleSet& at_scan, const Pose2& scan_pose,
                                 const Pose2& predicted, double elapsed, double position_error,
                                 double yaw_error) {
  const Pose2 q = compose(inverse(predicted), scan_pose);
  const double c = std::cos(q.yaw);
  const double s = std::sin(q.yaw);
  ObstacleSet out;
  for (const Obstacle& o : at_scan.view()) {
    Obstacle m = o;
    m.vx = c * o.vx - s * o.vy;
    m.vy = s * o.vx + c * o.vy;
    m.x = q.x + c * o.x - s * o.y + m.vx * elapsed;
    m.y = q.y + s * o.x + c * o.y + m.vy * elapsed;
    m.radius = o.radius + position_error + std::hypot(m.x, m.y) * yaw_error;
    out.push(m);
  }
  return out;
}

}  // namespace safenav::controller
