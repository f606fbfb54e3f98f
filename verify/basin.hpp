#pragma once
// Convergence of the attitude from initial attitudes spread over SO(3): Remark 5.1 claims an
// almost global domain of attraction of (Q, ω) = (I, 0), Corollary 6.1 convergence into N.
// Each sample replaces the problem's R0 by a Haar-uniform rotation (Shoemake's method from
// (seed, index) alone, so the set is the same on every platform and thread count) and keeps
// the rest of the initial state; the run is then classed by where its attitude error ends.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "src/problem.hpp"
#include "verify/tolerance.hpp"

namespace ftstune {

/// A Haar-uniform rotation from (seed, index): Shoemake's unit quaternion
/// (√(1−u1) sin 2πu2, √(1−u1) cos 2πu2, √u1 sin 2πu3, √u1 cos 2πu3) with u uniform in [0, 1)³.
Mat3d haar_rotation(std::uint64_t seed, long index);

/// The critical points of <I − Q, K> (Remark 5.1): I, diag(1,−1,−1), diag(−1,1,−1), diag(−1,−1,1).
std::array<Mat3d, 4> morse_critical_points();
std::string critical_point_name(int i);

struct AttitudeSampling {
  int count = 64;            // initial attitudes (0: none)
  std::uint64_t seed = 1;
  double s_max = 0.1, psi_max = 0.5;  // N (81)
  double enter_by = 0.8;     // "into N": in N around I from this fraction of T to the end
  double theta_reached = 0.1;  // rad: an equilibrium is reached when the final attitude error to it is below
  int threads = 1;
};

/// Where the attitude error Q = R_dᵀR of each sample ends.
struct AttitudeBasin {
  int count = 0;
  std::uint64_t seed = 0;
  int into_N = 0;                    // in N around I over the final stretch (Corollary 6.1)
  std::array<int, 4> reached{};      // final angle to each critical point below theta_reached
  int none = 0;                      // completed, no critical point within theta_reached
  int failed = 0;                    // the rollout stopped (diverged, singular, non_finite)
  std::string first_failure;         // its status and message (empty: none)
  std::vector<int> failed_samples;   // indices of the failed samples (the first 10)
};

/// The problem's scheme (LGVI model) from `s.count` Haar-uniform initial attitudes.
AttitudeBasin attitude_basin(const Problem& pb, Scheme scheme, const AttitudeSampling& s);

}  // namespace ftstune
