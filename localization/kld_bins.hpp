#pragma once
// KLD sampling (Fox 2003): how many particles keep the error of the sampled distribution under
// epsilon with probability given by z, from the number k of histogram bins the particles fill.

#include <cstdint>
#include <vector>

namespace safenav::localization {

/// Fox's bound: (k - 1) / (2 eps) * (1 - 2 / (9 (k - 1)) + sqrt(2 / (9 (k - 1))) z)^3 [particles];
/// 1 for k <= 1 (a single bin needs no spread).
double kld_bound(int k, double epsilon, double z);

/// The set of occupied (x, y, yaw) bins, with a fixed capacity chosen at construction:
/// insert() and clear() never allocate (open addressing, linear probing).
class KldBins {
 public:
  /// Room for at least `max_bins` distinct bins.
  explicit KldBins(int max_bins);

  void clear();
  /// Adds the bin of (x, y, yaw); true if it was new. Beyond capacity (cannot happen when
  /// max_bins >= the number of insertions) new bins are counted but not stored.
  bool insert(double x, double y, double yaw, double bin_xy, double bin_yaw);
  int count() const { return count_; }

 private:
  std::vector<std::uint64_t> keys_;  ///< 0 = empty slot (keys are made non-zero)
  std::uint64_t mask_{0};
  int count_{0};
};

}  // namespace safenav::localization
