#pragma once
// A simulated Hokuyo laser on an occupancy map: exact beam/cell intersections (sphere tracing on
// a distance field, finished by a grid walk), moving circular people, range noise and dropouts.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "controller/pose.hpp"
#include "maps/clearance_map.hpp"
#include "maps/laser_random.hpp"
#include "maps/laser_trace.hpp"
#include "maps/occupancy_map.hpp"

namespace safenav::maps {

/// Scan geometry of a Hokuyo SCIP 2.0 model (the PP reply; docs/design devices.md §2.6-2.7).
struct LaserGeometry {
  std::string model;            ///< e.g. "UTM-30LX"
  int first_step{0};            ///< AMIN: first measured step
  int last_step{0};             ///< AMAX: last measured step
  int front_step{0};            ///< AFRT: the step pointing straight ahead (+x)
  int steps_per_revolution{0};  ///< ARES
  double range_min{0.0};        ///< DMIN [m]
  double range_max{0.0};        ///< DMAX [m]
  double scan_period{0.0};      ///< 60 / SCAN [s]

  static LaserGeometry urg_04lx();  ///< 44..725, front 384, 1024/rev, 0.02..5.6 m, 100 ms
  static LaserGeometry utm_30lx();  ///< 0..1080, front 540, 1440/rev, 0.023..60 m, 25 ms
  static LaserGeometry ust_10lx();  ///< 0..1080, front 540, 1440/rev, 0.02..30 m, 25 ms

  /// Beam angle of a step [rad], counter-clockwise from the laser's +x axis.
  double angle_of(int step) const;
  /// Number of beams in a full scan (cluster 1): last_step - first_step + 1.
  int beams() const { return last_step - first_step + 1; }
  double angle_min() const { return angle_of(first_step); }  ///< [rad]
  double angle_increment() const;                            ///< [rad] between beams
  double time_increment() const;                             ///< [s] between beams
  /// Throws std::invalid_argument naming the field if the geometry is inconsistent.
  void validate() const;
};

/// A moving disc (a person's legs/body) in the map frame, constant velocity during a scan.
struct MovingCircle {
  double x{0.0};       ///< [m] centre at the scan's first step
  double y{0.0};       ///< [m]
  double radius{0.0};  ///< [m]
  double vx{0.0};      ///< [m/s]
  double vy{0.0};      ///< [m/s]
};

/// Measurement imperfections.
struct LaserNoise {
  double range_stddev{0.01};        ///< [m] zero-mean Gaussian added to every valid return
  double dropout_probability{0.0};  ///< chance a beam returns nothing (+infinity)
};

/// Simulated scans. Unknown cells block beams by default (docs/maps.md: SLAM maps draw walls in
/// the unknown band); beams leaving the map see nothing. Not thread safe (owns an RNG): one
/// instance per scanner thread. The map data is copied; the OccupancyMap need not outlive it.
class LaserSimulator {
 public:
  LaserSimulator(const OccupancyMap& map, LaserGeometry geometry, LaserNoise noise = {},
                 std::uint64_t seed = 1, UnknownPolicy unknown = UnknownPolicy::Blocking);

  /// One scan from `laser_pose_in_map`. ranges_out.size() must equal geometry().beams() (else
  /// std::invalid_argument); ranges_out[i] is the range [m] of step first_step + i; no return,
  /// out of [range_min, range_max] or dropout = +infinity. People move during the scan (beam i
  /// is taken time_increment() * i after the first). Allocation-free.
  void scan(const Pose2& laser_pose_in_map, std::span<const MovingCircle> people,
            std::span<float> ranges_out);

  /// Noise-free range [m] of one ray against the static map only; +infinity if nothing within
  /// max_range [m]. Exposed for tests and for the controller's ground-truth checks.
  double cast(double x, double y, double angle, double max_range) const;

  /// How scan() traces its rays: both give bit-identical ranges (maps/laser_trace.hpp); the
  /// vector kernel is faster and is the default where the CPU has AVX-512.
  enum class Tracer { Scalar, Avx512 };
  /// True if this machine runs Tracer::Avx512 (and the map is small enough for its 32-bit
  /// offsets: under 2^31 cells).
  bool avx512_available() const;
  /// Selects the tracer; std::invalid_argument if Avx512 is asked for where it is unavailable.
  void set_tracer(Tracer tracer);
  Tracer tracer() const { return tracer_; }

  const LaserGeometry& geometry() const { return geometry_; }
  const LaserNoise& noise() const { return noise_; }
  void set_noise(const LaserNoise& noise);

 private:
  GridFrame frame_;
  LaserGeometry geometry_;
  LaserNoise noise_;
  /// Per 4 x 4-cell block, its blocking cells and lower bounds of its cells' distances to the
  /// nearest blocking cell (maps/laser_trace.hpp): two bits per cell, so that far more of it
  /// stays in cache (a scan is bound by the latency of these reads). Tiled by layout_.
  std::vector<std::uint32_t> field_;
  detail::FieldLayout layout_;
  std::vector<double> beam_cos_;  ///< cos of each beam's angle in the laser frame
  std::vector<double> beam_sin_;  ///< sin of each beam's angle in the laser frame
  Tracer tracer_{Tracer::Scalar};
  /// Scratch of scan(), sized once: each beam's direction in the map frame and traced hit
  /// [cells], and the rays that meet the map.
  std::vector<double> cos_a_, sin_a_, hit_;
  detail::RayQueue queue_;
  Xoshiro256pp rng_;         ///< noise source (maps/laser_random.hpp), seeded by the constructor
  ZigguratNormal gaussian_;  ///< N(0, 1) from rng_
};

}  // namespace safenav::maps
