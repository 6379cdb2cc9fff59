// The independent KKT checker of qp_kkt.hpp (tests only).

#include "tests/controller/qp_kkt.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <vector>

namespace safenav::controller::testing {

Eigen::VectorXd nnls(const Eigen::MatrixXd& C, const Eigen::VectorXd& d) {
  const int k = static_cast<int>(C.cols());
  Eigen::VectorXd l = Eigen::VectorXd::Zero(k);
  std::vector<bool> passive(static_cast<std::size_t>(k), false);
  const double tol = 1e-14 * std::max(1.0, C.cwiseAbs().maxCoeff() * d.cwiseAbs().maxCoeff());
  for (int outer = 0; outer < 3 * k + 10; ++outer) {
    const Eigen::VectorXd w = C.transpose() * (d - C * l);
    int best = -1;
    for (int j = 0; j < k; ++j) {
      if (!passive[j] && w[j] > tol && (best < 0 || w[j] > w[best])) best = j;
    }
    if (best < 0) break;
    passive[best] = true;
    for (int inner = 0; inner < 3 * k + 10; ++inner) {
      std::vector<int> idx;
      for (int j = 0; j < k; ++j) {
        if (passive[j]) idx.push_back(j);
      }
      Eigen::MatrixXd Cp(C.rows(), static_cast<int>(idx.size()));
      for (std::size_t c = 0; c < idx.size(); ++c) Cp.col(static_cast<int>(c)) = C.col(idx[c]);
      const Eigen::VectorXd sp = Cp.completeOrthogonalDecomposition().solve(d);
      Eigen::VectorXd s = Eigen::VectorXd::Zero(k);
      for (std::size_t c = 0; c < idx.size(); ++c) s[idx[c]] = sp[static_cast<int>(c)];
      bool all_positive = true;
      double alpha = 1.0;
      for (int j : idx) {
        if (s[j] <= 0.0) {
          all_positive = false;
          alpha = std::min(alpha, l[j] / (l[j] - s[j]));
        }
      }
      if (all_positive) {
        l = s;
        break;
      }
      l += alpha * (s - l);
      for (int j : idx) {
        if (l[j] <= 1e-300) {
          passive[j] = false;
          l[j] = 0.0;
        }
      }
    }
  }
  return l;
}

KktReport check_kkt(const QpProblem& p, const QpVector& x, double active_threshold) {
  const int n = p.num_variables;
  KktReport report;
  std::vector<Eigen::VectorXd> normals;
  std::vector<double> slacks;
  for (int j = 0; j < p.num_rows; ++j) {
    const Eigen::VectorXd a = p.A.row(j).head(n).transpose();
    const double norm = a.norm();
    if (norm == 0.0) continue;
    const double slack = (p.b[j] - a.dot(x.head(n))) / norm;
    report.primal_violation = std::max(report.primal_violation, -slack);
    if (slack <= active_threshold) {
      normals.push_back(a / norm);
      slacks.push_back(std::max(slack, 0.0));
    }
  }
  for (int i = 0; i < n; ++i) {
    const Eigen::VectorXd e = Eigen::VectorXd::Unit(n, i);
    if (p.lower_bound[i] > -kQpInfinity) {
      const double slack = x[i] - p.lower_bound[i];
      report.primal_violation = std::max(report.primal_violation, -slack);
      if (slack <= active_threshold * std::max(1.0, std::abs(p.lower_bound[i]))) {
        normals.push_back(-e);
        slacks.push_back(std::max(slack, 0.0));
      }
    }
    if (p.upper_bound[i] < kQpInfinity) {
      const double slack = p.upper_bound[i] - x[i];
      report.primal_violation = std::max(report.primal_violation, -slack);
      if (slack <= active_threshold * std::max(1.0, std::abs(p.upper_bound[i]))) {
        normals.push_back(e);
        slacks.push_back(std::max(slack, 0.0));
      }
    }
  }
  const Eigen::VectorXd h = p.hessian_diagonal.head(n);
  const Eigen::VectorXd gradient = h.cwiseProduct(x.head(n)) + p.linear_cost.head(n);
  Eigen::MatrixXd C(n, static_cast<int>(normals.size()));
  for (std::size_t c = 0; c < normals.size(); ++c) C.col(static_cast<int>(c)) = normals[c];
  const Eigen::VectorXd multipliers = normals.empty() ? Eigen::VectorXd() : nnls(C, -gradient);
  Eigen::VectorXd residual = gradient;
  if (!normals.empty()) residual += C * multipliers;
  const double scale = std::max({1.0, p.linear_cost.head(n).cwiseAbs().maxCoeff(),
                                 h.cwiseProduct(x.head(n)).cwiseAbs().maxCoeff()});
  report.stationarity = residual.cwiseAbs().maxCoeff() / scale;
  for (std::size_t c = 0; c < slacks.size(); ++c) {
    report.complementarity =
        std::max(report.complementarity, multipliers[static_cast<int>(c)] * slacks[c] / scale);
  }
  return report;
}

}  // namespace safenav::controller::testing
