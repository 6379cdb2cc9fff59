#include "maps/laser_simulator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "maps/distance_field.hpp"
#include "maps/laser_trace.hpp"

namespace safenav::maps {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

void validate_noise(const LaserNoise& noise) {
  if (!std::isfinite(noise.range_stddev) || noise.range_stddev < 0.0) {
    std::ostringstream m;
    m << "laser noise range_stddev = " << noise.range_stddev << " m is invalid: must be >= 0";
    throw std::invalid_argument(m.str());
  }
  if (!std::isfinite(noise.dropout_probability) || noise.dropout_probability < 0.0 ||
      noise.dropout_probability > 1.0) {
    std::ostringstream m;
    m << "laser noise dropout_probability = " << noise.dropout_probability
      << " is invalid: must be in [0, 1]";
    throw std::invalid_argument(m.str());
  }
}

/// First intersection distance [m] of a ray (origin o, unit direction u) with a circle, or
/// +infinity. A circle that contains the origin is not seen (the laser is inside it).
double ray_circle(double ox, double oy, double ux, double uy, double cx, double cy, double r) {
  const double dx = ox - cx;
  const double dy = oy - cy;
  const double c = dx * dx + dy * dy - r * r;
  if (c <= 0.0) return kInf;
  const double b = ux * dx + uy * dy;
  if (b >= 0.0) return kInf;  // moving away from the centre
  const double disc = b * b - c;
  if (disc < 0.0) return kInf;
  return -b - std::sqrt(disc);
}

}  // namespace

LaserSimulator::LaserSimulator(const OccupancyMap& map, LaserGeometry geometry, LaserNoise noise,
                               std::uint64_t seed, UnknownPolicy unknown)
    : frame_(map.frame()),
      geometry_(std::move(geometry)),
      noise_(noise),
      queue_(geometry_.beams()),
      rng_(seed) {
  geometry_.validate();
  validate_noise(noise_);
  BlockingPolicy policy;
  policy.unknown_blocks = unknown == UnknownPolicy::Blocking;
  policy.outside_blocks = false;  // beams that leave the map see nothing
  layout_ = detail::FieldLayout::of(frame_.width, frame_.height);
  field_ = detail::make_field(layout_, distance_to_blocking(map, policy));
  for (int i = 0; i < geometry_.beams(); ++i) {
    beam_cos_.push_back(std::cos(geometry_.angle_of(geometry_.first_step + i)));
    beam_sin_.push_back(std::sin(geometry_.angle_of(geometry_.first_step + i)));
  }
  const auto beams = static_cast<std::size_t>(geometry_.beams());
  for (auto* v : {&cos_a_, &sin_a_, &hit_}) v->resize(beams);
  if (avx512_available()) tracer_ = Tracer::Avx512;
}

bool LaserSimulator::avx512_available() const {
  return detail::avx512_available() &&
         layout_.words() < static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max());
}

void LaserSimulator::set_tracer(Tracer tracer) {
  if (tracer == Tracer::Avx512 && !avx512_available()) {
    throw std::invalid_argument(
        "LaserSimulator::set_tracer: the AVX-512 tracer is unavailable (this CPU lacks "
        "AVX-512F/VL, or the map has 2^31 cells or more)");
  }
  tracer_ = tracer;
}

void LaserSimulator::set_noise(const LaserNoise& noise) {
  validate_noise(noise);
  noise_ = noise;
}

double LaserSimulator::cast(double x, double y, double angle, double max_range) const {
  if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(angle) || !(max_range > 0.0)) {
    return kInf;
  }
  const Point2 o = frame_.world_to_grid(x, y);
  const double a = angle - frame_.origin.yaw;
  const double t = detail::trace_one({field_.data(), layout_}, o.x, o.y, std::cos(a), std::sin(a),
                                     max_range / frame_.resolution);
  return t * frame_.resolution;
}

void LaserSimulator::scan(const Pose2& pose, std::span<const MovingCircle> people,
                          std::span<float> ranges_out) {
  const int beams = geometry_.beams();
  if (ranges_out.size() != static_cast<std::size_t>(beams)) {
    std::ostringstream m;
    m << "LaserSimulator::scan: ranges_out has " << ranges_out.size() << " entries, the "
      << geometry_.model << " scan has " << beams;
    throw std::invalid_argument(m.str());
  }
  constexpr float kNoReturn = std::numeric_limits<float>::infinity();
  if (!std::isfinite(pose.x) || !std::isfinite(pose.y) || !std::isfinite(pose.yaw)) {
    std::fill(ranges_out.begin(), ranges_out.end(), kNoReturn);
    return;
  }
  const Point2 o = frame_.world_to_grid(pose.x, pose.y);
  const double t_max = geometry_.range_max / frame_.resolution;
  const double cos_yaw = std::cos(pose.yaw);
  const double sin_yaw = std::sin(pose.yaw);
  const double dt = geometry_.time_increment();
  const detail::BeamFan fan{o.x,
                            o.y,
                            cos_yaw,
                            sin_yaw,
                            frame_.cos_yaw,
                            frame_.sin_yaw,
                            t_max,
                            beam_cos_.data(),
                            beam_sin_.data(),
                            beams};
  const detail::TraceField field{field_.data(), layout_};
  // Out of the map's reach (field_in_reach) neither kernel queues a ray; people are still drawn.
  if (tracer_ == Tracer::Avx512) {
    detail::queue_rays_avx512(layout_, fan, cos_a_.data(), sin_a_.data(), hit_.data(), queue_);
    detail::trace_avx512(field, queue_, hit_.data());
  } else {
    detail::queue_rays(layout_, fan, cos_a_.data(), sin_a_.data(), hit_.data(), queue_);
    detail::trace(field, queue_, hit_.data());
  }
  for (int i = 0; i < beams; ++i) {
    const auto b = static_cast<std::size_t>(i);
    double range = hit_[b] * frame_.resolution;
    const double tau = i * dt;
    for (const MovingCircle& p : people) {
      range = std::min(range, ray_circle(pose.x, pose.y, cos_a_[b], sin_a_[b], p.x + p.vx * tau,
                                         p.y + p.vy * tau, p.radius));
    }
    if (std::isfinite(range)) {
      if (noise_.dropout_probability > 0.0 && rng_.uniform() < noise_.dropout_probability) {
        range = kInf;
      } else if (noise_.range_stddev > 0.0) {
        range += noise_.range_stddev * gaussian_(rng_);
      }
    }
    ranges_out[b] = (range >= geometry_.range_min && range <= geometry_.range_max)
                        ? static_cast<float>(range)
                        : kNoReturn;
  }
}

}  // namespace safenav::maps
