#pragma once
// How the tables of src/pow_core.hpp are made (113-bit arithmetic, libquadmath): used by the
// generator (scripts/gen_pow_tables.cpp) and by the test that checks src/pow_tables.cpp.
// Not part of the library (it needs -lquadmath).

#include <quadmath.h>

#include <cstdint>
#include <cmath>
#include <cstring>

#include "src/pow_layout.hpp"

namespace ftstune::powcore {

inline double bits_to_double(std::uint64_t u) {
  double x;
  std::memcpy(&x, &u, sizeof x);
  return x;
}
inline std::uint64_t double_to_bits(double x) {
  std::uint64_t u;
  std::memcpy(&u, &x, sizeof u);
  return u;
}

/// Subinterval i of z: bit patterns kOff + i·2^45 ... kOff + (i+1)·2^45; c is near its centre with
/// 1/c = round(128/centre)/128 below 1 and round(256/centre)/256 above (at most 9 bits, so z/c − 1
/// splits exactly); log c = logc + logctail with logc a multiple of 2^-43 (k ln2hi + logc exact).
inline LogEntry log_entry(int i) {
  const double centre =
      bits_to_double(static_cast<std::uint64_t>(kOff) + (static_cast<std::uint64_t>(i) << 45) + (1ULL << 44));
  const double n = centre < 1 ? kLogN : 2 * kLogN;
  const double invc = std::nearbyint(n / centre) / n;
  const __float128 logc_exact = logq(1 / static_cast<__float128>(invc));  // log c = −log(1/c)
  const double logc = static_cast<double>(roundq(logc_exact * static_cast<__float128>(0x1p43)) / static_cast<__float128>(0x1p43));
  const double logctail = static_cast<double>(logc_exact - logc);
  return {invc, logc, logctail};
}

/// 2^(j/128) = H (1 + T) with H the nearest double: tail = bits of T, hi = bits of H − (j << 45).
inline void exp_entry(int j, std::uint64_t& tail, std::uint64_t& hi) {
  const __float128 e = exp2q(static_cast<__float128>(j) / kExpN);
  const double H = static_cast<double>(e);
  const double T = static_cast<double>((e - H) / H);
  tail = double_to_bits(T);
  hi = double_to_bits(H) - (static_cast<std::uint64_t>(j) << 45);
}

/// atan(k/8) = hi + lo, k = 0..8 (the attitude error angle, src/angle_core.hpp).
inline void atan_entry(int k, double& hi, double& lo) {
  const __float128 a = atanq(static_cast<__float128>(k) / 8);
  hi = static_cast<double>(a);
  lo = static_cast<double>(a - hi);
}

}  // namespace ftstune::powcore
