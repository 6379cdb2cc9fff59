#include "controller/obstacle_tracker.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <numbers>

namespace safenav::controller {

namespace tuning {
/// Invalid beams (dropouts, error codes) a cluster may span without being split.
constexpr int kMaxSkippedBeams = 2;
/// The centre of a disc of radius R lies ~ (pi/4) R behind the mean of its visible returns
/// (uniform in the lateral coordinate): push the centroid away from the sensor by that, with
/// R = width / 2, so a static post's centre does not wander as the robot drives around it.
constexpr double kCentreOffsetPerWidth = std::numbers::pi / 8.0;
}  // namespace tuning

namespace {

struct Range {
  const char* name;
  double value;
  double min;
  double max;
  const char* unit;
};

std::string number(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.6g", v);
  return buffer;
}

/// odom_from_sensor applied to a point of the sensor frame.
struct Transform {
  double x, y, c, s;
  void apply(double px, double py, double* ox, double* oy) const {
    *ox = x + c * px - s * py;
    *oy = y + s * px + c * py;
  }
};

bool finite(const Pose2& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.yaw);
}

}  // namespace

TrackerSettings tracker_settings(const ControllerParams& p) {
  TrackerSettings s;
  s.cluster_gap = p.track_cluster_gap;
  s.max_cluster_width = p.track_max_cluster_width;
  s.max_range = p.track_range;
  s.gate = p.track_gate;
  s.acceleration_noise = p.track_acceleration_noise;
  s.measurement_noise = p.track_measurement_noise;
  s.confirm_hits = p.track_confirm_hits;
  s.confirm_window = p.track_confirm_window;
  s.max_misses = p.track_max_misses;
  s.min_speed = p.track_min_speed;
  s.velocity_policy = p.track_velocity_policy;
  return s;
}

std::vector<std::string> validation_errors(const TrackerSettings& s) {
  const Range ranges[] = {
      {"cluster_gap", s.cluster_gap, 0.01, 2.0, "m"},
      {"max_cluster_width", s.max_cluster_width, 0.05, 5.0, "m"},
      {"min_cluster_points", static_cast<double>(s.min_cluster_points), 1, 100, ""},
      {"max_range", s.max_range, 0.1, 60.0, "m"},
      {"gate", s.gate, 0.01, 5.0, "m"},
      {"acceleration_noise", s.acceleration_noise, 0.001, 50.0, "m/s^2"},
      {"measurement_noise", s.measurement_noise, 0.001, 1.0, "m"},
      {"initial_speed_sigma", s.initial_speed_sigma, 0.01, 10.0, "m/s"},
      {"confirm_hits", static_cast<double>(s.confirm_hits), 1, 32, ""},
      {"confirm_window", static_cast<double>(s.confirm_window), 1, 32, ""},
      {"max_misses", static_cast<double>(s.max_misses), 0, 1000, ""},
      {"min_speed", s.min_speed, 0.0, 5.0, "m/s"},
      {"max_scan_gap", s.max_scan_gap, 0.001, 10.0, "s"},
      {"velocity_policy", static_cast<double>(s.velocity_policy), 0, 1, ""},
  };
  std::vector<std::string> errors;
  for (const Range& r : ranges) {
    if (std::isfinite(r.value) && r.value >= r.min && r.value <= r.max) continue;
    // Messages are built only for an invalid field: valid settings (the Navigator rebuilds the
    // tracker on the control thread when they change) cost no allocation.
    const std::string unit = r.unit[0] != '\0' ? std::string(" ") + r.unit : "";
    const std::string head = std::string(r.name) + " = " + number(r.value) + unit + " is invalid: ";
    if (!std::isfinite(r.value)) {
      errors.push_back(head + "must be finite");
    } else if (r.value < r.min) {
      errors.push_back(head + "must be >= " + number(r.min) + unit);
    } else {
      errors.push_back(head + "must be <= " + number(r.max) + unit);
    }
  }
  if (s.confirm_hits > s.confirm_window) {
    errors.push_back("confirm_hits = " + number(s.confirm_hits) +
                     " is invalid: must be <= confirm_window = " + number(s.confirm_window));
  }
  return errors;
}

const char* to_string(TrackerStatus status) {
  switch (status) {
    case TrackerStatus::Updated:
      return "Updated";
    case TrackerStatus::Repeated:
      return "Repeated";
    case TrackerStatus::Restarted:
      return "Restarted";
    case TrackerStatus::InvalidInput:
      return "InvalidInput";
  }
  return "Unknown";
}

ObstacleTracker::ObstacleTracker(const TrackerSettings& settings) : settings_(settings) {
  const std::vector<std::string> errors = validation_errors(settings);
  if (errors.empty()) return;
  std::string message = "ObstacleTracker: ";
  for (std::size_t i = 0; i < errors.size(); ++i) message += (i ? "; " : "") + errors[i];
  throw std::invalid_argument(message);
}

void ObstacleTracker::reset() {
  num_tracks_ = 0;
  num_clusters_ = 0;
  have_stamp_ = false;
  stats_ = {};
}

TrackerStatus ObstacleTracker::update(const ScanView& scan, const Pose2& odom_pose, double stamp) {
  const bool valid_scan = !scan.ranges.empty() && std::isfinite(scan.angle_min) &&
                          std::isfinite(scan.angle_increment) && scan.angle_increment != 0.0 &&
                          std::isfinite(scan.range_min) && finite(scan.sensor_pose);
  if (!valid_scan || !finite(odom_pose) || !std::isfinite(stamp)) {
    reset();
    return TrackerStatus::InvalidInput;
  }
  TrackerStatus status = TrackerStatus::Updated;
  double dt = 0.0;
  if (have_stamp_) {
    if (stamp == last_stamp_) return TrackerStatus::Repeated;
    dt = stamp - last_stamp_;
    if (dt < 0.0 || dt > settings_.max_scan_gap) {
      reset();
      status = TrackerStatus::Restarted;
      dt = 0.0;
    }
  }
  have_stamp_ = true;
  last_stamp_ = stamp;
  scan_yaw_ = odom_pose.yaw;
  stats_ = {};
  segment(scan, odom_pose);
  predict(dt);
  associate();
  correct_and_manage();
  return status;
}

int ObstacleTracker::segment(const ScanView& scan, const Pose2& odom_pose) {
  num_clusters_ = 0;
  const int n = static_cast<int>(std::min<std::size_t>(scan.ranges.size(), 1 << 20));
  const double max_range =
      std::min(std::isnan(scan.range_max) ? 0.0 : scan.range_max, settings_.max_range);
  const double cb = std::cos(odom_pose.yaw), sb = std::sin(odom_pose.yaw);
  const Pose2& m = scan.sensor_pose;
  const Transform odom_from_sensor{
      odom_pose.x + cb * m.x - sb * m.y, odom_pose.y + sb * m.x + cb * m.y,
      std::cos(odom_pose.yaw + m.yaw), std::sin(odom_pose.yaw + m.yaw)};
  auto valid = [&](int i) {
    const float r = scan.ranges[static_cast<std::size_t>(i)];
    return std::isfinite(r) && r >= scan.range_min && r <= max_range;
  };
  // Beam directions by rotating the previous one (no sin/cos per beam; the drift over a few
  // thousand beams is ~1e-13).
  const double ci = std::cos(scan.angle_increment), si = std::sin(scan.angle_increment);
  double ux = std::cos(scan.angle_min), uy = std::sin(scan.angle_min);

  const double gap2 = settings_.cluster_gap * settings_.cluster_gap;

  // The open cluster, in the sensor frame.
  int first = -1, last = -1, count = 0;
  double sum_x = 0, sum_y = 0, min_x = 0, max_x = 0, min_y = 0, max_y = 0, last_x = 0, last_y = 0;
  bool occluded_start = false;
  auto close = [&](int next_valid) {
    ++stats_.clusters;
    // Truncated by the scan edge, or its end hidden behind a nearer neighbour: the centre of
    // the visible part moves with the occluder, not with the object.
    const auto range = [&](int i) { return scan.ranges[static_cast<std::size_t>(i)]; };
    const bool occluded_end =
        last == n - 1 || (next_valid >= 0 && next_valid - last - 1 <= tuning::kMaxSkippedBeams &&
                          range(next_valid) < range(last));
    const double width = std::hypot(max_x - min_x, max_y - min_y);
    if (count < settings_.min_cluster_points || width > settings_.max_cluster_width) return;
    double cx = sum_x / count, cy = sum_y / count;
    const double distance = std::hypot(cx, cy);
    if (distance > 1e-9) {
      const double push = 1.0 + tuning::kCentreOffsetPerWidth * width / distance;
      cx *= push;
      cy *= push;
    }
    Cluster c;
    c.first_beam = first;
    c.last_beam = last;
    c.width = width;
    c.occluded = occluded_start || occluded_end;
    odom_from_sensor.apply(cx, cy, &c.x, &c.y);
    ++stats_.small_clusters;
    if (num_clusters_ < kMaxClusters) {
      clusters_[static_cast<std::size_t>(num_clusters_++)] = c;
      return;
    }
    // Full: the nearest clusters matter most, replace the farthest if this one is nearer.
    ++stats_.dropped_clusters;
    const double ox = odom_from_sensor.x, oy = odom_from_sensor.y;
    auto far = [&](const Cluster& k) { return (k.x - ox) * (k.x - ox) + (k.y - oy) * (k.y - oy); };
    Cluster* farthest = &clusters_[0];
    for (Cluster& k : clusters_) {
      if (far(k) > far(*farthest)) farthest = &k;
    }
    if (far(c) < far(*farthest)) *farthest = c;
  };

  for (int i = 0; i < n; ++i) {
    const double bx = ux, by = uy;  // direction of beam i
    const double next_ux = ux * ci - uy * si;
    uy = ux * si + uy * ci;
    ux = next_ux;
    if (!valid(i)) continue;
    const double range = scan.ranges[static_cast<std::size_t>(i)];
    const double px = range * bx, py = range * by;
    const bool joins = first >= 0 && i - last - 1 <= tuning::kMaxSkippedBeams &&
                       (px - last_x) * (px - last_x) + (py - last_y) * (py - last_y) <= gap2;
    if (!joins) {
      if (first >= 0) close(i);
      occluded_start = i == 0 || (last >= 0 && i - last - 1 <= tuning::kMaxSkippedBeams &&
                                  scan.ranges[static_cast<std::size_t>(last)] <
                                      scan.ranges[static_cast<std::size_t>(i)]);
      first = i;
      count = 0;
      sum_x = sum_y = 0.0;
      min_x = max_x = px;
      min_y = max_y = py;
    }
    last = i;
    ++count;
    sum_x += px;
    sum_y += py;
    min_x = std::min(min_x, px);
    max_x = std::max(max_x, px);
    min_y = std::min(min_y, py);
    max_y = std::max(max_y, py);
    last_x = px;
    last_y = py;
  }
  if (first >= 0) close(-1);
  return num_clusters_;
}

void ObstacleTracker::predict(double dt) {
  const double q = settings_.acceleration_noise * settings_.acceleration_noise;
  const double dt2 = dt * dt;
  for (int i = 0; i < num_tracks_; ++i) {
    Track& t = tracks_[static_cast<std::size_t>(i)];
    Filter& f = filters_[static_cast<std::size_t>(i)];
    t.x += t.vx * dt;
    t.y += t.vy * dt;
    // P <- F P F' + G q G' with F = [1 dt; 0 1], G = [dt^2/2; dt] (piecewise-constant
    // white acceleration of std acceleration_noise).
    const double pxx = f.pxx + 2.0 * dt * f.pxv + dt2 * f.pvv + 0.25 * q * dt2 * dt2;
    const double pxv = f.pxv + dt * f.pvv + 0.5 * q * dt2 * dt;
    const double pvv = f.pvv + q * dt2;
    f.pxx = pxx;
    f.pxv = pxv;
    f.pvv = pvv;
  }
}

void ObstacleTracker::associate() {
  // Gated global nearest neighbour: every (track, cluster) pair inside the gate, closest first.
  struct Pair {  // 8 bytes: the 2048 candidates take 16 KiB of stack
    float distance;
    std::int16_t track;
    std::int16_t cluster;
  };
  std::array<Pair, static_cast<std::size_t>(kMaxTracks) * kMaxClusters> pairs;
  std::size_t count = 0;
  for (int t = 0; t < num_tracks_; ++t) {
    const Track& track = tracks_[static_cast<std::size_t>(t)];
    for (int c = 0; c < num_clusters_; ++c) {
      const Cluster& cluster = clusters_[static_cast<std::size_t>(c)];
      const double d = std::hypot(cluster.x - track.x, cluster.y - track.y);
      if (d <= settings_.gate) {
        pairs[count++] = {static_cast<float>(d), static_cast<std::int16_t>(t),
                          static_cast<std::int16_t>(c)};
      }
    }
  }
  std::sort(pairs.begin(), pairs.begin() + static_cast<std::ptrdiff_t>(count),
            [](const Pair& a, const Pair& b) { return a.distance < b.distance; });
  std::array<bool, kMaxTracks> track_taken{};
  for (std::size_t k = 0; k < count; ++k) {
    const Pair& p = pairs[k];
    Cluster& cluster = clusters_[static_cast<std::size_t>(p.cluster)];
    if (track_taken[static_cast<std::size_t>(p.track)] || cluster.track >= 0) continue;
    track_taken[static_cast<std::size_t>(p.track)] = true;
    cluster.track = p.track;
  }
}

void ObstacleTracker::correct_and_manage() {
  const double r2 = settings_.measurement_noise * settings_.measurement_noise;
  const std::uint32_t window = settings_.confirm_window >= 32
                                   ? 0xffffffffu
                                   : (std::uint32_t{1} << settings_.confirm_window) - 1u;
  std::array<int, kMaxTracks> matched;
  matched.fill(-1);
  for (int c = 0; c < num_clusters_; ++c) {
    const int t = clusters_[static_cast<std::size_t>(c)].track;
    if (t >= 0) matched[static_cast<std::size_t>(t)] = c;
  }
  for (int i = 0; i < num_tracks_; ++i) {
    Track& t = tracks_[static_cast<std::size_t>(i)];
    Filter& f = filters_[static_cast<std::size_t>(i)];
    f.hits = (f.hits << 1) & window;
    ++t.age;
    const int c = matched[static_cast<std::size_t>(i)];
    if (c < 0) {
      ++t.misses;
      continue;
    }
    t.misses = 0;
    const Cluster& cluster = clusters_[static_cast<std::size_t>(c)];
    if (cluster.occluded) continue;  // alive, but a biased centre must not steer the velocity
    f.hits |= 1u;
    t.width = cluster.width;
    // Kalman update, position measured, same gain on both axes.
    const double s = f.pxx + r2;
    const double kx = f.pxx / s;
    const double kv = f.pxv / s;
    const double ex = cluster.x - t.x, ey = cluster.y - t.y;
    t.x += kx * ex;
    t.y += kx * ey;
    t.vx += kv * ex;
    t.vy += kv * ey;
    const double pvv = f.pvv - kv * f.pxv;
    f.pxx = (1.0 - kx) * f.pxx;
    f.pxv = (1.0 - kx) * f.pxv;
    f.pvv = pvv;
    if (std::popcount(f.hits) >= settings_.confirm_hits) t.confirmed = true;
  }

  // Deletion (order kept; cluster links renumbered).
  std::array<int, kMaxTracks> renumber;
  int kept = 0;
  for (int i = 0; i < num_tracks_; ++i) {
    const Track& t = tracks_[static_cast<std::size_t>(i)];
    const bool dead =
        t.misses > settings_.max_misses || (!t.confirmed && t.age >= settings_.confirm_window);
    renumber[static_cast<std::size_t>(i)] = dead ? -1 : kept;
    if (dead) continue;
    tracks_[static_cast<std::size_t>(kept)] = t;
    filters_[static_cast<std::size_t>(kept)] = filters_[static_cast<std::size_t>(i)];
    ++kept;
  }
  num_tracks_ = kept;
  for (int c = 0; c < num_clusters_; ++c) {
    int& link = clusters_[static_cast<std::size_t>(c)].track;
    if (link >= 0) link = renumber[static_cast<std::size_t>(link)];
  }

  // Births from unmatched clusters whose centre can be trusted.
  const double v0 = settings_.initial_speed_sigma;
  for (int c = 0; c < num_clusters_; ++c) {
    Cluster& cluster = clusters_[static_cast<std::size_t>(c)];
    if (cluster.track >= 0 || cluster.occluded) continue;
    if (num_tracks_ >= kMaxTracks) {
      ++stats_.dropped_births;
      continue;
    }
    Track& t = tracks_[static_cast<std::size_t>(num_tracks_)];
    t = Track{};
    t.id = next_id_++;
    if (next_id_ == 0) next_id_ = 1;
    t.x = cluster.x;
    t.y = cluster.y;
    t.width = cluster.width;
    t.age = 1;
    t.confirmed = settings_.confirm_hits <= 1;
    filters_[static_cast<std::size_t>(num_tracks_)] = {r2, 0.0, v0 * v0, 1u};
    cluster.track = num_tracks_++;
  }
  for (int i = 0; i < num_tracks_; ++i) {
    Track& t = tracks_[static_cast<std::size_t>(i)];
    t.speed_sigma = std::sqrt(std::max(filters_[static_cast<std::size_t>(i)].pvv, 0.0));
    stats_.confirmed += t.confirmed;
  }
}

RowVelocity ObstacleTracker::row_velocity(double x, double y, const Track& track) const {
  if (!track.confirmed || std::hypot(track.vx, track.vy) < settings_.min_speed) return {};
  const double c = std::cos(scan_yaw_), s = std::sin(scan_yaw_);
  const RowVelocity body{c * track.vx + s * track.vy, -s * track.vx + c * track.vy};
  if (static_cast<VelocityPolicy>(settings_.velocity_policy) == VelocityPolicy::Full) return body;
  // Approach only: keep the component along n = (robot - row) / |robot - row| if positive.
  const double d = std::hypot(x, y);
  if (!(d > 1e-9)) return {};
  const double nx = -x / d, ny = -y / d;
  const double closing = nx * body.vx + ny * body.vy;
  if (closing <= 0.0) return {};
  return {closing * nx, closing * ny};
}

void ObstacleTracker::annotate(ObstacleSet& rows, std::span<const int> row_beams) const {
  const int n = std::clamp(rows.size, 0, kMaxObstacles);
  for (int i = 0; i < n; ++i) {
    Obstacle& o = rows.items[static_cast<std::size_t>(i)];
    o.vx = 0.0;
    o.vy = 0.0;
    o.person = false;
    if (static_cast<std::size_t>(i) >= row_beams.size()) continue;
    const int beam = row_beams[static_cast<std::size_t>(i)];
    for (const Cluster& c : clusters()) {
      if (beam < c.first_beam || beam > c.last_beam || c.track < 0) continue;
      const Track& track = tracks_[static_cast<std::size_t>(c.track)];
      const RowVelocity v = row_velocity(o.x, o.y, track);
      // A person: a confirmed track moving now (a post with a spurious velocity once must not
      // keep the larger clearance for good).
      o.person = track.confirmed && std::hypot(track.vx, track.vy) >= settings_.min_speed;
      o.vx = v.vx;
      o.vy = v.vy;
      break;
    }
  }
}

Pose2 extrapolate_pose(const Pose2& pose, const Twist2& velocity, double dt) {
  const double dyaw = velocity.omega * dt;
  if (std::abs(dyaw) < 1e-9) {
    return {pose.x + velocity.v * dt * std::cos(pose.yaw),
            pose.y + velocity.v * dt * std::sin(pose.yaw), pose.yaw};
  }
  const double radius = velocity.v / velocity.omega;
  return {pose.x + radius * (std::sin(pose.yaw + dyaw) - std::sin(pose.yaw)),
          pose.y - radius * (std::cos(pose.yaw + dyaw) - std::cos(pose.yaw)),
          wrap_angle(pose.yaw + dyaw)};
}

}  // namespace safenav::controller
