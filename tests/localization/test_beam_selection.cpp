// Beam selection: at most max_beams, evenly spread over the usable returns, endpoints in
// base_link through the laser's mounting pose.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "localization/beam_selection.hpp"

namespace safenav::localization {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

TEST(BeamSelection, SpreadsOverUsableBeamsOnly) {
  // 1081 beams over 270 deg; the left half returns nothing, a few are out of range.
  std::vector<float> r(1081, 2.0f);
  for (std::size_t i = 541; i < r.size(); ++i) r[i] = kInf;
  r[10] = 0.01f;  // below range_min
  r[20] = 30.0f;  // at range_max: not usable
  const controller::ScanView scan{r, -2.356, 4.712 / 1080, 0.02, 30.0, {}};
  std::vector<double> ex(60), ey(60);
  const int n = select_beams(scan, 60, ex, ey);
  ASSERT_EQ(n, 60);  // all 60 from the 539 usable beams, none wasted on the blind half
  for (int i = 0; i < n; ++i) {
    const double a = std::atan2(ey[i], ex[i]);
    EXPECT_LE(a, 0.0 + 1e-9) << "only the right half returns";
    EXPECT_NEAR(std::hypot(ex[i], ey[i]), 2.0, 1e-6);
  }
  // Evenly spread: consecutive selected beams are about 539 / 60 beams apart.
  for (int i = 1; i < n; ++i) {
    const double step = std::atan2(ey[i], ex[i]) - std::atan2(ey[i - 1], ex[i - 1]);
    EXPECT_NEAR(step, 539.0 / 60.0 * 4.712 / 1080, 2.5 * 4.712 / 1080);
  }
}

TEST(BeamSelection, AppliesTheMountAndKeepsFewerBeamsWhenFewAreUsable) {
  std::vector<float> r(5, kInf);
  r[2] = 1.0f;  // straight ahead of the laser
  const controller::ScanView scan{r, -0.2, 0.1, 0.02, 30.0, {0.25, 0.1, 1.5707963267948966}};
  std::vector<double> ex(60), ey(60);
  ASSERT_EQ(select_beams(scan, 60, ex, ey), 1);
  EXPECT_NEAR(ex[0], 0.25, 1e-9);  // the laser looks along base_link's +y
  EXPECT_NEAR(ey[0], 1.1, 1e-9);
  const controller::ScanView broken{r, std::nan(""), 0.1, 0.02, 30.0, {}};
  EXPECT_EQ(select_beams(broken, 60, ex, ey), 0);
}

}  // namespace
}  // namespace safenav::localization
