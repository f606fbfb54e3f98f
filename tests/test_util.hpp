#pragma once
// Helpers shared by the tests: a portable fixed-seed random stream (SplitMix64, the same
// sequence on every platform) and the paths of the problems/ files.

#include <cstdint>
#include <string>

#include "src/disturbance.hpp"
#include "src/so3.hpp"

namespace ftstune::test {

struct Rng {
  std::uint64_t s;
  double uniform01() {
    s = Disturbance::splitmix64(s);
    return static_cast<double>(s >> 11) * 0x1.0p-53;
  }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform01(); }
  Vec3d vec(double a) { return Vec3d(uniform(-a, a), uniform(-a, a), uniform(-a, a)); }
};

inline std::string problem_path(const std::string& name) { return std::string(FTSTUNE_SOURCE_DIR) + "/problems/" + name; }

}  // namespace ftstune::test
