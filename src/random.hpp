#pragma once
// Counter-based random numbers: every draw is a function of (seed, stream, index) alone
// (SplitMix64), so a seed gives the same sequence on every platform and whatever else was
// drawn before, and parallel or resumed runs draw the same numbers.

#include <cmath>
#include <cstdint>

#include "src/so3.hpp"

namespace ftstune {

/// SplitMix64's increment (Steele, Lea & Flood 2014): 2^64 / φ, odd.
inline constexpr std::uint64_t kSplitMix64Gamma = 0x9E3779B97F4A7C15ULL;

/// SplitMix64's output function alone (Stafford's Mix13 constants).
inline constexpr std::uint64_t splitmix64_mix(std::uint64_t x) {
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

/// One SplitMix64 step from state x: mix(x + γ).
inline constexpr std::uint64_t splitmix64(std::uint64_t x) { return splitmix64_mix(x + kSplitMix64Gamma); }

/// A stream of draws keyed by (seed, stream, index).
class CounterRng {
 public:
  CounterRng(std::uint64_t seed, std::uint64_t stream, std::uint64_t index)
      : state_(splitmix64(seed ^ splitmix64(stream ^ splitmix64(index)))) {}
  /// The stream that starts after the raw state `state` (callers that key their own state).
  static CounterRng from_state(std::uint64_t state) { return CounterRng(state); }
  std::uint64_t next() { return state_ = splitmix64(state_); }
  /// Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  /// Standard normal (Box–Muller; the second value is discarded so a draw is two uniforms).
  double normal() {
    const double u1 = 1.0 - uniform();  // (0, 1]
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
  }

 private:
  explicit CounterRng(std::uint64_t state) : state_(state) {}
  std::uint64_t state_;
};

/// A point uniform in the unit ball, by rejection from the cube [-1, 1)³ (acceptance π/6,
/// + − × only: the same bits on every IEEE platform); after 64 rejections (probability
/// (1 − π/6)^64 ≈ 3e-21) the centre.
template <class Rng>
Vec3d uniform_in_unit_ball(Rng& rng) {
  for (int attempt = 0; attempt < 64; ++attempt) {
    Vec3d x;
    for (int i = 0; i < 3; ++i) x(i) = 2.0 * rng.uniform() - 1.0;
    if (x.squaredNorm() <= 1.0) return x;
  }
  return Vec3d::Zero();
}

}  // namespace ftstune
