// The server-kept plot history (GET /api/v1/plots): one sample per 0.1 s of frame time from
// 40 Hz frames, 12 minutes kept (the oldest dropped beyond), columns that parse as JSON with
// null for an absent clearance, and a fresh start when frame time goes backwards.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "server/api/plot_history.hpp"

namespace safenav::server {
namespace {

TelemetryFrame frame_at(double t) {
  TelemetryFrame f;
  f.t = t;
  f.velocity = {0.1 * std::sin(t), 0.2};
  f.command = {0.3, -0.1};
  f.min_clearance = std::fmod(t, 10.0) < 5.0 ? 0.5 + 0.01 * t : INFINITY;
  f.z_safe = 0.3;
  f.V1 = 1.5;
  f.qp_solve_us = 2.0;
  return f;
}

TEST(PlotHistory, KeepsTwelveMinutesAtTenHertzFromFortyHertzFrames) {
  PlotHistory h;
  const double end = 15 * 60.0;  // 15 min of 40 Hz frames
  for (int k = 0; k <= static_cast<int>(end * 40); ++k) h.add(frame_at(k * 0.025));
  EXPECT_EQ(h.size(), PlotHistory::kCapacity);
  const auto j = nlohmann::json::parse(h.to_json());
  const auto& t = j["t"];
  ASSERT_EQ(t.size(), PlotHistory::kCapacity);
  EXPECT_NEAR(t.back().get<double>(), end, 1e-9);
  EXPECT_NEAR(end - t.front().get<double>(), PlotHistory::kSpan - PlotHistory::kPeriod, 0.03);
  EXPECT_GE(end - t.front().get<double>(), 600.0) << "at least the UI's 10 min window";
  for (std::size_t i = 1; i < t.size(); ++i) {
    EXPECT_NEAR(t[i].get<double>() - t[i - 1].get<double>(), 0.1, 0.026) << i;
  }
  for (const char* c :
       {"v", "v_cmd", "omega", "omega_cmd", "min_clearance", "z_safe", "V1", "solve_us"}) {
    ASSERT_EQ(j[c].size(), t.size()) << c;
  }
  // Each sample is the frame of its time stamp (independent recomputation), 4 digits.
  for (std::size_t i = 0; i < t.size(); i += 97) {
    const TelemetryFrame f = frame_at(t[i].get<double>());
    EXPECT_NEAR(j["v"][i].get<double>(), f.velocity.v, 1e-4);
    if (std::isfinite(f.min_clearance)) {
      EXPECT_NEAR(j["min_clearance"][i].get<double>(), f.min_clearance, 1e-3);
    } else {
      EXPECT_TRUE(j["min_clearance"][i].is_null()) << "no obstacle: null, not a number";
    }
  }
}

TEST(PlotHistory, TimeGoingBackwardsStartsAfresh) {
  PlotHistory h;
  for (int k = 0; k < 400; ++k) h.add(frame_at(100.0 + k * 0.025));
  EXPECT_EQ(h.size(), 100u);
  h.add(frame_at(1.0));  // a restarted loop (or a replay)
  EXPECT_EQ(h.size(), 1u);
  EXPECT_EQ(nlohmann::json::parse(h.to_json())["t"][0].get<double>(), 1.0);
}

TEST(PlotHistory, EmptyHistoryIsValidJson) {
  PlotHistory h;
  const auto j = nlohmann::json::parse(h.to_json());
  EXPECT_TRUE(j["t"].empty());
  EXPECT_DOUBLE_EQ(j["period"].get<double>(), 0.1);
}

}  // namespace
}  // namespace safenav::server
