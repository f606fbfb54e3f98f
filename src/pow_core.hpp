#pragma once
// x^y for x > 0 in plain double arithmetic, the same operations for one double and for a SIMD
// lane of doubles (batch/lane.hpp), so the lanes are bitwise the scalar rollout without calling
// libm lane by lane (batch/lane.hpp). The laws' fractional powers (pow_q, src/numeric.hpp) use it.
//
// The classic table-driven design of a correctly rounded-in-practice pow:
//   x = 2^k z, z in [0x1.69555p-1, 0x1.69555p0) split into 128 subintervals by 7 bits of z;
//   log x = k ln2 + log c + log1p(z/c − 1), c near the subinterval's centre with 1/c = m/128 or
//   m/256 (so z/c − 1 is exact in a split form), log c in two doubles (generated with 113-bit
//   logarithms, src/pow_tables.hpp), log1p by its Taylor series to r^10 (|r| < 0.00575: the
//   first neglected term is below 2^-78 of log x where c = 1 and log x ≈ r); log x carried as
//   hi + lo (measured: within 2^-68 of log x relatively);
//   y log x = ehi + elo exactly enough (Dekker's split, no FMA: the build has -ffp-contract=off);
//   e^t = 2^(j/128 + n) (1 + r + r²/2 + ... + r⁶/720), |r| ≤ ln2/256, 2^(j/128) from a table.
// Measured against libquadmath's powq (tests/test_pow.cpp): below 0.52 ulp over the laws'
// arguments (y in (0, 1), x from 3e-33 to 7e10) and over x within 0.6 % of 1 with |y log x| up
// to 700 (y ~ 1e5), where the error is |y log x| times that of log x. Only finite x ≥ DBL_MIN
// with |y log x| < 700 take this path; everything else (subnormal x, 0, inf, NaN, results near
// over- or underflow) is std::pow's, decided per value, so a lane and the scalar make the same
// choice.

#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "src/pow_layout.hpp"
// kLogTable[kLogN] (LogEntry) and kExpTable[2 kExpN]: 2^(j/128) = H (1 + T), [2j] the bits of T,
// [2j+1] the bits of H minus j << 45
#include "src/pow_tables.hpp"

namespace ftstune::powcore {

inline constexpr double kLn2hi = 0x1.62e42fefa38p-1;    // ln 2 to 2^-42 (k ln2hi exact, |k| ≤ 1024)
inline constexpr double kLn2lo = 0x1.ef35793c7673p-45;  // ln 2 − kLn2hi
inline constexpr double kInvLn2N = 0x1.71547652b82fep0 * kExpN;  // 128 / ln 2
inline constexpr double kNegLn2hiN = -0x1.62e42fefap-8;  // −ln2/128 to 36 bits (kd · it exact)
inline constexpr double kNegLn2loN = -0x1.cf79abc9e3b3ap-47;
inline constexpr double kShift = 0x1.8p52;  // adding it rounds to an integer in the low bits
inline constexpr double kMaxExponent = 700;  // |y log x| below this: a normal result, no overflow

/// Operations on T and its 64-bit integer counterpart I that the algorithm needs; the scalar
/// ones here, the lane ones in batch/lane.hpp.
template <class T>
struct PowOps;

template <>
struct PowOps<double> {
  using I = std::int64_t;
  using M = bool;
  static I bits(double x) {
    I i;
    std::memcpy(&i, &x, sizeof i);
    return i;
  }
  static double from_bits(I i) {
    double x;
    std::memcpy(&x, &i, sizeof x);
    return x;
  }
  static I srl(I i, int n) { return static_cast<I>(static_cast<std::uint64_t>(i) >> n); }  // logical
  static I shl(I i, int n) { return static_cast<I>(static_cast<std::uint64_t>(i) << n); }
  static I add(I a, I b) { return static_cast<I>(static_cast<std::uint64_t>(a) + static_cast<std::uint64_t>(b)); }
  static I sub(I a, I b) { return static_cast<I>(static_cast<std::uint64_t>(a) - static_cast<std::uint64_t>(b)); }
  static I band(I a, I b) { return a & b; }
  static I bxor(I a, I b) { return a ^ b; }
  static I splat(std::int64_t c) { return c; }
  static double to_double(I i) { return static_cast<double>(i); }
  static double lookup(const double* table, I i) { return table[i]; }
  static void log_entry(I i, double& invc, double& logc, double& logctail) {
    const LogEntry& e = kLogTable[i];
    invc = e.invc, logc = e.logc, logctail = e.logctail;
  }
  static void exp_entry(I j, double& tail, I& sbits) {
    tail = from_bits(static_cast<I>(kExpTable[2 * j]));
    sbits = static_cast<I>(kExpTable[2 * j + 1]);
  }
};

/// log x as hi + lo, for x normal, positive and finite (bits ix).
template <class T, class O = PowOps<T>>
void log_hi_lo(const typename O::I& ix, T& hi_out, T& lo_out) {
  using I = typename O::I;
  const I tmp = O::sub(ix, O::splat(kOff));
  const I i = O::band(O::srl(tmp, 52 - 7), O::splat(kLogN - 1));
  const I k = O::sub(O::bxor(O::srl(tmp, 52), O::splat(0x800)), O::splat(0x800));  // tmp's top 12 bits, signed
  const I iz = O::sub(ix, O::band(tmp, O::splat(static_cast<std::int64_t>(0xfffULL << 52))));
  const T z = O::from_bits(iz);
  const T kd = O::to_double(k);
  T invc, logc, logctail;
  O::log_entry(i, invc, logc, logctail);
  // r = z/c − 1 as rhi + rlo, each product exact: zhi has 21 bits, 1/c at most 9
  const T zhi = O::from_bits(O::band(O::add(iz, O::splat(1LL << 31)), O::splat(static_cast<std::int64_t>(~0ULL << 32))));
  const T zlo = z - zhi;
  const T rhi = zhi * invc - T(1);
  const T rlo = zlo * invc;
  const T r = rhi + rlo;
  // k ln2 + log c + r, exact in t1 (k ln2hi and log c are short) and compensated in lo2
  const T t1 = kd * T(kLn2hi) + logc;
  const T t2 = t1 + r;
  const T lo1 = kd * T(kLn2lo) + logctail;
  const T lo2 = t1 - t2 + r;
  // − r²/2: rhi² is exact (rhi has ≤ 21 bits), rlo's share separately
  const T ar = T(-0.5) * r;
  const T ar2 = r * ar;
  const T ar3 = r * ar2;
  const T arhi = T(-0.5) * rhi;
  const T arhi2 = rhi * arhi;
  const T hi = t2 + arhi2;
  const T lo3 = rlo * (ar + arhi);
  const T lo4 = t2 - hi + arhi2;
  // log1p(r) − r + r²/2 = r³/3 − r⁴/4 + ... − r¹⁰/10, in powers of ar2 = −r²/2
  const T p = ar3 * (T(-2.0 / 3) + r * T(0.5) +
                     ar2 * (T(0.8) + r * T(-2.0 / 3) +
                            ar2 * (T(-8.0 / 7) + r * T(1) + ar2 * (T(16.0 / 9) + r * T(-1.6)))));
  const T lo = lo1 + lo2 + lo3 + lo4 + p;
  const T y = hi + lo;
  hi_out = y;
  lo_out = hi - y + lo;
}

/// e^(x + xtail) for |x| < kMaxExponent, |xtail| ≪ |x| ulp-wise.
template <class T, class O = PowOps<T>>
T exp_hi_lo(const T& x, const T& xtail) {
  using I = typename O::I;
  const T z = T(kInvLn2N) * x;
  T kd = z + T(kShift);  // round(z) in the low bits
  const I ki = O::bits(kd);
  kd = kd - T(kShift);
  T r = x + kd * T(kNegLn2hiN) + kd * T(kNegLn2loN);  // x − kd ln2/128, |r| ≤ ln2/256
  r = r + xtail;
  T tail;
  I sbits;
  O::exp_entry(O::band(ki, O::splat(kExpN - 1)), tail, sbits);
  sbits = O::add(sbits, O::shl(ki, 52 - 7));
  const T r2 = r * r;
  const T tmp = tail + r + r2 * (T(0.5) + r * T(1.0 / 6)) +
                r2 * r2 * (T(1.0 / 24) + r * T(1.0 / 120) + r2 * T(1.0 / 720));
  const T scale = O::from_bits(sbits);
  return scale + scale * tmp;
}

/// x^y where `ok` (x normal positive finite, |y log x| < 700); elsewhere a value to discard.
template <class T, class O = PowOps<T>>
T pow_core(const T& x, const T& y, typename O::M& ok) {
  using I = typename O::I;
  const I ix = O::bits(x);
  T lhi, llo;
  log_hi_lo<T, O>(ix, lhi, llo);
  // y (lhi + llo) as ehi + elo: 26-bit halves multiply exactly
  const I mask27 = O::splat(static_cast<std::int64_t>(~0ULL << 27));
  const T yhi = O::from_bits(O::band(O::bits(y), mask27));
  const T ylo = y - yhi;
  const T lh = O::from_bits(O::band(O::bits(lhi), mask27));
  const T ll = lhi - lh + llo;
  const T ehi = yhi * lh;
  const T elo = ylo * lh + y * ll;
  using std::abs;
  ok = x >= T(DBL_MIN) && x <= T(DBL_MAX) && abs(ehi) < T(kMaxExponent);
  return exp_hi_lo<T, O>(ehi, elo);
}

}  // namespace ftstune::powcore

namespace ftstune {

/// x^y: the table-driven path above for normal positive x with a normal result, std::pow
/// elsewhere. The same bits as the lane version (batch/lane.hpp, exact mode).
inline double pow_pos(double x, double y) {
  bool ok;
  const double r = powcore::pow_core<double>(x, y, ok);
  return ok ? r : std::pow(x, y);
}

}  // namespace ftstune
