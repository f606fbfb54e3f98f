#pragma once
// MpInterval: an interval scalar on MPFI (arbitrary-precision intervals with outward
// rounding), at a precision set per thread, for the independent re-check of a certificate
// (certify --check). It shares no arithmetic with Interval (interval.hpp): every operation,
// elementary functions included, is MPFI's, at `precision()` bits (default 128); pow is
// exp(y log x). Comparisons follow Interval's contract: a certain answer, or an undecided
// event in eval_flags() (then the evaluation is discarded). Division by an interval that
// contains 0, sqrt/log of a (partly) negative argument: a domain event.
//
// The core's customisation points (rodrigues_coefficients, pow_q, z_K) and psi_decrease have
// MpInterval overloads below, computed from the same mathematics as interval_core.hpp's
// (series with a remainder bound, monotonicity corners) but in MPFI.

#include <mpfi.h>

#include <Eigen/Core>
#include <iosfwd>
#include <string>

#include "certify/interval.hpp"  // EvalFlags
#include "src/so3.hpp"

namespace ftstune {
namespace certify {

class MpInterval {
 public:
  /// Bits of the values created from now on by the calling thread (>= 64). Returns the old one.
  static long set_precision(long bits);
  static long precision();

  MpInterval();  // the point 0
  MpInterval(double x);  // NOLINT: the point x (exact); NaN: entire and a domain event
  MpInterval(int x) : MpInterval(static_cast<double>(x)) {}  // NOLINT
  MpInterval(double lo, double hi);
  MpInterval(const MpInterval& o);
  MpInterval(MpInterval&& o) noexcept;
  MpInterval& operator=(const MpInterval& o);
  MpInterval& operator=(MpInterval&& o) noexcept;
  ~MpInterval();

  static MpInterval entire();

  /// The bounds rounded outward to double.
  double lo_down() const;
  double hi_up() const;
  bool bounded() const;
  /// Signs of the bounds (exact).
  int lo_sign() const;  // sign of the lower bound
  int hi_sign() const;
  /// The lower / upper bound as a point interval (exact).
  MpInterval lower_point() const;
  MpInterval upper_point() const;
  /// [lo of a, hi of b]; entire and a domain event when that is empty.
  static MpInterval join(const MpInterval& lo_of, const MpInterval& hi_of);
  /// The bounds compared with a double: lo > c, hi <= c, ...
  bool lo_gt(double c) const;
  bool lo_ge(double c) const;
  bool hi_lt(double c) const;
  bool hi_le(double c) const;

  MpInterval& operator+=(const MpInterval& o) { return *this = *this + o; }
  MpInterval& operator-=(const MpInterval& o) { return *this = *this - o; }
  MpInterval& operator*=(const MpInterval& o) { return *this = *this * o; }
  MpInterval& operator/=(const MpInterval& o) { return *this = *this / o; }

  friend MpInterval operator+(const MpInterval& a) { return a; }
  friend MpInterval operator-(const MpInterval& a);
  friend MpInterval operator+(const MpInterval& a, const MpInterval& b);
  friend MpInterval operator-(const MpInterval& a, const MpInterval& b);
  /// a * b; the square when a and b are one object.
  friend MpInterval operator*(const MpInterval& a, const MpInterval& b);
  friend MpInterval operator/(const MpInterval& a, const MpInterval& b);
  friend bool operator<(const MpInterval& a, const MpInterval& b);
  friend bool operator>(const MpInterval& a, const MpInterval& b) { return b < a; }
  friend bool operator<=(const MpInterval& a, const MpInterval& b);
  friend bool operator>=(const MpInterval& a, const MpInterval& b) { return b <= a; }
  friend bool operator==(const MpInterval& a, const MpInterval& b);
  friend bool operator!=(const MpInterval& a, const MpInterval& b);

  friend std::ostream& operator<<(std::ostream& os, const MpInterval& x);
  friend MpInterval sqr(const MpInterval& a);
  friend MpInterval hull(const MpInterval& a, const MpInterval& b);
  friend MpInterval intersect(const MpInterval& a, const MpInterval& b);
  friend MpInterval abs(const MpInterval& x);
  friend MpInterval sqrt(const MpInterval& x);
  friend MpInterval exp(const MpInterval& x);
  friend MpInterval log(const MpInterval& x);
  friend MpInterval sin(const MpInterval& x);
  friend MpInterval cos(const MpInterval& x);
  friend MpInterval atan2(const MpInterval& y, const MpInterval& x);
  /// x^y = exp(y log x) for x > 0; x touching 0 with y > 0: [0, sup]; negative x: domain event.
  friend MpInterval pow(const MpInterval& x, const MpInterval& y);
  /// ftstune::pow_q: 0 for x <= 0, x^y for x > 0 (y > 0), no branch.
  friend MpInterval pow_q(const MpInterval& x, const MpInterval& y);
  friend bool isfinite(const MpInterval& x);  // true when bounded, else undecided
  friend bool isnan(const MpInterval&) { return false; }

 private:
  struct Raw {};
  explicit MpInterval(Raw);  // initialised, value unset
  mpfi_t v_;
  bool live_ = true;
};

/// Sets the thread's precision for a scope, restoring the previous one.
class PrecisionScope {
 public:
  explicit PrecisionScope(long bits) : old_(MpInterval::set_precision(bits)) {}
  ~PrecisionScope() { MpInterval::set_precision(old_); }
  PrecisionScope(const PrecisionScope&) = delete;
  PrecisionScope& operator=(const PrecisionScope&) = delete;

 private:
  long old_;
};

/// Overloads of the core's customisation points and of psi_decrease (interval_core.hpp) on
/// MpInterval. Non-templates: preferred to the core's templates, found by ADL.
void rodrigues_coefficients(const MpInterval& theta2, MpInterval& A, MpInterval& B);
Vec3<MpInterval> z_K(const Vec3<MpInterval>& s, const MpInterval& q);
MpInterval psi_decrease(const MpInterval& x, const MpInterval& q, const MpInterval& Gamma);

}  // namespace certify
}  // namespace ftstune

namespace Eigen {
template <>
struct NumTraits<ftstune::certify::MpInterval> : NumTraits<double> {
  typedef ftstune::certify::MpInterval Real;
  typedef ftstune::certify::MpInterval NonInteger;
  typedef ftstune::certify::MpInterval Nested;
  typedef ftstune::certify::MpInterval Literal;
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    RequireInitialization = 1,
    ReadCost = 10,
    AddCost = 100,
    MulCost = 200
  };
};
}  // namespace Eigen
