#pragma once
// Fast seeded random numbers for the simulated laser's noise: xoshiro256++ (Blackman & Vigna,
// "Scrambled linear pseudorandom number generators", 2021) seeded through splitmix64, and a
// 128-layer ziggurat normal sampler (Marsaglia & Tsang 2000, in Doornik's 2005 "ZIGNOR" form).
// std::normal_distribution on std::mt19937_64 cost ~35 us per 1081-beam scan; this costs ~3 ns
// per sample. Deterministic: the same seed gives the same sequence on every platform (integer
// arithmetic; the ziggurat's tables are computed once with std::exp/std::log/std::sqrt).

#include <array>
#include <cmath>
#include <cstdint>

namespace safenav::maps {

/// splitmix64 step: expands one 64-bit seed into well-mixed state words.
inline std::uint64_t splitmix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/// xoshiro256++: 256-bit state, period 2^256 - 1, passes BigCrush; 64 bits per call.
class Xoshiro256pp {
 public:
  explicit Xoshiro256pp(std::uint64_t seed = 1) { reseed(seed); }

  /// Fills the state from splitmix64(seed): never all zero (splitmix64 is a bijection of a
  /// counter, so four consecutive outputs cannot all be 0).
  void reseed(std::uint64_t seed) {
    for (std::uint64_t& w : s_) w = splitmix64(seed);
  }

  std::uint64_t operator()() {
    const std::uint64_t result = rotl(s_[0] + s_[3], 23) + s_[0];
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }

  /// Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>((*this)() >> 11) * 0x1.0p-53; }
  /// Uniform in (0, 1]: safe to take the logarithm of.
  double uniform_positive() { return static_cast<double>(((*this)() >> 11) + 1) * 0x1.0p-53; }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::array<std::uint64_t, 4> s_{};
};

/// Standard normal samples by the ziggurat method: 128 equal-area layers under exp(-x^2/2);
/// ~99 % of samples cost one 64-bit draw, one multiply and one compare.
class ZigguratNormal {
 public:
  /// One N(0, 1) sample.
  double operator()(Xoshiro256pp& rng) const {
    const Tables& t = tables();
    for (;;) {
      const std::uint64_t bits = rng();
      // Bits 0-6 pick the layer, bits 11-63 the position: disjoint, so independent.
      const int i = static_cast<int>(bits & (kLayers - 1));
      const double u = static_cast<double>(bits >> 11) * 0x1.0p-52 - 1.0;  // [-1, 1)
      if (std::abs(u) < t.ratio[i]) return u * t.x[i];  // inside the layer's core rectangle
      if (i == 0) return tail(rng, u < 0.0);
      // The layer's wedge beyond x[i + 1]: accept under the density.
      const double x = u * t.x[i];
      const double f_outer = std::exp(-0.5 * (t.x[i] * t.x[i] - x * x));          // f(x_i)/f(x)
      const double f_inner = std::exp(-0.5 * (t.x[i + 1] * t.x[i + 1] - x * x));  // f(x_i+1)/f(x)
      if (f_inner + rng.uniform() * (f_outer - f_inner) < 1.0) return x;
    }
  }

  static constexpr int kLayers = 128;
  /// Start of the tail: the base layer is [0, R] x [0, f(R)] plus the tail beyond R.
  static constexpr double kTailStart = 3.442619855899;
  /// Area of each layer (of the unnormalised density exp(-x^2/2), one side).
  static constexpr double kLayerArea = 9.91256303526217e-3;

 private:
  struct Tables {
    std::array<double, kLayers + 1> x{};  ///< layer right edges, x[0] = V / f(R) > x[1] = R
    std::array<double, kLayers> ratio{};  ///< x[i + 1] / x[i]: the core's share of layer i
  };

  static const Tables& tables() {
    static const Tables t = [] {
      Tables r;
      double f = std::exp(-0.5 * kTailStart * kTailStart);
      r.x[0] = kLayerArea / f;
      r.x[1] = kTailStart;
      r.x[kLayers] = 0.0;
      for (int i = 2; i < kLayers; ++i) {
        // Layer i - 1 spans heights f(x[i-1]) .. f(x[i]) with area V = x[i-1] (f(x[i]) - f).
        r.x[i] = std::sqrt(-2.0 * std::log(kLayerArea / r.x[i - 1] + f));
        f = std::exp(-0.5 * r.x[i] * r.x[i]);
      }
      for (int i = 0; i < kLayers; ++i) r.ratio[i] = r.x[i + 1] / r.x[i];
      return r;
    }();
    return t;
  }

  /// Marsaglia's exact tail sampler for |x| > R.
  static double tail(Xoshiro256pp& rng, bool negative) {
    double x = 0.0;
    double y = 0.0;
    do {
      x = -std::log(rng.uniform_positive()) / kTailStart;
      y = -std::log(rng.uniform_positive());
    } while (y + y < x * x);
    return negative ? -(kTailStart + x) : kTailStart + x;
  }
};

}  // namespace safenav::maps
