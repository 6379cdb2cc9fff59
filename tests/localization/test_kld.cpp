// KLD sampling: Fox's bound and the fixed-capacity bin set.
#include <gtest/gtest.h>

#include "localization/kld_bins.hpp"

namespace safenav::localization {
namespace {

TEST(KldBound, MatchesFoxsFormulaAtNav2Defaults) {
  // Values worked out by hand (python) from (k-1)/(2 eps) (1 - 2/(9(k-1)) + sqrt(2/(9(k-1))) z)^3.
  EXPECT_NEAR(kld_bound(10, 0.05, 0.99), 130.1616, 1e-3);
  EXPECT_NEAR(kld_bound(100, 0.05, 0.99), 1128.6504, 1e-3);
  EXPECT_EQ(kld_bound(1, 0.05, 0.99), 1.0);
  EXPECT_EQ(kld_bound(0, 0.05, 0.99), 1.0);
  // More bins, more particles; a tighter epsilon, more particles.
  EXPECT_LT(kld_bound(20, 0.05, 0.99), kld_bound(21, 0.05, 0.99));
  EXPECT_LT(kld_bound(20, 0.05, 0.99), kld_bound(20, 0.01, 0.99));
}

TEST(KldBins, CountsDistinctBinsOnly) {
  KldBins bins(100);
  EXPECT_TRUE(bins.insert(0.1, 0.1, 0.01, 0.5, 0.1745));
  EXPECT_FALSE(bins.insert(0.4, 0.2, 0.05, 0.5, 0.1745));  // same bin
  EXPECT_TRUE(bins.insert(0.6, 0.2, 0.05, 0.5, 0.1745));   // next in x
  EXPECT_TRUE(bins.insert(-0.1, 0.2, 0.05, 0.5, 0.1745));  // negative x is its own bin
  EXPECT_TRUE(bins.insert(0.1, 0.1, -0.01, 0.5, 0.1745));  // negative yaw too
  EXPECT_EQ(bins.count(), 4);
  bins.clear();
  EXPECT_EQ(bins.count(), 0);
  EXPECT_TRUE(bins.insert(0.1, 0.1, 0.01, 0.5, 0.1745));
}

TEST(KldBins, HoldsItsCapacityOfDistinctBins) {
  KldBins bins(1000);
  for (int i = 0; i < 1000; ++i) EXPECT_TRUE(bins.insert(i * 0.5, (i % 7) * 0.5, 0.0, 0.5, 0.17));
  EXPECT_EQ(bins.count(), 1000);
  for (int i = 0; i < 1000; ++i) EXPECT_FALSE(bins.insert(i * 0.5, (i % 7) * 0.5, 0.0, 0.5, 0.17));
  EXPECT_EQ(bins.count(), 1000);
}

}  // namespace
}  // namespace safenav::localization
