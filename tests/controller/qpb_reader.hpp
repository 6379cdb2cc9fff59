#pragma once
// Reader for qp-bench ".qpb" files (QPB1): the project's set written by qpb_generate.cpp and
// qpb_reference.py (docs/qp-solver.md), the cvxopt oracle's files, or an external set of the same
// format. Shared by the tests and bench/bench_qp.cpp so the format is parsed in one place.
//
// QPB1, little-endian: char[4] "QPB1"; int32 N (obstacles), count, nv; float64 H[nv] (diagonal
// Hessian), F[nv]; then `count` times: int32 m, traj_start (0/1); float64 lbx[nv], ubx[nv],
// A[m * nv] (row-major), b[m], u_ref[nv] (reference optimum), f_ref (objective at u_ref).
// A bound of magnitude >= 1e20 means none.

#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

#include "controller/qp_solver.hpp"

namespace safenav::controller::testing {

/// One benchmark instance with its certified reference optimum.
struct QpbInstance {
  QpProblem problem;
  bool trajectory_start{false};  ///< first control step of a trajectory (warm start resets)
  QpVector reference_x{QpVector::Zero()};
  double reference_objective{0.0};
};

/// A whole .qpb file: all instances in their stored (trajectory) order.
struct QpbFile {
  int obstacles{0};
  std::vector<QpbInstance> instances;
};

namespace qpb_detail {

class Cursor {
 public:
  Cursor(const std::vector<char>& bytes, const std::string& path) : bytes_(bytes), path_(path) {}

  template <typename T>
  T read() {
    if (offset_ + sizeof(T) > bytes_.size()) {
      throw std::runtime_error(path_ + ": truncated at byte " + std::to_string(offset_) +
                               " (file has " + std::to_string(bytes_.size()) + " bytes)");
    }
    T value;
    std::memcpy(&value, bytes_.data() + offset_, sizeof(T));
    offset_ += sizeof(T);
    return value;
  }

  std::size_t offset() const { return offset_; }

 private:
  const std::vector<char>& bytes_;
  const std::string& path_;
  std::size_t offset_{0};
};

}  // namespace qpb_detail

/// Loads `path`; throws std::runtime_error naming the file and the offending field.
inline QpbFile load_qpb(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open");
  const std::vector<char> bytes((std::istreambuf_iterator<char>(in)),
                                std::istreambuf_iterator<char>());
  qpb_detail::Cursor cur(bytes, path);
  char magic[4];
  for (char& c : magic) c = cur.read<char>();
  if (std::memcmp(magic, "QPB1", 4) != 0) throw std::runtime_error(path + ": magic is not QPB1");
  QpbFile file;
  file.obstacles = cur.read<std::int32_t>();
  const std::int32_t count = cur.read<std::int32_t>();
  const std::int32_t nv = cur.read<std::int32_t>();
  if (nv < 1 || nv > kQpMaxVariables) {
    throw std::runtime_error(path + ": nv = " + std::to_string(nv) +
                             " is invalid: must be in [1, " + std::to_string(kQpMaxVariables) +
                             "]");
  }
  if (count < 0) throw std::runtime_error(path + ": count = " + std::to_string(count) + " < 0");
  QpVector h = QpVector::Ones();
  QpVector f = QpVector::Zero();
  for (int i = 0; i < nv; ++i) h[i] = cur.read<double>();
  for (int i = 0; i < nv; ++i) f[i] = cur.read<double>();
  file.instances.resize(static_cast<std::size_t>(count));
  for (auto& inst : file.instances) {
    const std::int32_t m = cur.read<std::int32_t>();
    if (m < 0 || m > kQpMaxRows) {
      throw std::runtime_error(path + ": m = " + std::to_string(m) + " at byte " +
                               std::to_string(cur.offset()) + " is invalid: must be in [0, " +
                               std::to_string(kQpMaxRows) + "]");
    }
    inst.trajectory_start = cur.read<std::int32_t>() != 0;
    QpProblem& p = inst.problem;
    p.num_variables = nv;
    p.num_rows = m;
    p.hessian_diagonal = h;
    p.linear_cost = f;
    for (int i = 0; i < nv; ++i) p.lower_bound[i] = cur.read<double>();
    for (int i = 0; i < nv; ++i) p.upper_bound[i] = cur.read<double>();
    for (int j = 0; j < m; ++j) {
      for (int i = 0; i < nv; ++i) p.A(j, i) = cur.read<double>();
    }
    for (int j = 0; j < m; ++j) p.b[j] = cur.read<double>();
    for (int i = 0; i < nv; ++i) inst.reference_x[i] = cur.read<double>();
    inst.reference_objective = cur.read<double>();
  }
  if (cur.offset() != bytes.size()) {
    throw std::runtime_error(path + ": " + std::to_string(bytes.size() - cur.offset()) +
                             " trailing bytes after " + std::to_string(count) + " instances");
  }
  return file;
}

}  // namespace safenav::controller::testing
