#include "maps/laser_simulator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "maps/distance_field.hpp"

namespace safenav::maps {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
/// Cells walked exactly before the distance field is consulted again.
constexpr int kWalkCells = 16;
/// Beams traced at once, interleaved step by step: each beam's steps are a chain of dependent
/// loads from the distance field, and interleaving lets the CPU overlap 16 such chains.
constexpr int kLanes = 16;
/// Taken off every inherited disc radius [cells]: covers the rounding of t * chord (<= 1e-11
/// cells on a 20000-cell map), so a jump never lands on or past a blocking cell's boundary.
constexpr double kJumpMargin = 1e-7;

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
  tiles_x_ = static_cast<std::size_t>((frame_.width + 7) / 8);
  blocking_bits_.assign(tiles_x_ * static_cast<std::size_t>((frame_.height + 7) / 8), 0);
  constexpr int kBlock = 1 << kBlockShift;
  blocks_x_ = static_cast<std::size_t>((frame_.width + kBlock - 1) / kBlock);
  distance_.assign(blocks_x_ * static_cast<std::size_t>((frame_.height + kBlock - 1) / kBlock),
                   255);
  for (int row = 0; row < frame_.height; ++row) {
    for (int col = 0; col < frame_.width; ++col) {
      // Free cells are at least one cell from a blocking one, so only blocking cells give 0.
      const float e = exact[frame_.index(col, row)];
      const auto d = static_cast<std::uint8_t>(std::min(255.0f, std::floor(e)));
      std::uint8_t& block = distance_[static_cast<std::size_t>(row >> kBlockShift) * blocks_x_ +
                                      static_cast<std::size_t>(col >> kBlockShift)];
      block = std::min(block, d);
      if (d == 0) blocking_bits_[tile_index(col, row)] |= std::uint64_t{1} << tile_bit(col, row);
    }
  }
  for (int i = 0; i < geometry_.beams(); ++i) {
    beam_cos_.push_back(std::cos(geometry_.angle_of(geometry_.first_step + i)));
    beam_sin_.push_back(std::sin(geometry_.angle_of(geometry_.first_step + i)));
  }
  chord_per_cell_ = 2.0 * std::sin(0.5 * geometry_.angle_increment()) * (1.0 + 1e-9);
  lanes_.resize(static_cast<std::size_t>(std::min(kLanes, geometry_.beams())));
  hits_.resize(static_cast<std::size_t>(geometry_.beams()));
}

void LaserSimulator::set_noise(const LaserNoise& noise) {
  validate_noise(noise);
  noise_ = noise;
}

void LaserSimulator::start_ray(Ray& ray, double ox, double oy, double ux, double uy,
                               double t_max) const {
  ray = Ray{ox, oy, ux, uy, 0.0, t_max, kInf, false};
  auto clip = [&ray](double o, double u, double hi) {
    if (u == 0.0) return o >= 0.0 && o < hi;
    double a = (0.0 - o) / u;
    double b = (hi - o) / u;
    if (a > b) std::swap(a, b);
    ray.t = std::max(ray.t, a);
    ray.t1 = std::min(ray.t1, b);
    return ray.t <= ray.t1;
  };
  ray.active = clip(ox, ux, frame_.width) && clip(oy, uy, frame_.height);
}

// Sphere tracing: at a point in cell c, no blocking cell is nearer than
// distance(c) - sqrt(2) cells (half a diagonal for the point's offset from c's centre, half for
// the blocking cell's extent), so stepping that far cannot skip one. Near obstacles the ray
// walks the grid cell by cell (Amanatides & Woo) and ends at the exact entry distance.
void LaserSimulator::prefetch(const Ray& ray) const {
  if (!(ray.t <= ray.t1)) return;
  const int col = std::clamp(static_cast<int>(ray.ox + ray.t * ray.ux), 0, frame_.width - 1);
  const int row = std::clamp(static_cast<int>(ray.oy + ray.t * ray.uy), 0, frame_.height - 1);
  __builtin_prefetch(&distance_[static_cast<std::size_t>(row >> kBlockShift) * blocks_x_ +
                                static_cast<std::size_t>(col >> kBlockShift)]);
  __builtin_prefetch(&blocking_bits_[tile_index(col, row)]);
}

void LaserSimulator::advance(Ray& ray, Chain* chain) const {
  if (ray.t > ray.t1) {
    ray.active = false;
    return;
  }
  const double px = ray.ox + ray.t * ray.ux;
  const double py = ray.oy + ray.t * ray.uy;
  // After clipping px, py lie in [0, w] x [0, h] up to rounding, so truncation is floor.
  int col = std::clamp(static_cast<int>(px), 0, frame_.width - 1);
  int row = std::clamp(static_cast<int>(py), 0, frame_.height - 1);
  const int d = block_distance(col, row);
  if (d >= 2 && chain != nullptr && chain->recording) {
    // The disc just measured is free and starts where the chain's coverage ends.
    if (chain->size < kChainCapacity) {
      chain->discs[chain->size++] = {ray.t, d - std::numbers::sqrt2};
    } else {
      chain->recording = false;  // a prefix of the coverage is still valid
    }
  }
  if (d >= 4) {  // rounded down, so d - sqrt(2) >= 2.58 cells is a safe step
    ray.t += d - std::numbers::sqrt2;
    prefetch(ray);
    return;
  }
  if (blocking(col, row)) {  // reached through free space: the entry is here
    ray.hit = ray.t;
    ray.active = false;
    return;
  }
  // The walk leaves the discs' coverage behind: nothing after it may join the chain.
  if (chain != nullptr) chain->recording = false;
  const int step_x = ray.ux > 0.0 ? 1 : -1;
  const int step_y = ray.uy > 0.0 ? 1 : -1;
  const double delta_x = ray.ux != 0.0 ? 1.0 / std::abs(ray.ux) : kInf;
  const double delta_y = ray.uy != 0.0 ? 1.0 / std::abs(ray.uy) : kInf;
  double next_x = ray.ux != 0.0 ? ray.t + ((ray.ux > 0.0 ? col + 1 : col) - px) / ray.ux : kInf;
  double next_y = ray.uy != 0.0 ? ray.t + ((ray.uy > 0.0 ? row + 1 : row) - py) / ray.uy : kInf;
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
  while (ray.active) advance(ray, nullptr);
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
  // Lane L sweeps the contiguous sector [L * per_lane, (L + 1) * per_lane) so that each beam
  // follows its neighbour and inherits its chain; lanes advance one step each in turn.
  const int per_lane = (beams + kLanes - 1) / kLanes;
  for (std::size_t l = 0; l < lanes_.size(); ++l) {
    Lane& lane = lanes_[l];
    lane.beam = std::min(beams, static_cast<int>(l) * per_lane);
    lane.end = std::min(beams, lane.beam + per_lane);
    lane.chain.size = 0;
    lane.ray.active = false;
    if (lane.beam < lane.end) start_lane_beam(lane, o.x, o.y, t_max, cos_yaw, sin_yaw);
  }
  for (bool any = true; any;) {
    any = false;
    for (Lane& lane : lanes_) {
      if (lane.beam >= lane.end) continue;
      any = true;
      if (!lane.ray.active) {
        hits_[static_cast<std::size_t>(lane.beam)] = lane.ray.hit;
        if (++lane.beam >= lane.end) continue;
        start_lane_beam(lane, o.x, o.y, t_max, cos_yaw, sin_yaw);
        if (!lane.ray.active) continue;
      }
      advance(lane.ray, &lane.chain);
    }
  }

  // People, noise and range limits, in beam order (the noise sequence depends on the seed only).
  const double dt = geometry_.time_increment();
  for (int i = 0; i < beams; ++i) {
    const std::size_t b = static_cast<std::size_t>(i);
    double range = hits_[b] * frame_.resolution;
    if (!people.empty()) {
      const double cos_a = cos_yaw * beam_cos_[b] - sin_yaw * beam_sin_[b];
      const double sin_a = sin_yaw * beam_cos_[b] + cos_yaw * beam_sin_[b];
      const double tau = i * dt;
      for (const MovingCircle& p : people) {
        range = std::min(range, ray_circle(pose.x, pose.y, cos_a, sin_a, p.x + p.vx * tau,
                                           p.y + p.vy * tau, p.radius));
      }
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

// Beam coherence. All beams of a scan leave the same origin o; beam i has unit direction u_i and
// beam i + 1 is turned by the constant increment a, so at equal distance t their points are
// |p_(i+1)(t) - p_i(t)| = t |u_(i+1) - u_i| = t * 2 sin(a / 2) = chord(t) apart. If the open disc
// of radius r about p_i(t) holds no point of a blocking cell, the disc of radius r - chord(t)
// about p_(i+1)(t) lies inside it and is free too; along beam i + 1 it covers the interval
// (t - r', t + r'), r' = r - chord(t). Beam i's chain is a list of such discs whose intervals
// cover [start_i, T] without a gap (each sphere step starts where the previous disc ends; the
// walk ends the chain). For beam i + 1, start from covered = its own clipped start and take the
// shrunk discs in order while t_k - r'_k <= covered (a disc with r'_k <= 0 is dropped): every
// point of [start, covered) then lies in a free disc, so beam i + 1 starts tracing at covered
// with no field loads before it. For discs from consecutive sphere steps (t_(k+1) = t_k + r_k)
// the condition is exactly r_(k+1) >= chord_k + chord_(k+1). The kept discs are beam i + 1's own
// chain, extended by its own sphere steps from covered on. Points outside the map are free
// (beams leaving it see nothing), so clipping to the map needs no special case. The result is
// identical to tracing from the start: the range is found by the same exact grid walk.
bool LaserSimulator::start_lane_beam(Lane& lane, double ox, double oy, double t_max, double cos_yaw,
                                     double sin_yaw) const {
  if (lane.beam >= lane.end) return false;
  const std::size_t i = static_cast<std::size_t>(lane.beam);
  const double cos_a = cos_yaw * beam_cos_[i] - sin_yaw * beam_sin_[i];
  const double sin_a = sin_yaw * beam_cos_[i] + cos_yaw * beam_sin_[i];
  // The same direction in the grid frame (rotated by -origin.yaw).
  const double gux = frame_.cos_yaw * cos_a + frame_.sin_yaw * sin_a;
  const double guy = -frame_.sin_yaw * cos_a + frame_.cos_yaw * sin_a;
  start_ray(lane.ray, ox, oy, gux, guy, t_max);
  Chain& chain = lane.chain;
  if (!lane.ray.active) {  // misses the map: nothing to inherit from this beam
    chain.size = 0;
    chain.recording = false;
    return true;
  }
  double covered = lane.ray.t;
  int kept = 0;
  for (int k = 0; k < chain.size; ++k) {
    const Disc disc = chain.discs[k];
    const double r = disc.r - disc.t * chord_per_cell_ - kJumpMargin;
    if (r <= 0.0) continue;
    if (disc.t - r > covered) break;
    chain.discs[kept++] = {disc.t, r};
    covered = std::max(covered, disc.t + r);
  }
  chain.size = kept;
  chain.recording = true;
  lane.ray.t = covered;
  prefetch(lane.ray);
  return true;
}

}  // namespace safenav::maps
