#pragma once
// ScipDriver: a Hokuyo SCIP 2.0 scanner behind the RangeScanner seam. Its own I/O thread runs
// the handshake (empty line + drain, QT, SCIP2.0 for SCIP 1.1 sensors, TM2 for a sensor left in
// time-adjust mode, PP/VV/II), a TM0/TM1/TM2 clock sync, then continuous MD (or ME) streaming.
// Corrupt data is counted and skipped; silence degrades then loses the link, after which it
// reconnects with exponential backoff. Every fault is reported with its reason in status().

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <stop_token>
#include <string>
#include <thread>
#include <vector>

#include "hardware/priority_inheritance_mutex.hpp"
#include "hardware/range_scanner.hpp"
#include "hardware/scip/messages.hpp"
#include "hardware/scip/transport.hpp"

namespace safenav::hardware::scip {

struct ScipDriverConfig {
  /// "tcp:192.168.0.10:10940" (factory default of Ethernet models) or "/dev/ttyACM0".
  std::string endpoint{"tcp:192.168.0.10:10940"};
  /// Overrides endpoint (tests, custom links): called for every (re)connection.
  std::function<std::unique_ptr<ByteTransport>()> transport_factory;
  bool intensity{false};               ///< ME instead of MD (falls back to MD if unsupported)
  int cluster{1};                      ///< 1..99 steps merged per range
  int scan_interval{0};                ///< 0..9 scans skipped between transmitted scans
  std::optional<int> first_step;       ///< default: PP AMIN
  std::optional<int> last_step;        ///< default: PP AMAX
  double reply_timeout{1.0};           ///< [s] per handshake command
  double drain_time{0.14};             ///< [s] input discarded after the initial empty line (URGL)
  int clock_sync_samples{5};           ///< TM1 round trips; the fastest one sets the offset
  double degraded_after_periods{2.0};  ///< silence [scan periods] before Degraded
  double lost_after_periods{8.0};      ///< silence [scan periods] before Lost + reconnect
  double backoff_initial{0.1};         ///< [s] first reconnect delay
  double backoff_max{5.0};             ///< [s] reconnect delay cap (doubles each failure)
  double fault_memory{10.0};           ///< [s] a fault stays in status().faults this long

  /// Throws std::invalid_argument naming the field, value, unit and rule.
  void validate() const;
};

struct ScipDriverCounters {
  std::uint64_t scans{0};             ///< scans delivered
  std::uint64_t bad_scans{0};         ///< scan replies rejected (sums, lengths, status)
  std::uint64_t checksum_errors{0};   ///< lines whose sum failed
  std::uint64_t resyncs{0};           ///< replies cut short, garbage or overlong lines skipped
  std::uint64_t connects{0};          ///< handshakes that reached streaming
  std::uint64_t connect_failures{0};  ///< sessions that ended before delivering a scan
  std::uint64_t link_losses{0};
};

class ScipDriver final : public RangeScanner {
 public:
  /// Validates the config (throws std::invalid_argument) and starts the I/O thread.
  explicit ScipDriver(ScipDriverConfig config);
  ~ScipDriver() override;
  ScipDriver(const ScipDriver&) = delete;
  ScipDriver& operator=(const ScipDriver&) = delete;

  std::optional<LaserScan> latest_scan() const override;
  bool copy_latest_scan(LaserScan* out) const override;
  ScannerStatus status() const override;

  ScipDriverCounters counters() const;
  /// PP values of the connected sensor (nullopt before the first handshake).
  std::optional<SensorParameters> parameters() const;
  /// VV/II key:value lines from the last handshake ("VEND:...", "SERI:...").
  std::vector<std::string> identity() const;
  /// [s] host steady time minus sensor time from the last clock sync (nullopt if none).
  std::optional<double> clock_offset() const;

 private:
  class Session;
  void run(std::stop_token stop);
  void set_link(LinkState link);
  void report(const std::string& key, const std::string& message);
  bool sleep_for(double seconds, std::stop_token stop);

  ScipDriverConfig config_;
  struct Fault {
    std::string key;
    std::string message;
    double last{0.0};
    std::uint64_t count{0};
  };
  mutable PriorityInheritanceMutex mutex_;  // guards everything below
  std::condition_variable_any wake_;
  std::optional<LaserScan> latest_;
  LinkState link_{LinkState::Connecting};
  std::string model_;
  std::vector<Fault> faults_;
  ScipDriverCounters counters_;
  std::optional<SensorParameters> params_;
  std::vector<std::string> identity_;
  std::optional<double> clock_offset_;
  std::jthread thread_;
};

}  // namespace safenav::hardware::scip
