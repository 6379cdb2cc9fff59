// Fuzzes the controller's input surface: arbitrary bytes become a laser scan view, a robot state,
// a goal and extra obstacles. Whatever they are, the step must not crash, must return a finite
// command within the base limits, and must report InvalidInput for non-finite state.

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "controller/controller.hpp"
#include "controller/obstacles.hpp"
#include "tests/fuzz/fuzz_input.hpp"

using namespace safenav::controller;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const ControllerParams params;
  static Controller controller(params);
  safenav::fuzz::FuzzInput in{data, size};
  ControlInput input;
  input.pose = {in.take<double>(), in.take<double>(), in.take<double>()};
  input.velocity = {in.take<double>(), in.take<double>()};
  input.goal = {in.take<double>(), in.take<double>(), in.take<double>()};
  input.final_goal = (in.take<std::uint8_t>() & 1) != 0;
  ScanView scan;
  scan.angle_min = in.take<double>();
  scan.angle_increment = in.take<double>();
  scan.range_min = in.take<double>();
  scan.range_max = in.take<double>();
  const int extra = in.take<std::uint8_t>() % 8;
  std::vector<float> ranges;
  while (in.size >= sizeof(float) && ranges.size() < 2048) ranges.push_back(in.take<float>());
  scan.ranges = ranges;
  input.obstacles = extract_obstacles(
      scan, {params.scan_sectors, params.scan_influence_range, params.point_radius});
  for (int i = 0; i < extra; ++i) {
    input.obstacles.push({0.5 + i, 0.3 * i, 0.1, 0.0, 0.0});
  }
  const ControlOutput out = controller.step(input);
  if (!std::isfinite(out.command.v) || !std::isfinite(out.command.omega)) std::abort();
  if (out.command.v > params.max_speed || out.command.v < -params.max_reverse_speed ||
      std::abs(out.command.omega) > params.max_yaw_rate) {
    std::abort();
  }
  const bool finite_state = std::isfinite(input.pose.x) && std::isfinite(input.pose.y) &&
                            std::isfinite(input.pose.yaw) && std::isfinite(input.velocity.v) &&
                            std::isfinite(input.velocity.omega) && std::isfinite(input.goal.x) &&
                            std::isfinite(input.goal.y) && std::isfinite(input.goal.yaw);
  if (!finite_state && out.status != ControlStatus::InvalidInput) std::abort();
  return 0;
}
