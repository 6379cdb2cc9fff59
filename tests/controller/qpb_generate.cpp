// The project's qp-bench set (docs/qp-solver.md, "The qp-bench set"): the controller's own QPs,
// taken from Controller::step along simulated closed-loop runs among N = 1, 4, 16, 32 circular
// obstacles, written in the QPB1 format of qpb_reader.hpp.
//
//   qpb_generate --problems DIR   writes DIR/<name>.problems.qpb (no reference yet: u_ref = 0,
//                                 f_ref = NaN); deterministic: same bytes on every run
//   qpb_generate --certify DIR    checks every reference in DIR/<name>.qpb (written by
//                                 qpb_reference.py with python3-cvxopt) with the independent
//                                 KKT checker, and that its problems are the generated ones
//
// The robot sees the N circles themselves (not laser sectors), so every QP of a file has the
// same N: rows = 2 CLF rows + N zeroing rows + one reciprocal row per obstacle with h > 0.
// The QPB1 format has one linear cost per file and the avoid mode's cost differs (speed
// reward), so each N gives two files: go-to-target steps and avoid steps. traj_start marks
// where the controller itself dropped its warm start: a new run, a mode switch, or a step
// without an optimal QP.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "controller/controller.hpp"
#include "controller/tools/sim_world.hpp"
#include "controller/unicycle_model.hpp"
#include "tests/controller/qp_kkt.hpp"
#include "tests/controller/qpb_reader.hpp"
#include "tests/controller/qpb_set.hpp"

namespace safenav::controller::testing {
namespace {

struct Record {
  QpProblem problem;
  bool trajectory_start{false};
};

bool same_cost_as(const QpProblem& a, const QpProblem& b) {
  if (a.num_variables != b.num_variables) return false;
  for (int i = 0; i < a.num_variables; ++i) {
    if (a.hessian_diagonal[i] != b.hessian_diagonal[i] || a.linear_cost[i] != b.linear_cost[i])
      return false;
  }
  return true;
}

/// Where an episode starts: somewhere along the way, already moving (the runs are short, and
/// a robot always starting at rest would give mostly acceleration steps).
struct Start {
  Pose2 pose;
  Twist2 velocity;
};

/// Episode `index` of the set for N obstacles: a goal 6-9 m ahead of the origin, a start along
/// the way, the N circles scattered over a band around it (wider for larger N, so that it
/// stays passable).
sim::Episode make_episode(int n, int index, Start& start) {
  std::mt19937_64 rng(kQpbSeed + 1000u * static_cast<std::uint64_t>(n) +
                      static_cast<std::uint64_t>(index));
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  auto uniform = [&](double lo, double hi) { return lo + (hi - lo) * unit(rng); };
  sim::Episode ep;
  ep.params.z_safe = uniform(0.1, 0.3);
  ep.goal = {uniform(6.0, 9.0), uniform(-1.5, 1.5), uniform(-std::numbers::pi, std::numbers::pi)};
  ep.start = {uniform(0.0, ep.goal.x - 3.0), uniform(-1.0, 1.0), uniform(-0.8, 0.8)};
  start = {ep.start, {uniform(0.0, 0.6), uniform(-0.5, 0.5)}};
  const double band = 1.5 + 0.25 * n;
  const double keep_out = ep.params.robot_radius + ep.params.z_safe + ep.params.safety_margin + 0.2;
  while (static_cast<int>(ep.circles.size()) < n) {
    const sim::Circle c{uniform(-1.0, ep.goal.x + 1.0), uniform(-band, band), uniform(0.1, 0.3),
                        0.0, 0.0};
    if (std::hypot(c.x - ep.start.x, c.y - ep.start.y) - c.radius < keep_out) continue;
    if (std::hypot(c.x - ep.goal.x, c.y - ep.goal.y) - c.radius < keep_out) continue;
    ep.circles.push_back(c);
  }
  return ep;
}

/// Runs one episode for at most kQpbStepsPerEpisode control steps; appends each step's QP to
/// the file of its mode (0 go-to-target, 1 avoid) while that file is short of `wanted`.
void run_episode(const sim::Episode& ep, const Start& start, std::size_t wanted,
                 std::vector<Record> (&files)[2]) {
  const ControllerParams& p = ep.params;
  Controller controller(p);
  UnicycleModel base(p.limits(), start.pose, start.velocity);
  int previous_file = -1;  // file of the previous step's QP, -1 if it had none
  for (int k = 0; k < kQpbStepsPerEpisode; ++k) {
    ControlInput in;
    in.pose = base.pose();
    in.velocity = base.velocity();
    in.goal = ep.goal;
    const double c = std::cos(in.pose.yaw), s = std::sin(in.pose.yaw);
    for (const sim::Circle& circle : ep.circles) {
      const double dx = circle.x - in.pose.x, dy = circle.y - in.pose.y;
      in.obstacles.push({c * dx + s * dy, -s * dx + c * dy, circle.radius, 0.0, 0.0});
    }
    const ControlOutput out = controller.step(in);
    if (out.qp_status == QpStatus::Optimal) {
      const int file = out.mode == SteeringMode::GoToTarget ? 0 : 1;
      const QpProblem& qp = controller.last_problem();
      // QPB1 holds one cost per file. The mode's cost is not the only one the controller uses
      // (the deadlock rule and the recovery out of the safe set weight speed differently), so a
      // step whose cost is not its file's is left out, and the warm-start chain breaks there.
      const bool same_cost = files[file].empty() || same_cost_as(qp, files[file].front().problem);
      if (same_cost && files[file].size() < wanted) {
        files[file].push_back({qp, previous_file != file});
      }
      previous_file = same_cost ? file : -1;
    } else {
      previous_file = -1;
    }
    if (out.status == ControlStatus::GoalReached) break;
    base.step(out.command, p.control_period);
  }
}

template <typename T>
void put(std::ofstream& out, T value) {
  out.write(reinterpret_cast<const char*>(&value), sizeof(T));
}

/// QPB1 (little-endian, as the reader expects; every supported target is little-endian).
void write_qpb(const std::string& path, int n, const std::vector<Record>& records) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw std::runtime_error(path + ": cannot write");
  const QpProblem& first = records.front().problem;
  const int nv = first.num_variables;
  out.write("QPB1", 4);
  put<std::int32_t>(out, n);
  put<std::int32_t>(out, static_cast<std::int32_t>(records.size()));
  put<std::int32_t>(out, nv);
  for (int i = 0; i < nv; ++i) put(out, first.hessian_diagonal[i]);
  for (int i = 0; i < nv; ++i) put(out, first.linear_cost[i]);
  for (const Record& r : records) {
    const QpProblem& p = r.problem;
    // One cost per file: a step whose cost differs would be written with the wrong one.
    for (int i = 0; i < nv; ++i) {
      if (p.hessian_diagonal[i] != first.hessian_diagonal[i] ||
          p.linear_cost[i] != first.linear_cost[i]) {
        throw std::runtime_error(path + ": the cost changes within the file");
      }
    }
    put<std::int32_t>(out, p.num_rows);
    put<std::int32_t>(out, r.trajectory_start ? 1 : 0);
    for (int i = 0; i < nv; ++i) put(out, p.lower_bound[i]);
    for (int i = 0; i < nv; ++i) put(out, p.upper_bound[i]);
    for (int j = 0; j < p.num_rows; ++j) {
      for (int i = 0; i < nv; ++i) put(out, p.A(j, i));
    }
    for (int j = 0; j < p.num_rows; ++j) put(out, p.b[j]);
    for (int i = 0; i < nv; ++i) put(out, 0.0);          // u_ref: qpb_reference.py
    put(out, std::numeric_limits<double>::quiet_NaN());  // f_ref
  }
  if (!out) throw std::runtime_error(path + ": write failed");
}

int generate(const std::string& dir) {
  for (const int n : kQpbObstacleCounts) {
    std::vector<Record> files[2];
    const std::size_t wanted[2] = {kQpbGoToTargetInstances, kQpbAvoidInstances};
    int episode = 0;
    while (files[0].size() < wanted[0] || files[1].size() < wanted[1]) {
      if (episode == kQpbMaxEpisodes) {
        std::fprintf(stderr, "N = %d: %d episodes gave only %zu + %zu instances\n", n, episode,
                     files[0].size(), files[1].size());
        return 1;
      }
      Start start;
      const sim::Episode ep = make_episode(n, episode++, start);
      run_episode(ep, start, std::max(wanted[0], wanted[1]), files);
    }
    files[0].resize(wanted[0]);
    files[1].resize(wanted[1]);
    for (int f = 0; f < 2; ++f) {
      write_qpb(dir + "/" + qpb_file_name(f == 1, n) + ".problems.qpb", n, files[f]);
    }
    std::printf("N = %2d: %zu go-to-target + %zu avoid instances from %d episodes\n", n,
                files[0].size(), files[1].size(), episode);
  }
  return 0;
}

bool same_problem(const QpProblem& a, const QpProblem& b) {
  if (a.num_variables != b.num_variables || a.num_rows != b.num_rows) return false;
  const int nv = a.num_variables;
  return a.hessian_diagonal.head(nv) == b.hessian_diagonal.head(nv) &&
         a.linear_cost.head(nv) == b.linear_cost.head(nv) &&
         a.lower_bound.head(nv) == b.lower_bound.head(nv) &&
         a.upper_bound.head(nv) == b.upper_bound.head(nv) &&
         a.A.topLeftCorner(a.num_rows, nv) == b.A.topLeftCorner(b.num_rows, nv) &&
         a.b.head(a.num_rows) == b.b.head(b.num_rows);
}

int certify(const std::string& dir) {
  int bad = 0;
  for (const int n : kQpbObstacleCounts) {
    for (const bool avoid : {false, true}) {
      const std::string base = dir + "/" + qpb_file_name(avoid, n);
      const QpbFile problems = load_qpb(base + ".problems.qpb");
      const QpbFile solved = load_qpb(base + ".qpb");
      if (solved.instances.size() != problems.instances.size()) {
        std::fprintf(stderr, "%s.qpb: %zu instances, %zu generated\n", base.c_str(),
                     solved.instances.size(), problems.instances.size());
        ++bad;
        continue;
      }
      double worst_kkt = 0.0, worst_objective = 0.0;
      for (std::size_t k = 0; k < solved.instances.size(); ++k) {
        const QpbInstance& inst = solved.instances[k];
        const QpProblem& p = inst.problem;
        const int nv = p.num_variables;
        const KktReport report = check_kkt(p, inst.reference_x);
        const double kkt = report.max();
        const QpVector& x = inst.reference_x;
        const double objective =
            0.5 * x.head(nv).dot(p.hessian_diagonal.head(nv).cwiseProduct(x.head(nv))) +
            p.linear_cost.head(nv).dot(x.head(nv));
        const double dobj = std::abs(objective - inst.reference_objective) /
                            std::max(1.0, std::abs(inst.reference_objective));
        worst_kkt = std::max(worst_kkt, kkt);
        worst_objective = std::max(worst_objective, dobj);
        const bool same = same_problem(p, problems.instances[k].problem) &&
                          inst.trajectory_start == problems.instances[k].trajectory_start;
        if (!(kkt <= kQpbKktTolerance) || !(dobj <= 1e-12) || !same) {
          if (++bad <= 10) {
            std::fprintf(stderr,
                         "%s.qpb instance %zu: KKT %.3g (primal %.3g, stationarity %.3g, "
                         "complementarity %.3g), objective %.3g%s\n",
                         base.c_str(), k, kkt, report.primal_violation, report.stationarity,
                         report.complementarity, dobj, same ? "" : ", problem differs");
          }
        }
      }
      std::printf("%s.qpb: %zu references, max KKT residual %.3g, max objective error %.3g\n",
                  base.c_str(), solved.instances.size(), worst_kkt, worst_objective);
    }
  }
  if (bad > 0) std::fprintf(stderr, "%d references not certified\n", bad);
  return bad == 0 ? 0 : 1;
}

}  // namespace
}  // namespace safenav::controller::testing

int main(int argc, char** argv) {
  using namespace safenav::controller::testing;
  if (argc == 3 && std::strcmp(argv[1], "--problems") == 0) return generate(argv[2]);
  if (argc == 3 && std::strcmp(argv[1], "--certify") == 0) return certify(argv[2]);
  std::fprintf(stderr, "usage: %s --problems DIR | --certify DIR\n", argv[0]);
  return 2;
}
