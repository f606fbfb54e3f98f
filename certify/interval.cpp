// Interval arithmetic: directed rounding by error-free transformations, elementary
// functions through MPFI / MPFR. See interval.hpp for the soundness argument.

#include "certify/interval.hpp"

#include <mpfi.h>
#include <mpfr.h>

#include <algorithm>
#include <cfenv>
#include <ostream>

namespace ftstune {
namespace certify {

EvalFlags& eval_flags() {
  thread_local EvalFlags flags;
  return flags;
}

bool rounding_mode_ok() { return std::fegetround() == FE_TONEAREST; }

namespace detail {
namespace {
// Below this magnitude the residual of an fma-based error-free transformation may not be
// representable (underflow), so the code widens unconditionally instead.
constexpr double kTiny = 0x1p-900;
constexpr double kMax = std::numeric_limits<double>::max();
}  // namespace

double add_down(double a, double b) {
  const double s = a + b;
  if (!std::isfinite(s)) {
    if (std::isnan(s)) return -kInf;  // inf - inf: never produced by valid bounds
    if (std::isinf(a) || std::isinf(b)) return s;
    return s > 0 ? kMax : s;  // overflow of a finite sum: +inf is not a lower bound
  }
  // TwoSum (Knuth): s + e == a + b exactly, in round-to-nearest, without overflow.
  const double bb = s - a;
  const double e = (a - (s - bb)) + (b - bb);
  if (!std::isfinite(e)) return next_down(s);
  return e < 0 ? next_down(s) : s;
}

double add_up(double a, double b) { return -add_down(-a, -b); }

double mul_down(double a, double b) {
  if (a == 0 || b == 0) return 0.0;  // 0 times any real (also an unbounded one) is 0
  const double p = a * b;
  if (std::isinf(p)) {
    if (std::isinf(a) || std::isinf(b)) return p;
    return p > 0 ? kMax : p;
  }
  if (std::fabs(p) < kTiny) return next_down(p);  // residual may underflow: widen
  const double e = std::fma(a, b, -p);            // exact: a*b - p
  return e < 0 ? next_down(p) : p;
}

double mul_up(double a, double b) { return -mul_down(-a, b); }

double div_down(double a, double b) {
  if (a == 0) return 0.0;
  if (std::isinf(a) || std::isinf(b)) {
    const double q = a / b;  // inf/finite = ±inf, finite/inf = ±0, inf/inf = nan
    if (std::isnan(q)) return -kInf;
    return q;
  }
  const double q = a / b;
  if (std::isinf(q)) return q > 0 ? kMax : q;
  if (std::fabs(q) < kTiny || std::fabs(a) < kTiny || std::fabs(b) < kTiny) return next_down(q);
  const double r = std::fma(-q, b, a);  // exact: a - q*b; a/b - q = r/b
  if (r == 0) return q;
  const bool exact_below = (r < 0) != (b < 0);  // r/b < 0: the exact quotient is below q
  return exact_below ? next_down(q) : q;
}

double div_up(double a, double b) { return -div_down(-a, b); }

double sqrt_down(double x) {
  if (x <= 0) return 0.0;
  if (std::isinf(x)) return x;
  const double s = std::sqrt(x);  // IEEE 754: correctly rounded
  if (x < kTiny) return std::max(0.0, next_down(s));
  const double r = std::fma(-s, s, x);  // exact: x - s^2
  return r < 0 ? next_down(s) : s;
}

double sqrt_up(double x) {
  if (x <= 0) return 0.0;
  if (std::isinf(x)) return x;
  const double s = std::sqrt(x);
  if (x < kTiny) return next_up(s);
  const double r = std::fma(-s, s, x);
  return r > 0 ? next_up(s) : s;
}

}  // namespace detail

using detail::kInf;

Interval::Interval(double lo, double hi) : lo_(lo), hi_(hi) {
  if (!(lo <= hi) || lo == kInf || hi == -kInf) *this = invalid();
}

double Interval::mid() const {
  if (lo_ == -kInf && hi_ == kInf) return 0.0;
  if (lo_ == -kInf) return hi_ > 0 ? 0.0 : -std::numeric_limits<double>::max();
  if (hi_ == kInf) return lo_ < 0 ? 0.0 : std::numeric_limits<double>::max();
  const double m = 0.5 * lo_ + 0.5 * hi_;  // no overflow; rounding keeps it within [lo, hi]
  return std::min(std::max(m, lo_), hi_);
}

std::ostream& operator<<(std::ostream& os, const Interval& x) {
  const auto p = os.precision(17);
  os << '[' << x.lo() << ", " << x.hi() << ']';
  os.precision(p);
  return os;
}

Interval operator*(const Interval& a, const Interval& b) {
  if (&a == &b) return sqr(a);
  using namespace detail;
  const double al = a.lo_, ah = a.hi_, bl = b.lo_, bh = b.hi_;
  // Sign cases (each bound is one directed product; mul_down/up handle 0 * inf = 0).
  if (al >= 0) {
    if (bl >= 0) return Interval::raw(mul_down(al, bl), mul_up(ah, bh));
    if (bh <= 0) return Interval::raw(mul_down(ah, bl), mul_up(al, bh));
    return Interval::raw(mul_down(ah, bl), mul_up(ah, bh));
  }
  if (ah <= 0) {
    if (bl >= 0) return Interval::raw(mul_down(al, bh), mul_up(ah, bl));
    if (bh <= 0) return Interval::raw(mul_down(ah, bh), mul_up(al, bl));
    return Interval::raw(mul_down(al, bh), mul_up(al, bl));
  }
  // a straddles 0
  if (bl >= 0) return Interval::raw(mul_down(al, bh), mul_up(ah, bh));
  if (bh <= 0) return Interval::raw(mul_down(ah, bl), mul_up(al, bl));
  return Interval::raw(std::min(mul_down(al, bh), mul_down(ah, bl)), std::max(mul_up(al, bl), mul_up(ah, bh)));
}

Interval operator/(const Interval& a, const Interval& b) {
  using namespace detail;
  if (b.lo_ <= 0 && b.hi_ >= 0) {
    note_domain();
    return Interval::entire();
  }
  const double lo = std::min(std::min(div_down(a.lo_, b.lo_), div_down(a.lo_, b.hi_)),
                             std::min(div_down(a.hi_, b.lo_), div_down(a.hi_, b.hi_)));
  const double hi = std::max(std::max(div_up(a.lo_, b.lo_), div_up(a.lo_, b.hi_)),
                             std::max(div_up(a.hi_, b.lo_), div_up(a.hi_, b.hi_)));
  return Interval::raw(lo, hi);
}

Interval sqr(const Interval& a) {
  using namespace detail;
  if (a.lo_ >= 0) return Interval::raw(mul_down(a.lo_, a.lo_), mul_up(a.hi_, a.hi_));
  if (a.hi_ <= 0) return Interval::raw(mul_down(a.hi_, a.hi_), mul_up(a.lo_, a.lo_));
  return Interval::raw(0.0, std::max(mul_up(a.lo_, a.lo_), mul_up(a.hi_, a.hi_)));
}

Interval hull(const Interval& a, const Interval& b) {
  return Interval(std::min(a.lo(), b.lo()), std::max(a.hi(), b.hi()));
}

Interval intersect(const Interval& a, const Interval& b) {
  const double lo = std::max(a.lo_, b.lo_), hi = std::min(a.hi_, b.hi_);
  if (lo > hi) {
    detail::note_domain();
    return Interval::entire();
  }
  return Interval::raw(lo, hi);
}

Interval abs(const Interval& x) {
  if (x.lo() >= 0) return x;
  if (x.hi() <= 0) return -x;
  return Interval(0.0, std::max(-x.lo(), x.hi()));
}

Interval sqrt(const Interval& x) {
  if (x.lo() < 0) detail::note_domain();
  if (x.hi() < 0) return Interval::entire();
  return Interval(detail::sqrt_down(std::max(0.0, x.lo())), detail::sqrt_up(x.hi()));
}

namespace {

/// Thread-local MPFI/MPFR scratch at 53 bits: the endpoints of a 53-bit MPFI interval are
/// doubles, so conversion back is exact.
struct MpScratch {
  mpfi_t x, y, r;
  mpfr_t a, b, c;
  MpScratch() {
    mpfi_init2(x, 53);
    mpfi_init2(y, 53);
    mpfi_init2(r, 53);
    mpfr_init2(a, 53);
    mpfr_init2(b, 53);
    mpfr_init2(c, 53);
  }
  ~MpScratch() {
    mpfi_clear(x);
    mpfi_clear(y);
    mpfi_clear(r);
    mpfr_clear(a);
    mpfr_clear(b);
    mpfr_clear(c);
  }
};

MpScratch& scratch() {
  thread_local MpScratch s;
  return s;
}

void to_mpfi(mpfi_t out, const Interval& v) { mpfi_interv_d(out, v.lo(), v.hi()); }

Interval from_mpfi(mpfi_t v) {
  MpScratch& s = scratch();
  mpfi_get_left(s.a, v);
  mpfi_get_right(s.b, v);
  if (mpfr_nan_p(s.a) || mpfr_nan_p(s.b)) {
    detail::note_domain();
    return Interval::entire();
  }
  return Interval(mpfr_get_d(s.a, MPFR_RNDD), mpfr_get_d(s.b, MPFR_RNDU));
}

template <class F>
Interval mpfi_unary(const Interval& x, F f) {
  MpScratch& s = scratch();
  to_mpfi(s.x, x);
  f(s.r, s.x);
  return from_mpfi(s.r);
}

/// x^y at a point (x >= 0): [down, up] from one correctly rounded (to nearest) MPFR call
/// and its ternary value (the sign of rounded − exact); exact results give a point.
void pow_point(double x, double y, double& down, double& up) {
  MpScratch& s = scratch();
  mpfr_set_d(s.a, x, MPFR_RNDN);  // exact: 53 bits
  mpfr_set_d(s.b, y, MPFR_RNDN);
  const int t = mpfr_pow(s.c, s.a, s.b, MPFR_RNDN);
  const double r = mpfr_get_d(s.c, MPFR_RNDN);  // exact: s.c has 53 bits...
  if (!std::isfinite(r) || r == 0 || std::fabs(r) < 0x1p-1000) {
    // ...unless outside the double range (overflow / subnormal): directed calls instead.
    mpfr_pow(s.c, s.a, s.b, MPFR_RNDD);
    down = mpfr_get_d(s.c, MPFR_RNDD);
    mpfr_pow(s.c, s.a, s.b, MPFR_RNDU);
    up = mpfr_get_d(s.c, MPFR_RNDU);
    return;
  }
  down = t > 0 ? detail::next_down(r) : r;
  up = t < 0 ? detail::next_up(r) : r;
}

}  // namespace

Interval exp(const Interval& x) { return mpfi_unary(x, [](mpfi_ptr r, mpfi_srcptr a) { mpfi_exp(r, a); }); }

Interval log(const Interval& x) {
  if (x.lo() <= 0) {
    detail::note_domain();
    if (x.hi() <= 0) return Interval::entire();
    return Interval(-kInf, log(Interval(x.hi())).hi());
  }
  return mpfi_unary(x, [](mpfi_ptr r, mpfi_srcptr a) { mpfi_log(r, a); });
}

Interval sin(const Interval& x) {
  if (!x.bounded()) return Interval(-1.0, 1.0);
  return mpfi_unary(x, [](mpfi_ptr r, mpfi_srcptr a) { mpfi_sin(r, a); });
}

Interval cos(const Interval& x) {
  if (!x.bounded()) return Interval(-1.0, 1.0);
  return mpfi_unary(x, [](mpfi_ptr r, mpfi_srcptr a) { mpfi_cos(r, a); });
}

Interval atan(const Interval& x) { return mpfi_unary(x, [](mpfi_ptr r, mpfi_srcptr a) { mpfi_atan(r, a); }); }

Interval atan2(const Interval& y, const Interval& x) {
  if (y.is_point() && x.is_point() && y.lo() == 0 && x.lo() == 0) {
    detail::note_domain();  // atan2(0, 0) has no meaning as an angle
    return Interval(-4.0, 4.0);
  }
  MpScratch& s = scratch();
  to_mpfi(s.x, y);
  to_mpfi(s.y, x);
  mpfi_atan2(s.r, s.x, s.y);  // mpfi_atan2(a, b, c) = atan2(b, c): b is y, c is x
  return from_mpfi(s.r);
}

Interval pow(const Interval& x, const Interval& y) {
  if (x.lo() < 0) detail::note_domain();
  if (x.hi() < 0) return Interval::entire();
  const double x0 = std::max(0.0, x.lo()), x1 = x.hi();
  if (!std::isfinite(y.lo()) || !std::isfinite(y.hi())) {
    detail::note_domain();
    return Interval::entire();
  }
  // 0^0 is taken as 1 by MPFR; with y straddling 0 and x touching 0 the limits differ:
  if (x0 == 0 && y.lo() < 0 && y.hi() > 0) return Interval(0.0, kInf);
  // x^y is monotone in x (increasing for y >= 0, decreasing for y <= 0) and, for a fixed
  // x, monotone in y (increasing when x >= 1, decreasing when x <= 1), on [0, inf] x R.
  // So for y of one sign, min = min_y f(x_min, y) with x_min the end that minimises in x,
  // attained at the y end fixed by x_min vs 1; the same for the max. When y straddles 0,
  // all four corners.
  double lo = kInf, hi = -kInf;
  double d, u;
  if (y.lo() >= 0 || y.hi() <= 0) {
    const bool inc_x = y.lo() >= 0;
    const double xmin = inc_x ? x0 : x1, xmax = inc_x ? x1 : x0;
    const double ymin = xmin >= 1 ? y.lo() : y.hi();
    const double ymax = xmax >= 1 ? y.hi() : y.lo();
    pow_point(xmin, ymin, d, u);
    lo = d;
    hi = u;
    if (xmin != xmax || ymin != ymax) {
      pow_point(xmax, ymax, d, u);
      hi = u;
    }
  } else {
    for (double xc : {x0, x1})
      for (double yc : {y.lo(), y.hi()}) {
        pow_point(xc, yc, d, u);
        lo = std::min(lo, d);
        hi = std::max(hi, u);
      }
  }
  if (std::isnan(lo) || std::isnan(hi)) {
    detail::note_domain();
    return Interval::entire();
  }
  if (lo == kInf) lo = std::numeric_limits<double>::max();
  if (hi == -kInf) hi = -std::numeric_limits<double>::max();
  return Interval(lo, hi);
}

Interval pow(const Interval& x, double y) { return pow(x, Interval(y)); }

Interval pow_q(const Interval& x, const Interval& y) {
  // pow_q (gains.hpp): 0 for x <= 0, x^y for x > 0, with y > 0; continuous at 0.
  if (!(y.lo() > 0)) {
    detail::note_domain();
    return Interval::entire();
  }
  if (x.hi() <= 0) return Interval(0.0);
  if (x.lo() >= 0) return pow(x, y);
  return Interval(0.0, pow(Interval(x.hi()), y).hi());
}

Interval copysign(const Interval& a, const Interval& b) {
  const Interval m = abs(a);
  if (b.lo() > 0) return m;
  if (b.hi() < 0) return -m;
  if (b.is_point() && b.lo() == 0) return m;  // the point 0 counts as +0
  return Interval(-m.hi(), m.hi());           // b straddles or touches 0: either sign
}

Interval floor(const Interval& x) { return Interval(std::floor(x.lo()), std::floor(x.hi())); }

bool isfinite(const Interval& x) {
  if (x.bounded()) return true;
  detail::note_undecided();
  return false;
}

bool isnan(const Interval&) { return false; }

bool isinf(const Interval& x) {
  if (x.bounded()) return false;
  detail::note_undecided();
  return false;
}

int fpclassify(const Interval& x) {
  if (x.is_point() && x.lo() == 0) return FP_ZERO;
  if (x.lo() > 0 || x.hi() < 0) return FP_NORMAL;
  detail::note_undecided();
  return FP_NORMAL;
}

}  // namespace certify
}  // namespace ftstune
