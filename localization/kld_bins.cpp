#include "localization/kld_bins.hpp"

#include <algorithm>
#include <bit>
#include <cmath>

namespace safenav::localization {

double kld_bound(int k, double epsilon, double z) {
  if (k <= 1) return 1.0;
  const double a = 2.0 / (9.0 * (k - 1));
  const double b = 1.0 - a + std::sqrt(a) * z;
  return (k - 1) / (2.0 * epsilon) * b * b * b;
}

KldBins::KldBins(int max_bins) {
  // Load factor <= 1/2 keeps probes short.
  const std::uint64_t slots =
      std::bit_ceil(static_cast<std::uint64_t>(max_bins < 1 ? 1 : max_bins) * 2);
  keys_.assign(slots, 0);
  mask_ = slots - 1;
}

void KldBins::clear() {
  std::fill(keys_.begin(), keys_.end(), 0);
  count_ = 0;
}

bool KldBins::insert(double x, double y, double yaw, double bin_xy, double bin_yaw) {
  // 21 bits per axis, offset so that negative indices stay distinct; the top bit keeps the key
  // non-zero.
  auto part = [](double v, double bin) {
    return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(v / bin)) + (1 << 20)) &
           0x1fffffu;
  };
  const std::uint64_t key =
      (1ULL << 63) | (part(x, bin_xy) << 42) | (part(y, bin_xy) << 21) | part(yaw, bin_yaw);
  std::uint64_t h = key * 0x9e3779b97f4a7c15ULL;
  h ^= h >> 29;
  for (std::uint64_t probe = 0; probe <= mask_; ++probe) {
    std::uint64_t& slot = keys_[(h + probe) & mask_];
    if (slot == key) return false;
    if (slot == 0) {
      slot = key;
      ++count_;
      return true;
    }
  }
  ++count_;  // table full: count it (never reached with the documented capacity)
  return true;
}

}  // namespace safenav::localization
