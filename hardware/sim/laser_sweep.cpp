#include "hardware/sim/laser_sweep.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace safenav::hardware::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kTimeEps = 1e-12;  // [s] the world's event tolerance

/// Distance along the unit ray (ux, uy) from (ox, oy) to a circle; +inf if it misses or the
/// origin is inside (maps::LaserSimulator's rule).
double ray_circle(double ox, double oy, double ux, double uy, double cx, double cy, double r) {
  const double dx = ox - cx, dy = oy - cy;
  const double c = dx * dx + dy * dy - r * r;
  if (c <= 0.0) return kInf;
  const double b = ux * dx + uy * dy;
  if (b >= 0.0) return kInf;
  const double disc = b * b - c;
  if (disc < 0.0) return kInf;
  return -b - std::sqrt(disc);
}

}  // namespace

LaserSweep::LaserSweep(const maps::LaserGeometry& geometry, const maps::LaserNoise& noise,
                       const LaserTiming& timing, std::uint64_t seed)
    : geometry_(geometry),
      noise_(noise),
      timing_(timing),
      dt_beam_(geometry.time_increment()),
      rng_(seed ^ 0xd1b54a32d192ed03ULL) {
  const int beams = geometry_.beams();
  beam_angle_.reserve(static_cast<std::size_t>(beams));
  for (int i = 0; i < beams; ++i)
    beam_angle_.push_back(geometry_.angle_of(geometry_.first_step + i));
  // Scans in flight at once: the one being measured plus those waiting out the latency.
  const double in_flight = (beams - 1) * dt_beam_ + timing_.delivery_latency;
  const auto slots = static_cast<std::size_t>(std::ceil(in_flight / geometry_.scan_period)) + 2;
  ring_.resize(slots);
  ready_.resize(slots);
  for (LaserScan& s : ring_) {
    s.ranges.resize(static_cast<std::size_t>(beams));
    s.angle_min = geometry_.angle_min();
    s.angle_increment = geometry_.angle_increment();
    s.scan_period = geometry_.scan_period;
    s.time_increment = timing_.sweep ? dt_beam_ : 0.0;
    s.range_min = geometry_.range_min;
    s.range_max = geometry_.range_max;
  }
}

void LaserSweep::begin(double t, std::uint64_t sequence) {
  if (size_ == ring_.size()) {  // cannot happen with the sizing above; keep the newest
    head_ = (head_ + 1) % ring_.size();
    --size_;
  }
  LaserScan& s = next_slot();
  s.sequence = sequence;
  s.stamp = t;
  measuring_ = true;
  next_beam_ = 0;
  scan_start_ = t;
  scan_end_ = t + (geometry_.beams() - 1) * dt_beam_;
}

void LaserSweep::measure(const maps::LaserSimulator& laser, double t0, const Pose2& laser0,
                         std::span<const maps::MovingCircle> people0, double t1,
                         const Pose2& laser1, std::span<const maps::MovingCircle> people1) {
  if (!measuring_) return;
  LaserScan& s = next_slot();
  const int beams = geometry_.beams();
  const double span = t1 - t0;
  const double dyaw = wrap_angle(laser1.yaw - laser0.yaw);
  for (; next_beam_ < beams; ++next_beam_) {
    const double tb = scan_start_ + next_beam_ * dt_beam_;
    if (tb > t1 + kTimeEps) break;
    const double f = span > 0.0 ? std::clamp((tb - t0) / span, 0.0, 1.0) : 1.0;
    const double x = laser0.x + f * (laser1.x - laser0.x);
    const double y = laser0.y + f * (laser1.y - laser0.y);
    const double a = laser0.yaw + f * dyaw + beam_angle_[static_cast<std::size_t>(next_beam_)];
    double range = std::isfinite(x) && std::isfinite(y) && std::isfinite(a)
                       ? laser.cast(x, y, a, geometry_.range_max)
                       : kInf;
    if (!people0.empty()) {
      const double ux = std::cos(a), uy = std::sin(a);
      for (std::size_t k = 0; k < people0.size(); ++k) {
        const maps::MovingCircle& p = people0[k];
        const maps::MovingCircle& q = people1[k];
        range = std::min(range, ray_circle(x, y, ux, uy, p.x + f * (q.x - p.x),
                                           p.y + f * (q.y - p.y), p.radius));
      }
    }
    if (std::isfinite(range)) {
      if (noise_.dropout_probability > 0.0 && uniform_(rng_) < noise_.dropout_probability) {
        range = kInf;
      } else if (noise_.range_stddev > 0.0) {
        range += noise_.range_stddev * gaussian_(rng_);
      }
    }
    s.ranges[static_cast<std::size_t>(next_beam_)] =
        range >= geometry_.range_min && range <= geometry_.range_max
            ? static_cast<float>(range)
            : std::numeric_limits<float>::infinity();
  }
  if (next_beam_ == beams) {
    measuring_ = false;
    commit(scan_end_ + timing_.delivery_latency);
  }
}

void LaserSweep::commit(double ready) {
  if (size_ == ring_.size()) {
    head_ = (head_ + 1) % ring_.size();
    --size_;
  }
  ready_[(head_ + size_) % ring_.size()] = ready;
  ++size_;
}

double LaserSweep::next_delivery() const { return size_ == 0 ? kInf : ready_[head_]; }

bool LaserSweep::deliver(double t, std::optional<LaserScan>& latest) {
  bool any = false;
  while (size_ > 0 && ready_[head_] <= t + kTimeEps) {
    const LaserScan& s = ring_[head_];
    if (!latest) latest.emplace();
    LaserScan& out = *latest;
    out.sequence = s.sequence;
    out.stamp = s.stamp;
    out.angle_min = s.angle_min;
    out.angle_increment = s.angle_increment;
    out.scan_period = s.scan_period;
    out.time_increment = s.time_increment;
    out.range_min = s.range_min;
    out.range_max = s.range_max;
    out.ranges.assign(s.ranges.begin(), s.ranges.end());
    head_ = (head_ + 1) % ring_.size();
    --size_;
    any = true;
  }
  return any;
}

void LaserSweep::clear() {
  head_ = size_ = 0;
  measuring_ = false;
}

}  // namespace safenav::hardware::sim
