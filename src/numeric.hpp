#pragma once
// Scalar helpers shared by the templated model and laws (double, ceres::Jet, Taylor2).

#include <cmath>
#include <limits>
#include <type_traits>

#include <Eigen/Core>

#include "src/lanes.hpp"
#include "src/pow_core.hpp"

namespace ftstune {

/// Machine epsilon of double, the unit of every rounding threshold.
inline constexpr double kEps = std::numeric_limits<double>::epsilon();

/// x^q for x >= 0, returning exactly 0 at x <= 0 so that neither the value nor a
/// Jet derivative (q x^{q−1}) is evaluated at zero. Per lane for a lane type: lanes with
/// x <= 0 get 0 and evaluate pow at 1 instead (NaN is not <= 0: pow(NaN, q) = NaN, as before).
/// Customisation point: the laws call pow_q unqualified (keep every call so), so an interval
/// scalar supplies a branch-free overload found by argument-dependent lookup
/// (certify/interval.hpp); without one, the branch below is undecided on a box touching 0.
template <class T>
T pow_q(const T& x, const T& q) {
  if constexpr (std::is_same_v<T, double>) {
    return x <= 0 ? 0.0 : pow_pos(x, q);  // ftstune's own pow (src/pow_core.hpp), as the lanes'
  } else {
    using std::pow;
    const mask_t<T> nonpos = x <= T(0);
    if (all(nonpos)) return T(0);
    if (none(nonpos)) return pow(x, q);
    return where(nonpos, T(0), T(pow(where(nonpos, T(1), x), q)));
  }
}

/// Every coefficient finite (works for Jet and Taylor2 through their isfinite).
template <class D>
bool all_finite(const Eigen::MatrixBase<D>& X) {
  using std::isfinite;
  for (Eigen::Index i = 0; i < X.size(); ++i)
    if (!isfinite(X(i))) return false;
  return true;
}

}  // namespace ftstune
