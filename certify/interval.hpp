#pragma once
// Interval: a rigorous interval scalar over double, usable as an Eigen scalar and as the
// scalar of ceres::Jet, so that the templated laws of the core (attitude_law.hpp, so3.hpp,
// gains.hpp, plant.hpp) run on it unchanged.
//
// Contract. An Interval [lo, hi] stands for an unknown real number x with lo <= x <= hi
// (lo < +inf, hi > -inf, lo <= hi; infinite bounds mean "unbounded", never the value inf).
// Every operation returns an interval that contains the exact real result of the operation
// applied to any reals in the operands (inclusion property). Soundness argument, per
// operation:
//
//  * +, -, *, /, sqrt (detail::*_down / *_up in interval.cpp): the hardware computes the
//    round-to-nearest result r (IEEE 754: correctly rounded); an error-free transformation
//    gives the sign of (exact - r) exactly: TwoSum for + and -, fma(a, b, -r) = ab - r for *,
//    fma(-r, b, a) = a - rb for /, fma(-r, r, x) = x - r^2 for sqrt. Those residuals are exact
//    when no underflow occurs; the code checks magnitudes (>= 2^-900) and otherwise widens
//    unconditionally by one ulp (std::nextafter), which is always sound because a correctly
//    rounded result is within one ulp of the exact one (also in the subnormal range). So
//    each bound is the exact result rounded in the required direction, and exact results
//    (0 + 0, 1 * x, x - x at a point) are not widened. Requires: round-to-nearest mode
//    (checked by rounding_mode_ok()), no -ffast-math, no FP contraction (-ffp-contract=off).
//    Overflow: a lower bound that overflows to +inf is replaced by DBL_MAX (and an upper
//    bound that overflows to -inf by -DBL_MAX). 0 * inf = 0 (set-based: 0 times any real).
//  * sin, cos, exp, log, atan, atan2: MPFI 1.5 (mpfi_sin, ...) at 53 bits of precision on
//    the exact double endpoints. MPFI computes outward-rounded enclosures from MPFR's
//    correctly rounded directed-rounding functions and handles extrema inside the box
//    (sin/cos periods, atan2's branch cut: atan2 over a box straddling the negative x-axis
//    is [-pi, pi]). The 53-bit endpoints are exact doubles.
//  * pow(x, y): x^y is monotone in x and in y separately on x > 0, so over a box its range
//    is attained at the four corners; each corner is computed by mpfr_pow with MPFR_RNDD /
//    MPFR_RNDU (correctly rounded). x^y for x < 0 is not real: the negative part is dropped
//    and a domain event is recorded (below). 0^y = 0 for y > 0, +inf for y < 0.
//  * No libm function is used for any bound.
//
// Branches. Comparisons (<, <=, >, >=, ==, !=, isfinite) return the answer when it holds
// for every pair of reals in the operands. When it does not (the intervals overlap), the
// comparison is *undecided*: it increments the thread-local counter eval_flags().undecided
// and returns false. The returned bool carries no meaning: whoever evaluates code on
// intervals must read the counter after the evaluation (FlagScope) and discard the result
// if it is non-zero (the branch-and-bound driver then splits the box, or leaves it
// undecided). Domain events (division by an interval containing 0, sqrt/log/pow of a
// possibly negative or zero argument outside the function's domain) increment
// eval_flags().domain; results with a domain event are discarded the same way.

#include <Eigen/Core>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <iosfwd>
#include <limits>

namespace ftstune {
namespace certify {

/// Counters of the current thread's evaluation: see the header comment.
struct EvalFlags {
  long undecided = 0;  // comparisons that were uncertain on the operands
  long domain = 0;     // operations applied (possibly) outside their domain
  bool clean() const { return undecided == 0 && domain == 0; }
};

/// The calling thread's counters.
EvalFlags& eval_flags();

/// Scoped evaluation: zeroes the thread's counters on entry, exposes the counters of the
/// code run inside, and on exit adds them back to the enclosing scope's counters.
class FlagScope {
 public:
  FlagScope() : saved_(eval_flags()) { eval_flags() = EvalFlags{}; }
  ~FlagScope() {
    EvalFlags& f = eval_flags();
    f.undecided += saved_.undecided;
    f.domain += saved_.domain;
  }
  FlagScope(const FlagScope&) = delete;
  FlagScope& operator=(const FlagScope&) = delete;
  const EvalFlags& flags() const { return eval_flags(); }
  bool clean() const { return eval_flags().clean(); }

 private:
  EvalFlags saved_;
};

/// True when the FPU rounds to nearest (the rounding code requires it).
bool rounding_mode_ok();

namespace detail {
inline constexpr double kInf = std::numeric_limits<double>::infinity();
/// The next double below / above x (x not NaN); the same as std::nextafter(x, ∓inf),
/// by integer arithmetic on the representation (IEEE 754 binary64).
inline double next_up(double x) {
  if (x == kInf || x != x) return x;
  if (x == 0) return std::numeric_limits<double>::denorm_min();
  std::uint64_t u;
  std::memcpy(&u, &x, sizeof u);
  u += (x > 0) ? 1 : -1;  // magnitude up for positive, down for negative
  std::memcpy(&x, &u, sizeof u);
  return x;
}
inline double next_down(double x) { return -next_up(-x); }
// Directed-rounding primitives on doubles (exact result rounded down / up).
double add_down(double a, double b);
double add_up(double a, double b);
double mul_down(double a, double b);
double mul_up(double a, double b);
double div_down(double a, double b);  // b != 0
double div_up(double a, double b);    // b != 0
double sqrt_down(double x);           // x >= 0
double sqrt_up(double x);             // x >= 0
inline void note_undecided() { ++eval_flags().undecided; }
inline void note_domain() { ++eval_flags().domain; }
}  // namespace detail

class Interval {
 public:
  Interval() : lo_(0), hi_(0) {}
  /// The point x (implicit: constants like T(2) in the templated laws).
  Interval(double x) : lo_(x), hi_(x) {  // NOLINT(google-explicit-constructor)
    if (std::isnan(x)) *this = invalid();
  }
  Interval(int x) : Interval(static_cast<double>(x)) {}  // NOLINT
  /// [lo, hi]; lo <= hi required (otherwise the result is entire and a domain event).
  Interval(double lo, double hi);

  static Interval entire() { return raw(-detail::kInf, detail::kInf); }
  static Interval hull(double a, double b) { return a <= b ? Interval(a, b) : Interval(b, a); }

  double lo() const { return lo_; }
  double hi() const { return hi_; }
  /// A double inside [lo, hi] (the rounded midpoint; finite when both bounds are).
  double mid() const;
  /// hi - lo rounded up.
  double width() const { return detail::add_up(hi_, -lo_); }
  /// max |x| and min |x| over the interval.
  double mag() const { return std::fmax(std::fabs(lo_), std::fabs(hi_)); }
  double mig() const { return (lo_ <= 0 && hi_ >= 0) ? 0.0 : std::fmin(std::fabs(lo_), std::fabs(hi_)); }
  bool is_point() const { return lo_ == hi_; }
  bool bounded() const { return std::isfinite(lo_) && std::isfinite(hi_); }
  bool contains(double x) const { return lo_ <= x && x <= hi_; }
  bool contains(const Interval& o) const { return lo_ <= o.lo_ && o.hi_ <= hi_; }
  bool contains_zero() const { return lo_ <= 0 && hi_ >= 0; }
  /// Certainly-positive etc., with no side effect (for code that decides explicitly).
  bool certainly_pos() const { return lo_ > 0; }
  bool certainly_neg() const { return hi_ < 0; }
  bool certainly_nonneg() const { return lo_ >= 0; }

  Interval& operator+=(const Interval& o) { return *this = *this + o; }
  Interval& operator-=(const Interval& o) { return *this = *this - o; }
  Interval& operator*=(const Interval& o) { return *this = *this * o; }
  Interval& operator/=(const Interval& o) { return *this = *this / o; }

  friend Interval operator+(const Interval& a) { return a; }
  friend Interval operator-(const Interval& a) { return raw(-a.hi_, -a.lo_); }
  friend Interval operator+(const Interval& a, const Interval& b) {
    return raw(detail::add_down(a.lo_, b.lo_), detail::add_up(a.hi_, b.hi_));
  }
  friend Interval operator-(const Interval& a, const Interval& b) {
    return raw(detail::add_down(a.lo_, -b.hi_), detail::add_up(a.hi_, -b.lo_));
  }
  /// a * b; when a and b are the same object, the square (x * x for one real x).
  friend Interval operator*(const Interval& a, const Interval& b);
  /// a / b; b containing 0 gives entire and a domain event.
  friend Interval operator/(const Interval& a, const Interval& b);

  // Comparisons: certain answers, or an undecided event (see header) and false.
  friend bool operator<(const Interval& a, const Interval& b) {
    if (a.hi_ < b.lo_) return true;
    if (a.lo_ >= b.hi_) return false;
    detail::note_undecided();
    return false;
  }
  friend bool operator>(const Interval& a, const Interval& b) { return b < a; }
  friend bool operator<=(const Interval& a, const Interval& b) {
    if (a.hi_ <= b.lo_) return true;
    if (a.lo_ > b.hi_) return false;
    detail::note_undecided();
    return false;
  }
  friend bool operator>=(const Interval& a, const Interval& b) { return b <= a; }
  friend bool operator==(const Interval& a, const Interval& b) {
    if (a.is_point() && b.is_point() && a.lo_ == b.lo_) return true;
    if (a.hi_ < b.lo_ || b.hi_ < a.lo_) return false;
    detail::note_undecided();
    return false;
  }
  friend bool operator!=(const Interval& a, const Interval& b) {
    if (a.hi_ < b.lo_ || b.hi_ < a.lo_) return true;
    if (a.is_point() && b.is_point() && a.lo_ == b.lo_) return false;
    detail::note_undecided();
    return false;
  }

 private:
  static Interval raw(double lo, double hi) {
    Interval r;
    r.lo_ = lo;
    r.hi_ = hi;
    return r;
  }
  static Interval invalid() {
    detail::note_domain();
    return entire();
  }

  // Functions of intervals: hidden friends, found only by argument-dependent lookup, so a
  // call on doubles (e.g. sqrt(2.0) inside namespace certify) never converts to Interval.
  friend std::ostream& operator<<(std::ostream& os, const Interval& x);
  /// x^2 (tight: [0, ...] when x straddles 0).
  friend Interval sqr(const Interval& a);
  /// The convex hull of two intervals.
  friend Interval hull(const Interval& a, const Interval& b);
  /// a ∩ b. Both enclose the same real, so the intersection is never empty for sound
  /// enclosures; an empty intersection is a bug, reported as a domain event + entire.
  friend Interval intersect(const Interval& a, const Interval& b);
  friend Interval abs(const Interval& x);
  friend Interval sqrt(const Interval& x);  // x.lo < 0: domain event, sqrt of x ∩ [0, inf)
  friend Interval exp(const Interval& x);
  friend Interval log(const Interval& x);   // x.lo <= 0: domain event
  friend Interval sin(const Interval& x);
  friend Interval cos(const Interval& x);
  friend Interval atan(const Interval& x);
  /// atan2(y, x) in [-pi, pi] (the whole range when the box meets the branch cut x < 0,
  /// y = 0; a domain event only for the point (0, 0)).
  friend Interval atan2(const Interval& y, const Interval& x);
  /// x^y for x >= 0 (any y); the part of x below 0 is a domain event.
  friend Interval pow(const Interval& x, const Interval& y);
  friend Interval pow(const Interval& x, double y);
  /// The interval version of ftstune::pow_q (gains.hpp): 0 for x <= 0, x^y for x > 0
  /// (y > 0), branch free; found by ADL from the core's unqualified calls.
  friend Interval pow_q(const Interval& x, const Interval& y);
  /// copysign(a, b): |a| with the sign of b; [−|a|, |a|] when b straddles or touches 0 (so
  /// ceres::Jet's abs gets the Clarke gradient [−1, 1] at 0).
  friend Interval copysign(const Interval& a, const Interval& b);
  friend Interval floor(const Interval& x);
  /// The real is always finite; the enclosure may not be bounded: true when both bounds
  /// are finite, otherwise undecided (false).
  friend bool isfinite(const Interval& x);
  friend bool isnan(const Interval& x);  // false: an interval encloses a real
  friend bool isinf(const Interval& x);  // false when bounded, otherwise undecided
  /// FP_ZERO only for [0, 0]; FP_NORMAL when 0 is excluded; undecided otherwise.
  friend int fpclassify(const Interval& x);

  double lo_, hi_;
};

}  // namespace certify
}  // namespace ftstune

namespace Eigen {
template <>
struct NumTraits<ftstune::certify::Interval> : NumTraits<double> {
  typedef ftstune::certify::Interval Real;
  typedef ftstune::certify::Interval NonInteger;
  typedef ftstune::certify::Interval Nested;
  typedef ftstune::certify::Interval Literal;
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    RequireInitialization = 1,
    ReadCost = 2,
    AddCost = 10,
    MulCost = 40
  };
};
}  // namespace Eigen
