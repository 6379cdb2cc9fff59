#include "hardware/scip/scip_driver.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "hardware/scip/codec.hpp"
#include "hardware/scip/reply_parser.hpp"

namespace safenav::hardware::scip {
namespace {

double steady_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void require(bool ok, const char* field, double value, const char* unit, const char* rule) {
  if (!ok || !std::isfinite(value)) {
    std::ostringstream s;
    s << "ScipDriverConfig." << field << " = " << value << (unit[0] ? " " : "") << unit
      << " is invalid: " << rule;
    throw std::invalid_argument(s.str());
  }
}

/// Why a session ended.
struct SessionEnd {
  std::string reason;
  bool streamed{false};  // at least one scan was delivered
};

}  // namespace

void ScipDriverConfig::validate() const {
  if (!transport_factory) make_transport(endpoint);  // throws for a malformed endpoint
  require(cluster >= 1 && cluster <= 99, "cluster", cluster, "", "must be in [1, 99]");
  require(scan_interval >= 0 && scan_interval <= 9, "scan_interval", scan_interval, "",
          "must be in [0, 9]");
  if (first_step) require(*first_step >= 0, "first_step", *first_step, "steps", "must be >= 0");
  if (last_step) {
    require(*last_step >= first_step.value_or(0), "last_step", *last_step, "steps",
            "must be >= first_step");
  }
  require(reply_timeout > 0, "reply_timeout", reply_timeout, "s", "must be > 0");
  require(drain_time >= 0, "drain_time", drain_time, "s", "must be >= 0");
  require(clock_sync_samples >= 0 && clock_sync_samples <= 100, "clock_sync_samples",
          clock_sync_samples, "", "must be in [0, 100]");
  require(degraded_after_periods > 0, "degraded_after_periods", degraded_after_periods, "periods",
          "must be > 0");
  require(lost_after_periods > degraded_after_periods, "lost_after_periods", lost_after_periods,
          "periods", "must be > degraded_after_periods");
  require(backoff_initial > 0, "backoff_initial", backoff_initial, "s", "must be > 0");
  require(backoff_max >= backoff_initial, "backoff_max", backoff_max, "s",
          "must be >= backoff_initial");
  require(fault_memory > 0, "fault_memory", fault_memory, "s", "must be > 0");
}

/// One connection: handshake, clock sync, streaming. Runs on the driver's thread.
class ScipDriver::Session {
 public:
  Session(ScipDriver& driver, ByteTransport& link, std::stop_token stop)
      : d_(driver), link_(link), stop_(std::move(stop)) {}

  SessionEnd run() {
    SessionEnd end;
    if (!handshake(&end.reason)) return end;
    std::string error;
    if (!start_streaming(&error)) {
      end.reason = error;
      return end;
    }
    {
      std::lock_guard lock(d_.mutex_);
      ++d_.counters_.connects;
    }
    end.reason = stream(&end.streamed);
    std::string ignored;
    link_.write("QT\n", 0.2, &ignored);  // leave the sensor idle (laser off)
    return end;
  }

 private:
  // Sends `command` and waits for the reply echoing it; other replies (late scans) are skipped.
  bool transact(const std::string& command, Reply* out, std::string* error, double timeout = -1.0) {
    if (timeout <= 0) timeout = d_.config_.reply_timeout;
    if (!link_.write(command + "\n", d_.config_.reply_timeout, error)) {
      *error = "write " + command + ": " + *error;
      return false;
    }
    const double deadline = steady_now() + timeout;
    bool got = false;
    while (!got && !stop_.stop_requested()) {
      const double left = deadline - steady_now();
      if (left <= 0) {
        *error = "no reply to " + command + " within " + std::to_string(timeout) + " s";
        return false;
      }
      const long n = link_.read(buf_, sizeof buf_, std::min(left, 0.05), error);
      if (n < 0) return false;
      parser_.feed(std::string_view(buf_, static_cast<std::size_t>(n)), [&](const Reply& r) {
        if (!got && r.echo == command) {
          *out = r;
          got = true;
        }
      });
    }
    if (!got) *error = "stopped";
    return got;
  }

  bool command_ok(const std::string& command, Reply* r, std::string* error) {
    if (!transact(command, r, error)) return false;
    if (!r->status_sum_ok) {
      *error = command + ": status line corrupt";
      return false;
    }
    if (!status_ok(command, r->status)) {
      *error = describe_status(command, r->status);
      return false;
    }
    return true;
  }

  void drain() {
    std::string ignored;
    const double until = steady_now() + d_.config_.drain_time;
    while (steady_now() < until && !stop_.stop_requested()) {
      if (link_.read(buf_, sizeof buf_, until - steady_now(), &ignored) < 0) return;
    }
    parser_.reset();
  }

  bool handshake(std::string* error) {
    std::string ignored;
    // urg_library: an empty line ends any half-sent command; whatever it provokes is discarded.
    if (!link_.write("\n", d_.config_.reply_timeout, error)) return false;
    drain();
    Reply r;
    const int wanted_rate = link_.baud();  // 0: not a serial line
    int rate = wanted_rate;
    if (!transact("QT", &r, error) && (wanted_rate == 0 || !find_rate(&r, &rate, error))) {
      return false;
    }
    if (r.status == "E") {  // SCIP 1.1 sensor (URG-04LX): switch protocol for this power cycle
      if (!command_ok("SCIP2.0", &r, error)) return false;
      d_.report("scip11", "sensor answered in SCIP 1.1; switched it to SCIP 2.0");
      if (!command_ok("QT", &r, error)) return false;
    } else if (r.status == "0E") {  // left in time-adjust mode by a previous client
      if (!command_ok("TM2", &r, error)) return false;
      if (!command_ok("QT", &r, error)) return false;
    } else if (!r.status_sum_ok || !status_ok("QT", r.status)) {
      *error = describe_status("QT", r.status);
      return false;
    }
    if (rate != wanted_rate) switch_rate(rate, wanted_rate);
    if (!command_ok("PP", &r, error)) return false;
    auto params = parse_parameters(r, error);
    if (!params) return false;
    params_ = *params;
    std::vector<std::string> identity;
    for (const char* cmd : {"VV", "II"}) {
      if (command_ok(cmd, &r, &ignored)) {
        for (const std::string& line : r.body()) identity.push_back(line);
      } else {
        d_.report(std::string("info_") + cmd, std::string(cmd) + " failed: " + ignored);
      }
    }
    std::string model = params_.model;
    if (model.empty()) {
      for (const auto& l : identity) {
        if (l.rfind("PROD:", 0) == 0) model = l.substr(5);
      }
    }
    sync_clock();
    std::lock_guard lock(d_.mutex_);
    d_.params_ = params_;
    d_.identity_ = std::move(identity);
    d_.model_ = model;
    return true;
  }

  // urg_library's connect_urg_device: a serial sensor silent at our rate may run at another one
  // (a URG-04LX boots at 19200 bit/s). Try SCIP's rates that termios can set; QT answers.
  bool find_rate(Reply* r, int* found, std::string* error) {
    const int wanted = link_.baud();
    const double probe = std::min(d_.config_.reply_timeout, 0.3);  // [s] urg_library: 0.14
    std::string e;
    for (const int candidate : {19200, 57600, 115200, 500000}) {
      if (candidate == wanted || !link_.set_baud(candidate, &e)) continue;
      if (!link_.write("\n", d_.config_.reply_timeout, &e)) break;
      drain();
      if (transact("QT", r, &e, probe)) {
        *found = candidate;
        return true;
      }
      if (e.find("no reply") == std::string::npos) break;  // the link failed, not the rate
    }
    link_.set_baud(wanted, &e);
    *error += "; no reply at 19200, 57600, 115200 or 500000 bit/s either";
    return false;
  }

  // change_sensor_baudrate: SS to the configured rate (00 switched, 03 already there), then the
  // host follows; a model without serial rates (04) stays where it answered.
  void switch_rate(int found, int wanted) {
    char command[16];
    std::snprintf(command, sizeof command, "SS%06d", wanted);
    Reply r;
    std::string e;
    const std::string head = "sensor answered at " + std::to_string(found) + " bit/s";
    if (!transact(command, &r, &e) || !r.status_sum_ok) {
      d_.report("serial_rate", head + "; " + command + " failed (" + e + "); staying there");
      return;
    }
    if ((r.status == "00" || r.status == "03") && link_.set_baud(wanted, &e)) {
      drain();  // the sensor switches after its reply (urg_library waits 150 ms)
      d_.report("serial_rate", head + "; switched it to " + std::to_string(wanted) + " bit/s");
      return;
    }
    d_.report("serial_rate", head + "; " + describe_status(command, r.status) + "; staying there" +
                                 (e.empty() ? "" : " (" + e + ")"));
  }

  // TM0, N × TM1 timed on the host, TM2. The round trip with the smallest delay gives the
  // offset host − sensor (its midpoint is closest to the sensor's reading instant).
  void sync_clock() {
    offset_.reset();
    if (d_.config_.clock_sync_samples == 0) return;
    Reply r;
    std::string error;
    if (!command_ok("TM0", &r, &error)) {
      d_.report("clock", "clock sync unavailable (" + error + "); stamping from arrival times");
      return;
    }
    double best_rtt = std::numeric_limits<double>::infinity();
    for (int i = 0; i < d_.config_.clock_sync_samples; ++i) {
      const double before = steady_now();
      if (!command_ok("TM1", &r, &error)) break;
      const double after = steady_now();
      const auto t = parse_time(r);
      if (!t) continue;
      if (after - before < best_rtt) {
        best_rtt = after - before;
        // The timer reads whole ms: its true value lies in [t, t + 1) ms.
        offset_ = 0.5 * (before + after) - (static_cast<double>(*t) + 0.5) / 1000.0;
        sync_raw_ms_ = *t;
      }
    }
    if (!command_ok("TM2", &r, &error)) d_.report("clock", "TM2 failed: " + error);
    if (!offset_) d_.report("clock", "clock sync failed (" + error + ")");
    std::lock_guard lock(d_.mutex_);
    d_.clock_offset_ = offset_;
  }

  bool start_streaming(std::string* error) {
    request_.mode = DataMode::Continuous;
    request_.encoding = d_.config_.intensity ? DataEncoding::E : DataEncoding::D;
    request_.start_step = d_.config_.first_step.value_or(params_.amin);
    request_.end_step = d_.config_.last_step.value_or(params_.amax);
    request_.cluster = d_.config_.cluster;
    request_.scan_interval = d_.config_.scan_interval;
    request_.scans = 0;
    if (request_.end_step > params_.amax || request_.start_step < 0) {
      *error = "requested steps " + std::to_string(request_.start_step) + ".." +
               std::to_string(request_.end_step) + " outside the sensor's 0.." +
               std::to_string(params_.amax);
      return false;
    }
    Reply r;
    std::string command = format_request(request_);
    command.pop_back();  // LF
    if (!transact(command, &r, error)) return false;
    if (request_.encoding == DataEncoding::E && r.status_sum_ok && r.status != "00") {
      d_.report("intensity", "ME refused (" + describe_status(command, r.status) +
                                 "); streaming distances only");
      request_.encoding = DataEncoding::D;
      command = format_request(request_);
      command.pop_back();
      if (!transact(command, &r, error)) return false;
    }
    if (!r.status_sum_ok || r.status != "00") {
      *error = describe_status(command, r.status);
      return false;
    }
    command_ = command;
    return true;
  }

  std::string stream(bool* streamed) {
    const double period = params_.scan_period() * (request_.scan_interval + 1);
    const double per_step = params_.scan_period() / params_.ares;
    double last_good = steady_now();
    std::uint64_t last_ts = std::numeric_limits<std::uint64_t>::max();
    int frozen = 0;
    bool silent = false;
    unwrapper_.reset();
    if (offset_) unwrapper_.unwrap(sync_raw_ms_);  // the sync reading anchors the wrap count
    ParserStats seen = parser_.stats();
    std::string error;
    LaserScan scan;
    while (!stop_.stop_requested()) {
      const long n = link_.read(buf_, sizeof buf_, std::min(0.05, period), &error);
      const double now = steady_now();
      if (n < 0) return "link closed: " + error;
      parser_.feed(std::string_view(buf_, static_cast<std::size_t>(n)), [&](const Reply& r) {
        if (!same_distance_command(r.echo, command_)) {
          if (r.echo != "QT")
            d_.report("unexpected", "unexpected reply \"" + r.echo.substr(0, 20) + "\"");
          return;
        }
        std::string why;
        if (!decode_scan_reply(r, frame_, &why)) {
          {
            std::lock_guard lock(d_.mutex_);
            ++d_.counters_.bad_scans;
          }
          d_.report("bad_scan", "scan rejected: " + why);
          return;
        }
        const std::uint64_t ts = unwrapper_.unwrap(frame_.timestamp_ms);
        frozen = ts == last_ts ? frozen + 1 : 0;
        last_ts = ts;
        if (frozen >= 2) d_.report("frozen", "sensor timestamp unchanged for 3 scans");
        const double step0 = stamp(ts, now, period);
        fill(scan, step0 + request_.start_step * per_step);
        last_good = now;
        *streamed = true;
        std::lock_guard lock(d_.mutex_);
        scan.sequence = d_.counters_.scans++;
        d_.latest_ = scan;
      });
      const ParserStats& st = parser_.stats();
      if (st.bad_sum_lines != seen.bad_sum_lines || st.interrupted != seen.interrupted ||
          st.garbage_lines != seen.garbage_lines || st.overlong_lines != seen.overlong_lines) {
        std::lock_guard lock(d_.mutex_);
        d_.counters_.checksum_errors += st.bad_sum_lines - seen.bad_sum_lines;
        d_.counters_.resyncs += (st.interrupted - seen.interrupted) +
                                (st.garbage_lines - seen.garbage_lines) +
                                (st.overlong_lines - seen.overlong_lines);
        seen = st;
      }
      const double silence = now - last_good;
      if (silence > d_.config_.lost_after_periods * period) {
        return "no valid scan for " + std::to_string(static_cast<int>(silence * 1000)) + " ms";
      }
      if (silence > d_.config_.degraded_after_periods * period) {
        d_.set_link(LinkState::Degraded);
        if (!silent) {  // once per silent spell, so the fault's count means spells
          d_.report("silence", "no valid scan for more than " +
                                   std::to_string(static_cast<int>(
                                       d_.config_.degraded_after_periods * period * 1000)) +
                                   " ms");
          silent = true;
        }
      } else if (*streamed) {
        silent = false;
        d_.set_link(recent_trouble(now) ? LinkState::Degraded : LinkState::Ok);
      }
    }
    return "stopped";
  }

  bool recent_trouble(double now) {
    std::lock_guard lock(d_.mutex_);
    for (const auto& f : d_.faults_) {
      if ((f.key == "bad_scan" || f.key == "silence") && now - f.last < 1.0) return true;
    }
    return false;
  }

  // Host time of step 0 from the sensor time [ms]. With a clock sync: sensor time + offset,
  // clamped so that a scan is never stamped after it could have been fully received.
  double stamp(std::uint64_t ts_ms, double received, double period) {
    const double sensor = static_cast<double>(ts_ms) / 1000.0;
    if (!offset_) offset_ = received - period - sensor;  // no sync: assume one sweep of delay
    double t = sensor + *offset_;
    // Step end_step is measured end_step step-times after step 0 and must precede reception.
    const double latest_possible =
        received - request_.end_step * params_.scan_period() / params_.ares;
    if (t > latest_possible) {  // sensor clock ran fast relative to the host: re-anchor
      *offset_ -= t - latest_possible;
      t = latest_possible;
    }
    return t;
  }

  void fill(LaserScan& scan, double stamp_first) {
    const double inc = 2.0 * 3.14159265358979323846 / params_.ares;
    scan.stamp = stamp_first;
    // A cluster's range is the minimum of its steps; its angle is the middle of those steps.
    scan.angle_min = params_.angle_of(request_.start_step + 0.5 * (request_.cluster - 1));
    scan.angle_increment = inc * request_.cluster;
    scan.scan_period = params_.scan_period() * (request_.scan_interval + 1);
    scan.time_increment = params_.scan_period() / params_.ares * request_.cluster;
    scan.range_min = params_.dmin / 1000.0;
    scan.range_max = params_.dmax / 1000.0;
    scan.ranges.resize(frame_.ranges_mm.size());
    for (std::size_t i = 0; i < frame_.ranges_mm.size(); ++i) {
      const std::uint32_t mm = frame_.ranges_mm[i];
      // Error codes are all below DMIN (devices.md §2.6): report them as +inf.
      scan.ranges[i] = mm < params_.dmin || mm > params_.dmax
                           ? std::numeric_limits<float>::infinity()
                           : static_cast<float>(mm) / 1000.0f;
    }
  }

  ScipDriver& d_;
  ByteTransport& link_;
  std::stop_token stop_;
  ReplyParser parser_;
  char buf_[8192];
  SensorParameters params_;
  DistanceRequest request_;
  std::string command_;
  ScanFrame frame_;
  TimestampUnwrapper unwrapper_;
  std::optional<double> offset_;
  std::uint32_t sync_raw_ms_{0};
};

ScipDriver::ScipDriver(ScipDriverConfig config) : config_(std::move(config)) {
  config_.validate();
  thread_ = std::jthread([this](std::stop_token stop) { run(stop); });
}

ScipDriver::~ScipDriver() {
  thread_.request_stop();
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

bool ScipDriver::sleep_for(double seconds, std::stop_token stop) {
  std::unique_lock lock(mutex_);
  wake_.wait_for(lock, stop, std::chrono::duration<double>(seconds), [] { return false; });
  return !stop.stop_requested();
}

void ScipDriver::set_link(LinkState link) {
  std::lock_guard lock(mutex_);
  link_ = link;
}

void ScipDriver::report(const std::string& key, const std::string& message) {
  std::lock_guard lock(mutex_);
  const double now = steady_now();
  for (auto& f : faults_) {
    if (f.key == key) {
      f.message = message;
      f.last = now;
      ++f.count;
      return;
    }
  }
  faults_.push_back({key, message, now, 1});
}

void ScipDriver::run(std::stop_token stop) {
  double backoff = config_.backoff_initial;
  while (!stop.stop_requested()) {
    set_link(LinkState::Connecting);
    std::unique_ptr<ByteTransport> link =
        config_.transport_factory ? config_.transport_factory() : make_transport(config_.endpoint);
    std::string error;
    SessionEnd end;
    if (!link || !link->open(&error)) {
      end.reason = "cannot open " + (link ? link->describe() : config_.endpoint) + ": " + error;
      std::lock_guard lock(mutex_);
      ++counters_.connect_failures;
    } else {
      Session session(*this, *link, stop);
      end = session.run();
      link->close();
      if (!end.streamed) {
        std::lock_guard lock(mutex_);
        ++counters_.connect_failures;
      }
    }
    if (stop.stop_requested()) break;
    {
      std::lock_guard lock(mutex_);
      ++counters_.link_losses;
      link_ = LinkState::Lost;
    }
    report("link", "link lost: " + end.reason + "; reconnecting");
    if (end.streamed) backoff = config_.backoff_initial;  // it worked: retry quickly
    if (!sleep_for(backoff, stop)) break;
    backoff = std::min(backoff * 2.0, config_.backoff_max);
  }
}

std::optional<LaserScan> ScipDriver::latest_scan() const {
  std::lock_guard lock(mutex_);
  return latest_;
}

bool ScipDriver::copy_latest_scan(LaserScan* out) const {
  std::lock_guard lock(mutex_);
  if (!latest_) return false;
  *out = *latest_;  // copy assignment reuses out->ranges' capacity: no allocation per cycle
  return true;
}

ScannerStatus ScipDriver::status() const {
  std::lock_guard lock(mutex_);
  ScannerStatus s;
  s.link = link_;
  s.model = model_;
  const double now = steady_now();
  for (const auto& f : faults_) {
    if (now - f.last > config_.fault_memory) continue;
    std::string text = f.message;
    if (f.count > 1) {
      text += " (" + std::to_string(f.count) + " times, last " +
              std::to_string(static_cast<int>((now - f.last) * 1000)) + " ms ago)";
    }
    s.faults.push_back(std::move(text));
  }
  return s;
}

ScipDriverCounters ScipDriver::counters() const {
  std::lock_guard lock(mutex_);
  return counters_;
}

std::optional<SensorParameters> ScipDriver::parameters() const {
  std::lock_guard lock(mutex_);
  return params_;
}

std::vector<std::string> ScipDriver::identity() const {
  std::lock_guard lock(mutex_);
  return identity_;
}

std::optional<double> ScipDriver::clock_offset() const {
  std::lock_guard lock(mutex_);
  return clock_offset_;
}

}  // namespace safenav::hardware::scip
