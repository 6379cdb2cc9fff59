// RoadmapPlanner construction: free-space analysis and the OMPL PRM roadmap build.

#include "maps/roadmap_planner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/planners/prm/PRM.h>
#include <ompl/util/Console.h>

#include "maps/roadmap_impl.hpp"

namespace safenav::maps {

namespace ob = ompl::base;
namespace og = ompl::geometric;

const char* to_string(PlanStatus status) {
  switch (status) {
    case PlanStatus::Exact:
      return "Exact";
    case PlanStatus::Timeout:
      return "Timeout";
    case PlanStatus::InvalidStart:
      return "InvalidStart";
    case PlanStatus::InvalidGoal:
      return "InvalidGoal";
    case PlanStatus::Unreachable:
      return "Unreachable";
    case PlanStatus::Cancelled:
      return "Cancelled";
    case PlanStatus::NotFound:
      return "NotFound";
  }
  return "?";
}

void PlannerConfig::validate() const {
  auto check = [](bool ok, const char* field, double value, const char* unit, const char* rule) {
    if (!ok) {
      std::ostringstream m;
      m << field << " = " << value << unit << " is invalid: " << rule;
      throw std::invalid_argument(m.str());
    }
  };
  check(std::isfinite(robot_radius) && robot_radius >= 0.0, "robot_radius", robot_radius, " m",
        "must be finite and >= 0");
  check(std::isfinite(z_safe) && z_safe >= 0.0, "z_safe", z_safe, " m", "must be finite and >= 0");
  check(std::isfinite(margin) && margin >= 0.0, "margin", margin, " m", "must be finite and >= 0");
  check(milestones >= 1 && milestones <= 10'000'000, "milestones", milestones, "",
        "must be in 1..10000000");
  check(std::isfinite(build_time_limit) && build_time_limit > 0.0, "build_time_limit",
        build_time_limit, " s", "must be finite and > 0");
  check(std::isfinite(query_time_limit) && query_time_limit > 0.0, "query_time_limit",
        query_time_limit, " s", "must be finite and > 0");
  check(std::isfinite(preferred_clearance) && preferred_clearance >= 0.0, "preferred_clearance",
        preferred_clearance, " m", "must be finite and >= 0");
  check(max_waypoints >= 2 && max_waypoints <= 100'000, "max_waypoints", max_waypoints, "",
        "must be in 2..100000");
  check(grid_search_cells >= 0 && grid_search_cells <= 400'000'000, "grid_search_cells",
        grid_search_cells, " cells", "must be in 0..400000000 (0 = no bound)");
}

void MilestoneIndex::build(const std::vector<Point2>& points, double bucket_size) {
  points_ = &points;
  size_ = bucket_size;
  if (points.empty()) {
    nx_ = ny_ = 0;
    return;
  }
  double x1 = points[0].x, y1 = points[0].y;
  x0_ = x1;
  y0_ = y1;
  for (const Point2& p : points) {
    x0_ = std::min(x0_, p.x);
    y0_ = std::min(y0_, p.y);
    x1 = std::max(x1, p.x);
    y1 = std::max(y1, p.y);
  }
  nx_ = static_cast<int>((x1 - x0_) / size_) + 1;
  ny_ = static_cast<int>((y1 - y0_) / size_) + 1;
  const std::size_t buckets = static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_);
  start_.assign(buckets + 1, 0);
  auto bucket_of = [this](const Point2& p) {
    const int bx = std::clamp(static_cast<int>((p.x - x0_) / size_), 0, nx_ - 1);
    const int by = std::clamp(static_cast<int>((p.y - y0_) / size_), 0, ny_ - 1);
    return static_cast<std::size_t>(by) * static_cast<std::size_t>(nx_) +
           static_cast<std::size_t>(bx);
  };
  for (const Point2& p : points) ++start_[bucket_of(p) + 1];
  for (std::size_t b = 0; b < buckets; ++b) start_[b + 1] += start_[b];
  ids_.resize(points.size());
  std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);
  for (std::uint32_t i = 0; i < points.size(); ++i) ids_[fill[bucket_of(points[i])]++] = i;
}

void MilestoneIndex::nearest(Point2 q, std::size_t k,
                             std::vector<std::pair<double, std::uint32_t>>* out) const {
  out->clear();
  if (nx_ == 0 || k == 0) return;
  const int bx = std::clamp(static_cast<int>(std::floor((q.x - x0_) / size_)), 0, nx_ - 1);
  const int by = std::clamp(static_cast<int>(std::floor((q.y - y0_) / size_)), 0, ny_ - 1);
  // Distance from q to the outside of its bucket ring r is at least this much.
  const double qx = q.x - x0_ - bx * size_;
  const double qy = q.y - y0_ - by * size_;
  const double inner = std::min({qx, qy, size_ - qx, size_ - qy, size_});
  const int max_ring = std::max({bx, nx_ - 1 - bx, by, ny_ - 1 - by});
  for (int r = 0; r <= max_ring; ++r) {
    for (int y = by - r; y <= by + r; ++y) {
      if (y < 0 || y >= ny_) continue;
      const bool edge_row = y == by - r || y == by + r;
      for (int x = bx - r; x <= bx + r; x += (edge_row ? 1 : 2 * r)) {
        if (x >= 0 && x < nx_) {
          const std::size_t b = static_cast<std::size_t>(y) * static_cast<std::size_t>(nx_) +
                                static_cast<std::size_t>(x);
          for (std::uint32_t j = start_[b]; j < start_[b + 1]; ++j) {
            const Point2& p = (*points_)[ids_[j]];
            const double dx = p.x - q.x, dy = p.y - q.y;
            out->emplace_back(std::sqrt(dx * dx + dy * dy), ids_[j]);
          }
        }
        if (r == 0) break;
      }
    }
    if (out->size() >= k) {
      std::nth_element(out->begin(), out->begin() + static_cast<std::ptrdiff_t>(k - 1), out->end());
      // Every milestone not yet seen is at least inner + r * size_ away.
      if ((*out)[k - 1].first <= std::max(0.0, inner) + r * size_) break;
    }
  }
  std::sort(out->begin(), out->end());
  if (out->size() > k) out->resize(k);
}

void RoadmapPlanner::Impl::build(std::stop_token stop) {
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  space = std::make_unique<FreeSpace>(clearance, config.required_clearance());
  query_si = make_space_information(*space, false, config.seed);
  report = BuildReport{};

  if (space->valid_cells() > 0 && !stop.stop_requested()) {
    ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
    const bool lazy = config.algorithm == PlannerAlgorithm::LazyPRM;
    const ob::SpaceInformationPtr build_si =
        lazy ? make_space_information(*space, true, config.seed) : query_si;
    og::PRM prm(build_si, config.algorithm == PlannerAlgorithm::PRMstar);
    auto pdef = std::make_shared<ob::ProblemDefinition>(build_si);
    pdef->setOptimizationObjective(std::make_shared<ob::PathLengthOptimizationObjective>(build_si));
    prm.setProblemDefinition(pdef);
    prm.setup();
    const auto target = static_cast<unsigned long>(config.milestones);
    const auto deadline = t0 + std::chrono::duration_cast<clock::duration>(
                                   std::chrono::duration<double>(config.build_time_limit));
    bool timed_out = false;
    // The bridge from std::stop_token (and the size target and deadline) to OMPL.
    const ob::PlannerTerminationCondition ptc([&] {
      if (prm.milestoneCount() >= target || stop.stop_requested()) return true;
      timed_out = clock::now() > deadline;
      return timed_out;
    });
    prm.growRoadmap(ptc);

    const og::PRM::Graph& g = prm.getRoadmap();
    const auto state_of = boost::get(og::PRM::vertex_state_t(), g);
    const std::size_t n = boost::num_vertices(g);
    vertices.resize(n);
    for (std::size_t v = 0; v < n; ++v) {
      const auto* s = state_of[v]->as<ob::RealVectorStateSpace::StateType>();
      vertices[v] = {s->values[0], s->values[1]};
    }
    std::vector<std::pair<std::uint32_t, std::uint32_t>> edge_list;
    for (auto [it, end] = boost::edges(g); it != end; ++it) {
      const auto a = static_cast<std::uint32_t>(boost::source(*it, g));
      const auto b = static_cast<std::uint32_t>(boost::target(*it, g));
      if (a != b) edge_list.emplace_back(std::min(a, b), std::max(a, b));
    }
    // Buckets about two milestone spacings wide: a k-nearest query reads a handful of them.
    const double area = static_cast<double>(space->valid_cells()) * clearance->frame().resolution *
                        clearance->frame().resolution;
    index.build(vertices, std::max(2.0 * std::sqrt(area / std::max<std::size_t>(n, 1)),
                                   clearance->frame().resolution));
    // LazyPRM: the valid pieces of its unchecked roadmap (a fraction of the edges checked), so
    // that the repair joins them as it does PRM's; the other edges stay for queries to check.
    std::vector<std::uint8_t> known(edge_list.size(), lazy ? kEdgeUnchecked : kEdgeValid);
    std::vector<std::pair<std::uint32_t, std::uint32_t>> forest;
    if (lazy && !stop.stop_requested()) {
      PieceCheck pieces = check_roadmap_pieces(*space, vertices, edge_list);
      known = std::move(pieces.state);
      forest = std::move(pieces.forest);
      report.build_checked_edges = pieces.checked;
    }
    std::vector<std::pair<std::uint32_t, std::uint32_t>>& valid_edges = lazy ? forest : edge_list;
    const std::size_t before_repair = valid_edges.size();
    const RepairResult repair =
        connect_roadmap_pieces(*space, &vertices, index, !stop.stop_requested(), &valid_edges);
    if (lazy) {
      edge_list.insert(edge_list.end(), forest.begin() + static_cast<std::ptrdiff_t>(before_repair),
                       forest.end());
    }
    known.resize(edge_list.size(), kEdgeValid);  // the repair's edges (all of PRM's) are checked
    // LazyPRM: a look at seven cells of each unchecked edge (a few ms for the whole roadmap) finds
    // most of the invalid ones, which then leave the search adjacency instead of costing queries
    // a skip each or a full check. Same answers: each of these cells is on the segment.
    if (lazy) {
      for (std::size_t e = 0; e < edge_list.size(); ++e) {
        if (known[e] != kEdgeUnchecked) continue;
        if (!edge_samples_valid(*space, vertices[edge_list[e].first],
                                vertices[edge_list[e].second])) {
          known[e] = kEdgeInvalid;
          ++report.build_sampled_invalid;
        }
      }
    }
    if (vertices.size() != n) {  // grid links added milestones
      index.build(vertices, std::max(2.0 * std::sqrt(area / static_cast<double>(n)),
                                     clearance->frame().resolution));
    }
    report.repair_edges = repair.edges_added;
    report.split_regions = repair.split_regions;
    report.grid_links = repair.grid_links;
    // Sorted and without duplicates, keeping what is known of each edge. (A repair edge joins two
    // pieces, so it never repeats an OMPL edge: an unchecked one lies within a piece, a checked
    // one was invalid or made its ends one piece; the merge is only a guard.)
    if (lazy) {
      // (a, b, kEdgeInvalid - state) sorted: of a repeated pair, a learnt state comes first.
      std::vector<std::tuple<std::uint32_t, std::uint32_t, std::uint8_t>> records(edge_list.size());
      for (std::size_t e = 0; e < edge_list.size(); ++e) {
        records[e] = {edge_list[e].first, edge_list[e].second,
                      static_cast<std::uint8_t>(kEdgeInvalid - known[e])};
      }
      std::sort(records.begin(), records.end());
      edge_list.clear();
      known.clear();
      for (const auto& [a, b, inverted] : records) {
        if (!edge_list.empty() && edge_list.back() == std::pair{a, b}) continue;
        edge_list.emplace_back(a, b);
        known.push_back(static_cast<std::uint8_t>(kEdgeInvalid - inverted));
      }
    } else {
      std::sort(edge_list.begin(), edge_list.end());
      edge_list.erase(std::unique(edge_list.begin(), edge_list.end()), edge_list.end());
      known.assign(edge_list.size(), kEdgeValid);
    }
    edge_count = edge_list.size();
    const std::size_t nv = vertices.size();
    offsets.assign(nv + 1, 0);
    std::size_t searched = 0;  // edges in the adjacency: all but those known invalid
    for (std::size_t e = 0; e < edge_count; ++e) {
      if (known[e] == kEdgeInvalid) continue;
      ++offsets[edge_list[e].first + 1];
      ++offsets[edge_list[e].second + 1];
      ++searched;
    }
    for (std::size_t v = 0; v < nv; ++v) offsets[v + 1] += offsets[v];
    targets.resize(2 * searched);
    lengths.resize(2 * searched);
    edge_ids.resize(2 * searched);
    std::vector<std::uint32_t> fill(offsets.begin(), offsets.end() - 1);
    for (std::uint32_t e = 0; e < edge_count; ++e) {
      if (known[e] == kEdgeInvalid) continue;
      const auto [a, b] = edge_list[e];
      const auto len = static_cast<float>(
          std::hypot(vertices[a].x - vertices[b].x, vertices[a].y - vertices[b].y));
      for (const auto& [from, to] : {std::pair{a, b}, std::pair{b, a}}) {
        const std::uint32_t slot = fill[from]++;
        targets[slot] = to;
        lengths[slot] = len;
        edge_ids[slot] = e;
      }
    }
    for (std::uint32_t v = 0; v < nv; ++v) {
      int col = 0, row = 0;
      if (clearance->frame().world_to_cell(vertices[v].x, vertices[v].y, &col, &row)) {
        milestone_cells.emplace_back(clearance->frame().index(col, row), v);
      }
    }
    std::sort(milestone_cells.begin(), milestone_cells.end());
    edge_ends = std::move(edge_list);
    edge_state = std::make_unique<std::atomic<std::uint8_t>[]>(edge_count);
    for (std::size_t e = 0; e < edge_count; ++e) {
      edge_state[e].store(known[e], std::memory_order_relaxed);
      report.unchecked_edges += known[e] == kEdgeUnchecked;
    }
    if (stop.stop_requested()) {
      report.status = PlanStatus::Cancelled;
    } else if (timed_out && n < target) {
      report.status = PlanStatus::Timeout;
    }
  } else if (stop.stop_requested()) {
    report.status = PlanStatus::Cancelled;
  }
  report.milestones = vertices.size();
  report.edges = edge_count;
  report.build_time_s = std::chrono::duration<double>(clock::now() - t0).count();
  std::ostringstream m;
  switch (report.status) {
    case PlanStatus::Cancelled:
      m << "roadmap build cancelled after " << report.milestones << " milestones";
      break;
    case PlanStatus::Timeout:
      m << "roadmap build hit build_time_limit = " << config.build_time_limit << " s with "
        << report.milestones << " of " << config.milestones << " milestones";
      break;
    default:
      if (space->valid_cells() == 0) {
        m << "no free space keeps the required clearance of " << config.required_clearance()
          << " m (robot_radius + z_safe + margin) anywhere on the map";
      } else {
        m << "roadmap built: " << report.milestones << " milestones, " << report.edges << " edges ("
          << report.repair_edges << " joining pieces, " << report.grid_links
          << " of them along grid routes) in " << report.build_time_s << " s";
        if (config.algorithm == PlannerAlgorithm::LazyPRM) {
          m << "; " << report.build_checked_edges << " edges checked to find its pieces, "
            << report.build_sampled_invalid << " found invalid at a glance, "
            << report.unchecked_edges << " left for queries to check";
        }
        if (report.split_regions > 0) {
          m << "; " << report.split_regions
            << " free region(s) still in several roadmap pieces (queries between them use the "
               "grid search)";
        }
      }
  }
  report.message = m.str();
}

RoadmapPlanner::RoadmapPlanner(const OccupancyMap& map, PlannerConfig config, std::stop_token stop)
    : RoadmapPlanner((config.validate(), std::make_shared<const ClearanceMap>(map)), config,
                     std::move(stop)) {}

RoadmapPlanner::RoadmapPlanner(std::shared_ptr<const ClearanceMap> clearance, PlannerConfig config,
                               std::stop_token stop)
    : impl_(std::make_unique<Impl>()) {
  config.validate();
  if (!clearance) throw std::invalid_argument("RoadmapPlanner: clearance map is null");
  impl_->config = config;
  impl_->clearance = std::move(clearance);
  impl_->build(std::move(stop));
}

RoadmapPlanner::~RoadmapPlanner() = default;
RoadmapPlanner::RoadmapPlanner(RoadmapPlanner&&) noexcept = default;
RoadmapPlanner& RoadmapPlanner::operator=(RoadmapPlanner&&) noexcept = default;

PlanResult RoadmapPlanner::plan(Pose2 start, Pose2 goal, std::stop_token stop) const {
  return impl_->plan(start, goal, AvoidZone{}, std::move(stop));
}

PlanResult RoadmapPlanner::plan(Pose2 start, Pose2 goal, const AvoidZone& avoid,
                                std::stop_token stop) const {
  return impl_->plan(start, goal, avoid, std::move(stop));
}

const BuildReport& RoadmapPlanner::build_report() const { return impl_->report; }
const PlannerConfig& RoadmapPlanner::config() const { return impl_->config; }
bool RoadmapPlanner::is_valid(double x, double y) const { return impl_->space->valid_point(x, y); }
bool RoadmapPlanner::is_valid_segment(Point2 a, Point2 b) const {
  return impl_->space->valid_segment(a, b);
}
std::vector<Point2> RoadmapPlanner::milestones() const { return impl_->vertices; }

std::vector<RoadmapEdge> RoadmapPlanner::edges() const {
  const Impl& m = *impl_;
  std::vector<RoadmapEdge> out(m.edge_count);
  for (std::size_t i = 0; i < m.edge_count; ++i) {
    RoadmapEdge& e = out[i];
    e.a = m.vertices[m.edge_ends[i].first];
    e.b = m.vertices[m.edge_ends[i].second];
    switch (m.edge_state[i].load(std::memory_order_relaxed)) {
      case kEdgeValid:
        e.validity = EdgeValidity::Valid;
        break;
      case kEdgeInvalid:
        e.validity = EdgeValidity::Invalid;
        break;
      default:
        e.validity = EdgeValidity::Unchecked;
    }
  }
  return out;
}

}  // namespace safenav::maps
