#include "maps/laser_simulator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "maps/distance_field.hpp"
#include "maps/laser_trace.hpp"

namespace safenav::maps {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
/// Cells walked exactly before the distance field is consulted again.
constexpr int kWalkCells = 16;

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
    : frame_(map.frame()), geometry_(std::move(geometry)), noise_(noise), rng_(seed) {
  geometry_.validate();
  validate_noise(noise_);
  BlockingPolicy policy;
  policy.unknown_blocks = unknown == UnknownPolicy::Blocking;
  policy.outside_blocks = false;  // beams that leave the map see nothing
  const std::vector<float> exact = distance_to_blocking(map, policy);
  layout_ = detail::FieldLayout::of(frame_.width, frame_.height);
  distance_.assign(layout_.bytes(), 0);
  for (int row = 0; row < frame_.height; ++row) {
    for (int col = 0; col < frame_.width; ++col) {
      // Free cells are at least one cell from a blocking one, so only blocking cells get 0.
      const auto d =
          static_cast<std::uint8_t>(std::min(255.0f, std::floor(exact[frame_.index(col, row)])));
      distance_[layout_.offset(col, row)] = d;
    }
  }
  for (int i = 0; i < geometry_.beams(); ++i) {
    beam_cos_.push_back(std::cos(geometry_.angle_of(geometry_.first_step + i)));
    beam_sin_.push_back(std::sin(geometry_.angle_of(geometry_.first_step + i)));
  }
  const auto beams = static_cast<std::size_t>(geometry_.beams());
  for (auto* v : {&cos_a_, &sin_a_, &ray_t0_, &ray_t1_, &ray_ux_, &ray_uy_, &ray_inv_ux_,
                  &ray_inv_uy_, &hit_}) {
    v->resize(beams);
  }
  ray_beam_.resize(beams);
  if (avx512_available()) tracer_ = Tracer::Avx512;
}

bool LaserSimulator::avx512_available() const {
  return detail::avx512_tracer_available() &&
         layout_.bytes() < static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max());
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

void LaserSimulator::start_ray(Ray& ray, double ox, double oy, double ux, double uy,
                               double t_max) const {
  // One division per axis, reused by every grid walk of the ray.
  const double inv_ux = ux != 0.0 ? 1.0 / ux : 0.0;
  const double inv_uy = uy != 0.0 ? 1.0 / uy : 0.0;
  ray = Ray{ox, oy, ux, uy, inv_ux, inv_uy, 0.0, t_max, kInf, false};
  auto clip = [&ray](double o, double u, double inv, double hi) {
    if (u == 0.0) return o >= 0.0 && o < hi;
    double a = (0.0 - o) * inv;
    double b = (hi - o) * inv;
    if (a > b) std::swap(a, b);
    ray.t = std::max(ray.t, a);
    ray.t1 = std::min(ray.t1, b);
    return ray.t <= ray.t1;
  };
  ray.active = clip(ox, ux, inv_ux, frame_.width) && clip(oy, uy, inv_uy, frame_.height);
}

// Sphere tracing: at a point in cell c, no blocking cell is nearer than
// distance(c) - sqrt(2) cells (half a diagonal for the point's offset from c's centre, half for
// the blocking cell's extent), so stepping that far cannot skip one. Near obstacles the ray
// walks the grid cell by cell (Amanatides & Woo) and ends at the exact entry distance.
void LaserSimulator::advance(Ray& ray) const {
  if (ray.t > ray.t1) {
    ray.active = false;
    return;
  }
  const double px = ray.ox + ray.t * ray.ux;
  const double py = ray.oy + ray.t * ray.uy;
  // After clipping px, py lie in [0, w] x [0, h] up to rounding, so truncation is floor.
  int col = std::clamp(static_cast<int>(px), 0, frame_.width - 1);
  int row = std::clamp(static_cast<int>(py), 0, frame_.height - 1);
  const int d = distance_[layout_.offset(col, row)];
  if (d >= 4) {  // rounded down, so d - sqrt(2) >= 2.58 cells is a safe step
    ray.t += d - std::numbers::sqrt2;
    return;
  }
  if (d == 0) {
    ray.hit = ray.t;
    ray.active = false;
    return;
  }
  const int step_x = ray.ux > 0.0 ? 1 : -1;
  const int step_y = ray.uy > 0.0 ? 1 : -1;
  const double delta_x = ray.ux != 0.0 ? std::abs(ray.inv_ux) : kInf;
  const double delta_y = ray.uy != 0.0 ? std::abs(ray.inv_uy) : kInf;
  double next_x = ray.ux != 0.0 ? ray.t + ((ray.ux > 0.0 ? col + 1 : col) - px) * ray.inv_ux : kInf;
  double next_y = ray.uy != 0.0 ? ray.t + ((ray.uy > 0.0 ? row + 1 : row) - py) * ray.inv_uy : kInf;
  double entry = ray.t;
  for (int k = 0; k < kWalkCells; ++k) {
    if (next_x < next_y) {
      col += step_x;
      entry = next_x;
      next_x += delta_x;
    } else {
      row += step_y;
      entry = next_y;
      next_y += delta_y;
    }
    if (entry > ray.t1 || !frame_.contains(col, row)) {
      ray.active = false;
      return;
    }
    if (blocking(col, row)) {
      ray.hit = entry;
      ray.active = false;
      return;
    }
  }
  ray.t = entry;
}

double LaserSimulator::cast_grid(double ox, double oy, double ux, double uy, double t_max) const {
  Ray ray;
  start_ray(ray, ox, oy, ux, uy, t_max);
  while (ray.active) advance(ray);
  return ray.hit;
}

double LaserSimulator::cast(double x, double y, double angle, double max_range) const {
  if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(angle) || !(max_range > 0.0)) {
    return kInf;
  }
  const Point2 o = frame_.world_to_grid(x, y);
  const double a = angle - frame_.origin.yaw;
  const double t = cast_grid(o.x, o.y, std::cos(a), std::sin(a), max_range / frame_.resolution);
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
  // Directions of every beam, and the queue of rays that meet the map.
  int queued = 0;
  for (int i = 0; i < beams; ++i) {
    const auto b = static_cast<std::size_t>(i);
    cos_a_[b] = cos_yaw * beam_cos_[b] - sin_yaw * beam_sin_[b];
    sin_a_[b] = sin_yaw * beam_cos_[b] + cos_yaw * beam_sin_[b];
    // The same direction in the grid frame (rotated by -origin.yaw).
    const double gux = frame_.cos_yaw * cos_a_[b] + frame_.sin_yaw * sin_a_[b];
    const double guy = -frame_.sin_yaw * cos_a_[b] + frame_.cos_yaw * sin_a_[b];
    Ray ray;
    start_ray(ray, o.x, o.y, gux, guy, t_max);
    hit_[b] = kInf;
    if (!ray.active) continue;
    const auto q = static_cast<std::size_t>(queued++);
    ray_t0_[q] = ray.t;
    ray_t1_[q] = ray.t1;
    ray_ux_[q] = ray.ux;
    ray_uy_[q] = ray.uy;
    ray_inv_ux_[q] = ray.inv_ux;
    ray_inv_uy_[q] = ray.inv_uy;
    ray_beam_[q] = i;
  }
  if (tracer_ == Tracer::Avx512) {
    const detail::TraceField field{distance_.data(), layout_};
    const detail::RayBatch batch{o.x,
                                 o.y,
                                 ray_t0_.data(),
                                 ray_t1_.data(),
                                 ray_ux_.data(),
                                 ray_uy_.data(),
                                 ray_inv_ux_.data(),
                                 ray_inv_uy_.data(),
                                 ray_beam_.data(),
                                 queued};
    detail::trace_avx512(field, batch, hit_.data());
  } else {
    trace_scalar(o.x, o.y, queued);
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

void LaserSimulator::trace_scalar(double ox, double oy, int count) {
  // Rays are traced in batches, interleaved step by step: one ray's steps form a chain of
  // dependent memory loads, and interleaving lets the CPU overlap several chains.
  constexpr int kBatch = 16;
  Ray rays[kBatch];
  for (int first = 0; first < count; first += kBatch) {
    const int n = std::min(kBatch, count - first);
    for (int k = 0; k < n; ++k) {
      const auto q = static_cast<std::size_t>(first + k);
      rays[k] = Ray{ox,         oy,         ray_ux_[q], ray_uy_[q], ray_inv_ux_[q], ray_inv_uy_[q],
                    ray_t0_[q], ray_t1_[q], kInf,       true};
    }
    for (bool any = true; any;) {
      any = false;
      for (int k = 0; k < n; ++k) {
        if (rays[k].active) {
          advance(rays[k]);
          any = true;
        }
      }
    }
    for (int k = 0; k < n; ++k) {
      hit_[static_cast<std::size_t>(ray_beam_[static_cast<std::size_t>(first + k)])] = rays[k].hit;
    }
  }
}

}  // namespace safenav::maps
