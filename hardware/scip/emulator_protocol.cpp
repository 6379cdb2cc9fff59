#include "hardware/scip/emulator_protocol.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>

namespace safenav::hardware::scip {
namespace {

bool all_digits(std::string_view s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

int to_int(std::string_view s) {
  int v = 0;
  for (char c : s) v = v * 10 + (c - '0');
  return v;
}

bool tag_char_ok(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) || c == ' ' || c == '.' || c == '_' ||
         c == '+' || c == '@';
}

void put_line(std::string_view text, std::string& out) {
  out.append(text.data(), text.size());
  out.push_back(checksum(text));
  out.push_back('\n');
}

}  // namespace

EmulatorProtocol::EmulatorProtocol(EmulatedModel model, ScanSource source,
                                   std::uint32_t timer_offset_ms)
    : model_(std::move(model)),
      source_(std::move(source)),
      timer_offset_ms_(timer_offset_ms),
      scip2_(!model_.boots_in_scip11) {
  mm_.resize(static_cast<std::size_t>(model_.pp.amax) + 1);
  intensity_.resize(mm_.size());
}

std::uint32_t EmulatorProtocol::timer_ms(double t) const {
  const double ms = std::floor((t - timer_zero_) * 1000.0);
  const auto ticks = static_cast<std::uint64_t>(std::max(0.0, ms)) + timer_offset_ms_;
  return static_cast<std::uint32_t>(ticks % TimestampUnwrapper::kModulus);
}

void EmulatorProtocol::power_cycle(double t) {
  scip2_ = !model_.boots_in_scip11;
  laser_on_ = false;
  time_adjust_ = false;
  reboot_armed_ = false;
  bit_rate_ = 19200;
  stream_.reset();
  timer_zero_ = t;
  timer_offset_ms_ = 0;
}

void EmulatorProtocol::reply(std::string_view echo, std::string_view status,
                             std::string& out) const {
  out.append(echo.data(), echo.size());
  out.push_back('\n');
  put_line(status, out);
  out.push_back('\n');
}

void EmulatorProtocol::info_reply(std::string_view echo, const std::vector<std::string>& lines,
                                  std::string& out) const {
  out.append(echo.data(), echo.size());
  out += "\n00P\n";
  for (const std::string& l : lines) {
    out += l;
    out.push_back(';');
    out.push_back(checksum(l));  // the sum excludes the ';' (wiki scip_status_en)
    out.push_back('\n');
  }
  out.push_back('\n');
}

std::vector<std::string> EmulatorProtocol::ii_lines(double t) const {
  char time_hex[16];
  std::snprintf(time_hex, sizeof time_hex, "%06X", static_cast<unsigned>(timer_ms(t)));
  return {"MODL:" + model_.pp.model,
          std::string("LASR:") + (laser_on_ ? "ON" : "OFF"),
          "SCSP:Initial(" + std::to_string(model_.pp.scan_rpm) + "[rpm])",
          std::string("MESM:") + (time_adjust_ ? "Time adjust mode" : "Measuring by Normal Mode"),
          "SBPS:" + model_.bit_rate_text,
          std::string("TIME:") + time_hex,
          "STAT:Sensor works well."};
}

void EmulatorProtocol::on_line(std::string_view line, double t, std::string& out) {
  if (line.empty()) return;  // real sensors' answer is undocumented; clients discard it anyway
  if (!scip2_) {
    if (line == "SCIP2.0") {
      scip2_ = true;
      out += "SCIP2.0\n0\n\n";  // SCIP 1.1-style status without a sum (SPEC p.3)
    } else {
      out.append(line.data(), line.size());
      out += "\nE\n\n";  // what urg_library recognises as a SCIP 1.1 sensor
    }
    return;
  }
  const std::string_view sym = line.substr(0, std::min<std::size_t>(2, line.size()));
  if (time_adjust_ && sym != "TM") {
    reply(line, "0E", out);  // other commands are refused in time-adjust mode (URGL "0Ee")
    return;
  }
  if (line != "RB") reboot_armed_ = false;
  if (line == "SCIP2.0") return reply(line, "0E", out);  // already SCIP 2.0
  if (line == "VV") return info_reply(line, model_.vv, out);
  if (line == "PP") {
    const SensorParameters& p = model_.pp;
    return info_reply(line,
                      {"MODL:" + p.model, "DMIN:" + std::to_string(p.dmin),
                       "DMAX:" + std::to_string(p.dmax), "ARES:" + std::to_string(p.ares),
                       "AMIN:" + std::to_string(p.amin), "AMAX:" + std::to_string(p.amax),
                       "AFRT:" + std::to_string(p.afrt), "SCAN:" + std::to_string(p.scan_rpm)},
                      out);
  }
  if (line == "II") return info_reply(line, ii_lines(t), out);
  if (line == "BM") {
    const bool was_on = laser_on_;
    laser_on_ = true;
    return reply(line, was_on ? "02" : "00", out);
  }
  if (line == "QT") {
    stream_.reset();
    laser_on_ = false;
    return reply(line, "00", out);
  }
  if (line == "RS") {
    stream_.reset();
    laser_on_ = false;
    bit_rate_ = 19200;
    timer_zero_ = t;  // RS resets the internal timer (HKN "RS resets the hokuyo clock")
    timer_offset_ms_ = 0;
    return reply(line, "00", out);
  }
  if (line == "RB") {
    if (!reboot_armed_) {
      reboot_armed_ = true;
      return reply(line, "01", out);
    }
    reply(line, "00", out);
    power_cycle(t);
    return;
  }
  if (sym == "TM") {
    if (line.size() != 3) return reply(line, line.size() < 3 ? "0C" : "01", out);
    switch (line[2]) {
      case '0':
        if (time_adjust_) return reply(line, "02", out);
        time_adjust_ = true;
        stream_.reset();
        laser_on_ = false;
        return reply(line, "00", out);
      case '1': {
        if (!time_adjust_) return reply(line, "04", out);
        out.append(line.data(), line.size());
        out += "\n00P\n";
        put_line(encode(timer_ms(t), 4), out);
        out.push_back('\n');
        return;
      }
      case '2':
        if (!time_adjust_) return reply(line, "03", out);
        time_adjust_ = false;
        return reply(line, "00", out);
      default:
        return reply(line, "01", out);
    }
  }
  if (sym == "SS") {
    const std::string_view rate = line.substr(2);
    if (rate.size() != 6) return reply(line, "0C", out);
    if (!all_digits(rate)) return reply(line, "01", out);
    if (!model_.serial_bit_rates) return reply(line, "04", out);
    const int r = to_int(rate);
    if (r != 19200 && r != 57600 && r != 115200 && r != 250000 && r != 500000 && r != 750000) {
      return reply(line, "02", out);
    }
    if (r == bit_rate_) return reply(line, "03", out);
    bit_rate_ = r;
    return reply(line, "00", out);
  }
  if (sym == "HS") {
    if (line.size() != 3 || (line[2] != '0' && line[2] != '1')) return reply(line, "01", out);
    return reply(line, model_.name == "URG-04LX" ? "03" : "00", out);
  }
  if (sym == "MD" || sym == "MS" || sym == "ME" || sym == "GD" || sym == "GS" || sym == "GE") {
    return distance_command(line, t, out);
  }
  if (sym == "ND" || sym == "NE" || sym == "HD" || sym == "HE") {
    if (!model_.has_multi_echo) return reply(line, "0E", out);
    return distance_command(line, t, out);
  }
  reply(line, "0E", out);  // undefined command
}

void EmulatorProtocol::distance_command(std::string_view line, double t, std::string& out) {
  const bool continuous = line[0] == 'M' || line[0] == 'N';
  const bool multi_echo = line[0] == 'N' || line[0] == 'H';
  const char enc = line[1];
  if (enc == 'E' && !model_.has_intensity) return reply(line, "0E", out);
  const std::size_t semi = line.find(';');
  const std::string_view body = line.substr(0, semi);
  if (semi != std::string_view::npos) {
    const std::string_view tag = line.substr(semi + 1);
    if (tag.size() > 16) return reply(line, "0G", out);
    if (!std::all_of(tag.begin(), tag.end(), tag_char_ok)) return reply(line, "0H", out);
  }
  const std::size_t expected = continuous ? 15 : 12;
  if (body.size() < expected) return reply(line, "0C", out);
  if (body.size() > expected) return reply(line, "0D", out);
  if (!all_digits(body.substr(2, 4))) return reply(line, "01", out);
  if (!all_digits(body.substr(6, 4))) return reply(line, "02", out);
  if (!all_digits(body.substr(10, 2))) return reply(line, "03", out);
  DistanceRequest r;
  r.mode = continuous ? DataMode::Continuous : DataMode::Single;
  r.encoding = enc == 'S' ? DataEncoding::S : enc == 'E' ? DataEncoding::E : DataEncoding::D;
  r.start_step = to_int(body.substr(2, 4));
  r.end_step = to_int(body.substr(6, 4));
  r.cluster = to_int(body.substr(10, 2));
  if (r.end_step > model_.pp.amax || r.start_step > model_.pp.amax) return reply(line, "04", out);
  if (r.end_step < r.start_step) return reply(line, "05", out);
  if (continuous) {
    if (!all_digits(body.substr(12, 1))) return reply(line, "06", out);
    if (!all_digits(body.substr(13, 2))) return reply(line, "07", out);
    r.scan_interval = to_int(body.substr(12, 1));
    r.scans = to_int(body.substr(13, 2));
  }
  if (!continuous) {
    if (!laser_on_) return reply(line, "10", out);
    out.append(line.data(), line.size());
    out += "\n00P\n";
    // A single scan: the sweep that most recently completed.
    const double period = model_.pp.scan_period();
    const double start = std::floor((t - timer_zero_) / period) * period + timer_zero_ - period;
    append_scan({}, r, multi_echo, start, out);
    return;
  }
  reply(line, "00", out);
  laser_on_ = true;  // MD/MS switch the laser on by themselves (SPEC p.10)
  Stream s;
  s.request = r;
  s.multi_echo = multi_echo;
  s.echo_head = std::string(body.substr(0, 13));
  s.tag = semi == std::string_view::npos ? "" : std::string(line.substr(semi));
  s.remaining = r.scans;
  const double period = model_.pp.scan_period();
  s.next_start = std::ceil((t - timer_zero_) / period) * period + timer_zero_;
  stream_ = std::move(s);
}

void EmulatorProtocol::append_scan(std::string_view echo, const DistanceRequest& r, bool multi_echo,
                                   double t_start, std::string& out) {
  if (!echo.empty()) {
    out.append(echo.data(), echo.size());
    out += "\n99b\n";
  }
  std::fill(mm_.begin(), mm_.end(), model_.no_echo_code);
  std::fill(intensity_.begin(), intensity_.end(), 0u);
  if (source_) source_(t_start, mm_, intensity_);
  put_line(encode(timer_ms(t_start), 4), out);
  const SensorParameters& p = model_.pp;
  const int cluster = std::max(r.cluster, 1);
  const int width = r.encoding == DataEncoding::S ? 2 : 3;
  const std::uint32_t cap = r.encoding == DataEncoding::S ? 4095u : 262143u;
  data_.clear();
  char buf[3];
  for (int first = r.start_step; first <= r.end_step; first += cluster) {
    // A cluster reports its smallest valid distance (SPEC p.10); steps outside AMIN..AMAX and
    // error codes are invalid.
    std::uint32_t best = 0, err = model_.no_echo_code, best_intensity = 0;
    bool any = false;
    for (int s = first; s < std::min(first + cluster, r.end_step + 1); ++s) {
      const std::uint32_t v = mm_[static_cast<std::size_t>(s)];
      const bool valid = s >= p.amin && s <= p.amax && v >= p.dmin && v <= p.dmax;
      if (valid && (!any || v < best)) {
        best = v;
        best_intensity = intensity_[static_cast<std::size_t>(s)];
        any = true;
      } else if (!valid && s == first) {
        err = s >= p.amin && s <= p.amax ? v : model_.no_echo_code;
      }
    }
    encode_to(std::min(any ? best : err, cap), width, buf);
    data_.append(buf, static_cast<std::size_t>(width));
    if (r.encoding == DataEncoding::E) {
      encode_to(std::min(best_intensity, 262143u), 3, buf);
      data_.append(buf, 3);
    }
    if (multi_echo && echo_source_) {
      // Further echoes of the cluster's first step, each behind '&' (urg_library
      // receive_length_data); a cluster of several steps reports only its first step's.
      std::array<std::uint32_t, 2> mm{}, in{};
      const int n = std::clamp(echo_source_(t_start, first, mm, in), 0, 2);
      for (int k = 0; k < n; ++k) {
        data_.push_back('&');
        encode_to(std::min(mm[static_cast<std::size_t>(k)], cap), width, buf);
        data_.append(buf, static_cast<std::size_t>(width));
        if (r.encoding == DataEncoding::E) {
          encode_to(std::min(in[static_cast<std::size_t>(k)], 262143u), 3, buf);
          data_.append(buf, 3);
        }
      }
    }
  }
  for (std::size_t i = 0; i < data_.size(); i += 64) {
    put_line(std::string_view(data_).substr(i, 64), out);
  }
  out.push_back('\n');
}

std::optional<double> EmulatorProtocol::poll(double t, std::string& out) {
  const double period = model_.pp.scan_period();
  while (stream_) {
    Stream& s = *stream_;
    const double ready = s.next_start + period;  // data leaves once the sweep is complete
    if (ready > t) return ready;
    std::string echo = s.echo_head;
    int remaining_field = 0;
    if (s.request.scans > 0) remaining_field = --s.remaining;
    echo += static_cast<char>('0' + remaining_field / 10);
    echo += static_cast<char>('0' + remaining_field % 10);
    echo += s.tag;
    append_scan(echo, s.request, s.multi_echo, s.next_start, out);
    s.next_start += period * (s.request.scan_interval + 1);
    if (s.request.scans > 0 && s.remaining <= 0) {
      stream_.reset();
      laser_on_ = false;  // and off again after the last scan
    }
  }
  return std::nullopt;
}

}  // namespace safenav::hardware::scip
