#pragma once
// On-line measurement of the actuation delay (docs/controller.md §3.4): which transport delay
// D, seen through a first-order velocity loop clipped by the base's acceleration limits (the
// RMP 200 model of hardware/sim, docs/hardware.md), best explains the measured
// velocity given the commands that were sent. A bank of candidate models (D on a grid, a few
// lags) runs beside the real base, each fed the command history shifted by its own D; the one
// with the smallest exponentially forgotten squared error wins, refined between grid points by
// a parabola. Pure computation, fixed capacity, no heap, no I/O.

#include <array>

#include "controller/pose.hpp"
#include "controller/unicycle_model.hpp"

namespace safenav::controller {

struct DelayEstimatorSettings {
  UnicycleLimits limits{};       ///< the base's rate limits (its slew toward each command)
  double max_delay{0.30};        ///< [s] largest candidate delay (the grid is 0 .. this)
  double forgetting_time{10.0};  ///< [s] time constant of the error average
  double rotation_radius{0.4};   ///< [m] yaw-rate errors count as this x omega (robot radius)
  /// [(m/s)^2 s] the worst candidate must explain the data this much worse than the best
  /// before an estimate is reported: until then nothing has excited the delay.
  double min_discrimination{2e-4};
  /// [m/s] ... and the measured velocity itself must have changed this much (forgotten sum of
  /// |dv| + radius |d omega|): a base that does not answer at all says nothing about its delay
  /// (the navigator's stall recovery is for that robot), it must not be read as "very late".
  double min_response{0.05};
};

class DelayEstimator {
 public:
  static constexpr int kDelays = 25;  ///< candidate delays 0 .. max_delay
  static constexpr int kLags = 5;     ///< candidate lags 0, 50, 100, 150, 200 ms
  static constexpr int kHistory = 64;

  /// Throws std::invalid_argument on a non-finite or non-positive setting.
  explicit DelayEstimator(const DelayEstimatorSettings& settings);

  /// A command was sent at time t [s] (same clock as the measurement stamps).
  void command_sent(double t, const Twist2& command);
  /// The base reported `velocity` measured at `stamp` [s]. A repeated or older stamp, or a
  /// non-finite value, is ignored.
  void measured(double stamp, const Twist2& velocity);
  void reset();

  struct Estimate {
    bool valid{false};     ///< the data has discriminated the candidates at least once
    double delay{0.0};     ///< [s] fitted transport delay (held once valid)
    double lag{0.0};       ///< [s] fitted first-order lag of that model
    double residual{0.0};  ///< [m/s] rms error of the best model over the forgetting window
  };
  const Estimate& estimate() const { return estimate_; }

 private:
  struct Sent {
    double t;
    Twist2 command;
  };
  struct Model {
    Twist2 velocity{};  ///< the model's velocity
    double error{0.0};  ///< [(m/s)^2 s] forgotten integral of the squared error
  };
  /// The command the base applies at time s under delay d: the last one sent at or before
  /// s - d; false if none is known (the model then holds its velocity).
  bool applied(double s, double d, Twist2* command) const;
  void refit();

  DelayEstimatorSettings settings_;
  std::array<Sent, kHistory> sent_{};
  int sent_head_{0};
  int sent_count_{0};
  std::array<Model, kDelays * kLags> models_{};
  double weight_{0.0};    ///< forgotten sum of the error weights (for the rms)
  double response_{0.0};  ///< [m/s] forgotten sum of the measured velocity's changes
  Twist2 last_measured_{};
  bool started_{false};
  double last_stamp_{0.0};
  Estimate estimate_{};
};

/// The candidate delay of grid index i [s].
double delay_candidate(const DelayEstimatorSettings& s, int i);
/// The candidate lag of index j [s].
double lag_candidate(int j);

}  // namespace safenav::controller
