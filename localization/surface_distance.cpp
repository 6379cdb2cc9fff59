#include "localization/surface_distance.hpp"

#include <algorithm>
#include <limits>

namespace safenav::localization {
namespace {

/// 1-D squared distance transform: d[q] = min_p (q - p)^2 + f[p] over the n samples of f, with
/// v (n) and z (n + 1) as scratch. Samples at kNoSeed are left out (they never win, and leaving
/// them out keeps 1e30 - 1e30 out of the arithmetic).
void transform_1d(const float* f, int n, float* d, int* v, double* z) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  int k = -1;
  for (int q = 0; q < n; ++q) {
    if (f[q] >= kNoSeed) continue;
    if (k < 0) {
      k = 0;
      v[0] = q;
      z[0] = -kInf;
      z[1] = kInf;
      continue;
    }
    double s = 0.0;
    for (;;) {  // ends at k = 0 at the latest, since z[0] = -inf
      const int p = v[k];
      s = ((f[q] + double(q) * q) - (f[p] + double(p) * p)) / (2.0 * (q - p));
      if (s > z[k]) break;
      --k;
    }
    ++k;
    v[k] = q;
    z[k] = s;
    z[k + 1] = kInf;
  }
  if (k < 0) {
    std::fill(d, d + n, kNoSeed);
    return;
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (z[k + 1] < q) ++k;
    const double dq = q - v[k];
    d[q] = static_cast<float>(dq * dq + f[v[k]]);
  }
}

}  // namespace

std::vector<float> squared_distance_to_seeds(std::span<const std::uint8_t> seeds, int width,
                                             int height) {
  const std::size_t w = static_cast<std::size_t>(width);
  const std::size_t h = static_cast<std::size_t>(height);
  std::vector<float> out(w * h, kNoSeed);
  const int n = std::max(width, height);
  std::vector<float> f(n), d(n);
  std::vector<double> z(n + 1);
  std::vector<int> v(n);
  // Columns first: the squared vertical distance to the nearest seed of the column.
  for (std::size_t c = 0; c < w; ++c) {
    for (std::size_t r = 0; r < h; ++r) f[r] = seeds[r * w + c] != 0 ? 0.0f : kNoSeed;
    transform_1d(f.data(), height, d.data(), v.data(), z.data());
    for (std::size_t r = 0; r < h; ++r) out[r * w + c] = d[r];
  }
  // Then rows over those column distances.
  for (std::size_t r = 0; r < h; ++r) {
    std::copy_n(out.begin() + static_cast<std::ptrdiff_t>(r * w), w, f.begin());
    transform_1d(f.data(), width, d.data(), v.data(), z.data());
    std::copy_n(d.begin(), w, out.begin() + static_cast<std::ptrdiff_t>(r * w));
  }
  return out;
}

}  // namespace safenav::localization
