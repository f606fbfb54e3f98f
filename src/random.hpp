#pragma once
// Counter-based random numbers: every draw is a function of (seed, stream, index) alone
// (SplitMix64), so a seed gives the same sequence on every platform and whatever else was
// drawn before, and parallel or resumed runs draw the same numbers.

#include <cmath>
#include <cstdint>

namespace ftstune {

inline std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

/// A stream of draws keyed by (seed, stream, index).
class CounterRng {
 public:
  CounterRng(std::uint64_t seed, std::uint64_t stream, std::uint64_t index)
      : state_(splitmix64(seed ^ splitmix64(stream ^ splitmix64(index)))) {}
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
  std::uint64_t state_;
};

}  // namespace ftstune
