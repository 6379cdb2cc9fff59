#include "server/api/plot_history.hpp"

#include <cmath>
#include <cstdio>

namespace safenav::server {

namespace {
// Four significant digits are more than a plot shows and keep 12 minutes near 0.5 MB.
void append_number(std::string* out, double v, const char* format) {
  if (!std::isfinite(v)) {
    *out += "null";
    return;
  }
  char buf[32];
  std::snprintf(buf, sizeof buf, format, v);
  *out += buf;
}
}  // namespace

PlotHistory::PlotHistory() : ring_(kCapacity) {}

void PlotHistory::clear() {
  head_ = 0;
  size_ = 0;
  last_t_ = -1e300;
}

void PlotHistory::add(const TelemetryFrame& f) {
  if (!std::isfinite(f.t)) return;
  if (f.t < last_t_) clear();
  // (A little slack: frames come every 25 ms, and 4 of them should make one sample.)
  if (f.t - last_t_ < kPeriod - 1e-3) return;
  last_t_ = f.t;
  const Sample s{
      f.t,      f.velocity.v, f.command.v,  f.velocity.omega, f.command.omega, f.min_clearance,
      f.z_safe, f.V1,         f.qp_solve_us};
  if (size_ < kCapacity) {
    ring_[(head_ + size_) % kCapacity] = s;
    ++size_;
  } else {
    ring_[head_] = s;
    head_ = (head_ + 1) % kCapacity;
  }
}

std::string PlotHistory::to_json() const {
  struct Column {
    const char* name;
    double Sample::*field;
    const char* format;
  };
  static constexpr Column kColumns[] = {
      {"t", &Sample::t, "%.3f"},
      {"v", &Sample::v, "%.4g"},
      {"v_cmd", &Sample::v_cmd, "%.4g"},
      {"omega", &Sample::omega, "%.4g"},
      {"omega_cmd", &Sample::omega_cmd, "%.4g"},
      {"min_clearance", &Sample::min_clearance, "%.4g"},
      {"z_safe", &Sample::z_safe, "%.4g"},
      {"V1", &Sample::V1, "%.4g"},
      {"solve_us", &Sample::solve_us, "%.4g"},
  };
  std::string out;
  out.reserve(64 + size_ * 80);
  char head[64];
  std::snprintf(head, sizeof head, "{\"period\":%.3f,\"span\":%.0f,\"columns\":[", kPeriod, kSpan);
  out += head;
  for (std::size_t c = 0; c < std::size(kColumns); ++c) {
    if (c > 0) out += ',';
    out += '"';
    out += kColumns[c].name;
    out += '"';
  }
  out += ']';
  for (const Column& col : kColumns) {
    out += ",\"";
    out += col.name;
    out += "\":[";
    for (std::size_t i = 0; i < size_; ++i) {
      if (i > 0) out += ',';
      append_number(&out, ring_[(head_ + i) % kCapacity].*col.field, col.format);
    }
    out += ']';
  }
  out += '}';
  return out;
}

}  // namespace safenav::server
