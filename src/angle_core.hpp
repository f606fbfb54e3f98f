#pragma once
// atan2(s, c) for s >= 0 in plain double arithmetic, the same operations for one double and for
// a SIMD lane (batch/lane.hpp): the attitude error angle (eq 96, src/so3.hpp) without calling
// libm lane by lane (batch/lane.hpp). Within 2 ulp of the exact angle (tests/test_pow.cpp; glibc's
// atan2 is correctly rounded, so the two differ in the last bit or two).
//
//   t = min(s, |c|)/max(s, |c|) in [0, 1];  k = round(8t), t_k = k/8;
//   atan t = atan t_k + atan u,  u = (t − t_k)/(1 + t t_k),  |u| ≤ 1/16  (atan t_k: a table);
//   atan u = u − u³/3 + ... − u¹⁵/15 (the first term left out is below 1e-20 of u);
//   θ = π/2 − atan t where s > |c|, then π − θ where c < 0 (π/2 and π in two doubles).

#include "src/lanes.hpp"
#include "src/pow_core.hpp"

namespace ftstune::powcore {

inline constexpr double kPi2Hi = 0x1.921fb54442d18p+0;   // π/2 = kPi2Hi + kPi2Lo
inline constexpr double kPi2Lo = 0x1.1a62633145c07p-54;
inline constexpr double kPiHi = 0x1.921fb54442d18p+1;    // π = kPiHi + kPiLo
inline constexpr double kPiLo = 0x1.1a62633145c07p-53;

/// atan2(s, c) for s >= 0, (s, c) ≠ (0, 0), both finite.
template <class T, class O = PowOps<T>>
T angle_core(const T& s, const T& c) {
  using I = typename O::I;
  using std::abs;
  const T ac = abs(c);
  const auto swap = s > ac;
  const T t = where(swap, ac, s) / where(swap, s, ac);  // [0, 1]
  T kd = t * T(8) + T(kShift);  // round(8t) in the low bits
  const I k = O::band(O::bits(kd), O::splat(15));
  kd = kd - T(kShift);
  const T tk = kd * T(0.125);
  const T u = (t - tk) / (T(1) + t * tk);
  const T u2 = u * u;
  const T p = u * u2 *
              (T(-1.0 / 3) + u2 * (T(1.0 / 5) + u2 * (T(-1.0 / 7) + u2 * (T(1.0 / 9) + u2 * (T(-1.0 / 11) +
                                                                                         u2 * (T(1.0 / 13) + u2 * T(-1.0 / 15)))))));
  const I k2 = O::add(k, k);
  const T hi = O::lookup(kAtanTable, k2);
  const T lo = O::lookup(kAtanTable, O::add(k2, O::splat(1)));
  // atan t = x_hi + x_lo (Fast2Sum: |hi| ≥ |u| where k ≥ 1; hi = 0 where k = 0)
  const T x_hi = hi + u;
  const T x_lo = (hi - x_hi) + u + (p + lo);
  const T r_hi = where(swap, T(T(kPi2Hi) - x_hi), x_hi);
  const T r_lo = where(swap, T(T(kPi2Lo) - x_lo), x_lo);
  const auto neg = c < T(0);
  const T th_hi = where(neg, T(T(kPiHi) - r_hi), r_hi);
  const T th_lo = where(neg, T(T(kPiLo) - r_lo), r_lo);
  return th_hi + th_lo;
}

}  // namespace ftstune::powcore
