#pragma once
// The sensor side of SCIP 2.0 without any I/O: command lines in, reply bytes out, and
// continuous-scan replies produced when due. Time is passed in [s] (any monotonic origin).

#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "hardware/scip/codec.hpp"
#include "hardware/scip/emulated_model.hpp"

namespace safenav::hardware::scip {

/// Fills distances [mm] (and intensities) for steps 0..AMAX at time t [s]; steps without an
/// echo should hold the model's no_echo_code.
using ScanSource = std::function<void(double t, std::span<std::uint32_t> mm_per_step,
                                      std::span<std::uint32_t> intensity_per_step)>;

/// Echoes of `step` at time t behind its first one (for ND/NE/HD/HE): writes up to 2 distances
/// [mm] and intensities, returns how many. Without one, every step has a single echo.
using EchoSource = std::function<int(double t, int step, std::span<std::uint32_t, 2> mm,
                                     std::span<std::uint32_t, 2> intensity)>;

class EmulatorProtocol {
 public:
  /// timer_offset_ms: the sensor's 24-bit timer reads this at t = 0 (tests use it to wrap).
  EmulatorProtocol(EmulatedModel model, ScanSource source, std::uint32_t timer_offset_ms = 0);

  /// Handles one command line (terminator removed) received at time t; appends the reply.
  void on_line(std::string_view line, double t, std::string& out);
  /// Appends every continuous-scan reply due by time t. Returns the next due time or nullopt.
  std::optional<double> poll(double t, std::string& out);
  /// Power cycle: laser off, streaming stopped, SCIP 1.1 again if the model boots in it.
  void power_cycle(double t);
  void set_echo_source(EchoSource source) { echo_source_ = std::move(source); }

  const EmulatedModel& model() const { return model_; }
  bool laser_on() const { return laser_on_; }
  bool streaming() const { return stream_.has_value(); }
  bool scip2() const { return scip2_; }
  /// RS-232C bit rate [bit/s] the sensor listens at (19200 after power-on and RS; SS changes it).
  int bit_rate() const { return bit_rate_; }
  std::uint32_t timer_ms(double t) const;  ///< 24-bit sensor time at t

 private:
  struct Stream {
    DistanceRequest request;
    std::string echo_head;  // echo without the last two digits (and without tag)
    std::string tag;
    bool multi_echo{false};  // ND/NE
    int remaining{0};        // scans still to send when request.scans > 0
    double next_start{0.0};  // [s] start of the next transmitted scan
  };
  void reply(std::string_view echo, std::string_view status, std::string& out) const;
  void info_reply(std::string_view echo, const std::vector<std::string>& lines,
                  std::string& out) const;
  void distance_command(std::string_view line, double t, std::string& out);
  void append_scan(std::string_view echo, const DistanceRequest& r, bool multi_echo, double t_start,
                   std::string& out);
  std::vector<std::string> ii_lines(double t) const;

  EmulatedModel model_;
  ScanSource source_;
  EchoSource echo_source_;
  std::uint32_t timer_offset_ms_;
  double timer_zero_{0.0};  // [s] t at which the timer read timer_offset_ms_
  bool scip2_{true};
  bool laser_on_{false};
  bool time_adjust_{false};
  bool reboot_armed_{false};
  int bit_rate_{19200};
  std::optional<Stream> stream_;
  std::vector<std::uint32_t> mm_, intensity_;  // per step, reused
  std::string data_;                           // encoded scan, reused
};

}  // namespace safenav::hardware::scip
