// MPFI intervals at a chosen precision: see mp_interval.hpp.
#include "certify/mp_interval.hpp"
#include "src/errors.hpp"

#include <mpfr.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <ostream>
#include <stdexcept>

namespace ftstune {
namespace certify {

namespace {
thread_local long g_precision = 128;
constexpr double kInf = std::numeric_limits<double>::infinity();

void set_entire(mpfi_ptr v) {
  mpfr_set_inf(&v->left, -1);
  mpfr_set_inf(&v->right, 1);
}
}  // namespace

long MpInterval::set_precision(long bits) {
  if (bits < 64 || bits > 100000) throw InputError("MpInterval: precision must be in [64, 100000] bits");
  const long old = g_precision;
  g_precision = bits;
  return old;
}

long MpInterval::precision() { return g_precision; }

MpInterval::MpInterval(Raw) { mpfi_init2(v_, g_precision); }

MpInterval::MpInterval() {
  mpfi_init2(v_, g_precision);
  mpfi_set_d(v_, 0.0);
}

MpInterval::MpInterval(double x) {
  mpfi_init2(v_, g_precision);
  if (std::isnan(x)) {
    detail::note_domain();
    set_entire(v_);
  } else {
    mpfi_set_d(v_, x);  // exact: precision >= 64
  }
}

MpInterval::MpInterval(double lo, double hi) {
  mpfi_init2(v_, g_precision);
  if (!(lo <= hi) || lo == kInf || hi == -kInf) {
    detail::note_domain();
    set_entire(v_);
  } else {
    mpfi_interv_d(v_, lo, hi);
  }
}

MpInterval::MpInterval(const MpInterval& o) {
  mpfi_init2(v_, mpfi_get_prec(o.v_));
  mpfi_set(v_, o.v_);
}

MpInterval::MpInterval(MpInterval&& o) noexcept {
  std::memcpy(static_cast<void*>(v_), static_cast<const void*>(o.v_), sizeof v_);
  o.live_ = false;
}

MpInterval& MpInterval::operator=(const MpInterval& o) {
  if (this == &o) return *this;
  if (!live_) {
    mpfi_init2(v_, mpfi_get_prec(o.v_));
    live_ = true;
  } else if (mpfi_get_prec(v_) < mpfi_get_prec(o.v_)) {
    mpfi_set_prec(v_, mpfi_get_prec(o.v_));
  }
  mpfi_set(v_, o.v_);  // outward rounded if the precision were lower
  return *this;
}

MpInterval& MpInterval::operator=(MpInterval&& o) noexcept {
  if (this == &o) return *this;
  if (live_) mpfi_clear(v_);
  std::memcpy(static_cast<void*>(v_), static_cast<const void*>(o.v_), sizeof v_);
  live_ = true;
  o.live_ = false;
  return *this;
}

MpInterval::~MpInterval() {
  if (live_) mpfi_clear(v_);
}

MpInterval MpInterval::entire() {
  MpInterval r{Raw{}};
  set_entire(r.v_);
  return r;
}

double MpInterval::lo_down() const { return mpfr_get_d(&v_->left, MPFR_RNDD); }
double MpInterval::hi_up() const { return mpfr_get_d(&v_->right, MPFR_RNDU); }
bool MpInterval::bounded() const { return mpfr_number_p(&v_->left) && mpfr_number_p(&v_->right); }
int MpInterval::lo_sign() const { return mpfr_sgn(&v_->left); }
int MpInterval::hi_sign() const { return mpfr_sgn(&v_->right); }
bool MpInterval::lo_gt(double c) const { return mpfr_cmp_d(&v_->left, c) > 0; }
bool MpInterval::lo_ge(double c) const { return mpfr_cmp_d(&v_->left, c) >= 0; }
bool MpInterval::hi_lt(double c) const { return mpfr_cmp_d(&v_->right, c) < 0; }
bool MpInterval::hi_le(double c) const { return mpfr_cmp_d(&v_->right, c) <= 0; }

MpInterval MpInterval::lower_point() const {
  MpInterval r{Raw{}};
  mpfi_set_prec(r.v_, mpfr_get_prec(&v_->left));
  mpfi_set_fr(r.v_, &v_->left);
  return r;
}

MpInterval MpInterval::upper_point() const {
  MpInterval r{Raw{}};
  mpfi_set_prec(r.v_, mpfr_get_prec(&v_->right));
  mpfi_set_fr(r.v_, &v_->right);
  return r;
}

MpInterval MpInterval::join(const MpInterval& lo_of, const MpInterval& hi_of) {
  if (mpfr_cmp(&lo_of.v_->left, &hi_of.v_->right) > 0) {
    detail::note_domain();
    return entire();
  }
  MpInterval r{Raw{}};
  mpfi_set_prec(r.v_, std::max(mpfr_get_prec(&lo_of.v_->left), mpfr_get_prec(&hi_of.v_->right)));
  mpfi_interv_fr(r.v_, &lo_of.v_->left, &hi_of.v_->right);
  return r;
}

namespace {
/// A NaN bound means MPFI met something undefined (0 × ∞, ∞ − ∞): a domain event.
MpInterval& checked(MpInterval& r, mpfi_ptr v) {
  if (mpfi_nan_p(v)) {
    detail::note_domain();
    set_entire(v);
  }
  return r;
}
}  // namespace

MpInterval operator-(const MpInterval& a) {
  MpInterval r{MpInterval::Raw{}};
  mpfi_neg(r.v_, a.v_);
  return r;
}

MpInterval operator+(const MpInterval& a, const MpInterval& b) {
  MpInterval r{MpInterval::Raw{}};
  mpfi_add(r.v_, a.v_, b.v_);
  return checked(r, r.v_);
}

MpInterval operator-(const MpInterval& a, const MpInterval& b) {
  MpInterval r{MpInterval::Raw{}};
  mpfi_sub(r.v_, a.v_, b.v_);
  return checked(r, r.v_);
}

MpInterval operator*(const MpInterval& a, const MpInterval& b) {
  if (&a == &b) return sqr(a);
  MpInterval r{MpInterval::Raw{}};
  mpfi_mul(r.v_, a.v_, b.v_);
  return checked(r, r.v_);
}

MpInterval operator/(const MpInterval& a, const MpInterval& b) {
  if (mpfi_has_zero(b.v_)) {
    detail::note_domain();
    return MpInterval::entire();
  }
  MpInterval r{MpInterval::Raw{}};
  mpfi_div(r.v_, a.v_, b.v_);
  return checked(r, r.v_);
}

bool operator<(const MpInterval& a, const MpInterval& b) {
  if (mpfr_cmp(&a.v_->right, &b.v_->left) < 0) return true;
  if (mpfr_cmp(&a.v_->left, &b.v_->right) >= 0) return false;
  detail::note_undecided();
  return false;
}

bool operator<=(const MpInterval& a, const MpInterval& b) {
  if (mpfr_cmp(&a.v_->right, &b.v_->left) <= 0) return true;
  if (mpfr_cmp(&a.v_->left, &b.v_->right) > 0) return false;
  detail::note_undecided();
  return false;
}

bool operator==(const MpInterval& a, const MpInterval& b) {
  const bool points = mpfr_equal_p(&a.v_->left, &a.v_->right) && mpfr_equal_p(&b.v_->left, &b.v_->right);
  if (points && mpfr_equal_p(&a.v_->left, &b.v_->left)) return true;
  if (mpfr_cmp(&a.v_->right, &b.v_->left) < 0 || mpfr_cmp(&b.v_->right, &a.v_->left) < 0) return false;
  detail::note_undecided();
  return false;
}

bool operator!=(const MpInterval& a, const MpInterval& b) {
  const bool points = mpfr_equal_p(&a.v_->left, &a.v_->right) && mpfr_equal_p(&b.v_->left, &b.v_->right);
  if (mpfr_cmp(&a.v_->right, &b.v_->left) < 0 || mpfr_cmp(&b.v_->right, &a.v_->left) < 0) return true;
  if (points && mpfr_equal_p(&a.v_->left, &b.v_->left)) return false;
  detail::note_undecided();
  return false;
}

std::ostream& operator<<(std::ostream& os, const MpInterval& x) {
  const auto p = os.precision(17);
  os << '[' << x.lo_down() << ", " << x.hi_up() << ']';
  os.precision(p);
  return os;
}

MpInterval sqr(const MpInterval& a) {
  MpInterval r{MpInterval::Raw{}};
  mpfi_sqr(r.v_, a.v_);
  return checked(r, r.v_);
}

MpInterval hull(const MpInterval& a, const MpInterval& b) {
  MpInterval r{MpInterval::Raw{}};
  mpfi_union(r.v_, a.v_, b.v_);
  return r;
}

MpInterval intersect(const MpInterval& a, const MpInterval& b) {
  MpInterval r{MpInterval::Raw{}};
  mpfi_intersect(r.v_, a.v_, b.v_);
  if (mpfi_is_empty(r.v_)) {
    detail::note_domain();
    return MpInterval::entire();
  }
  return r;
}

MpInterval abs(const MpInterval& x) {
  MpInterval r{MpInterval::Raw{}};
  mpfi_abs(r.v_, x.v_);
  return r;
}

MpInterval sqrt(const MpInterval& x) {
  if (x.lo_sign() < 0) {
    detail::note_domain();
    if (x.hi_sign() < 0) return MpInterval::entire();
    return sqrt(MpInterval::join(MpInterval(0.0), x));
  }
  MpInterval r{MpInterval::Raw{}};
  mpfi_sqrt(r.v_, x.v_);
  return checked(r, r.v_);
}

MpInterval exp(const MpInterval& x) {
  MpInterval r{MpInterval::Raw{}};
  mpfi_exp(r.v_, x.v_);
  return checked(r, r.v_);
}

MpInterval log(const MpInterval& x) {
  if (x.lo_sign() <= 0) {
    detail::note_domain();
    if (x.hi_sign() <= 0) return MpInterval::entire();
    return MpInterval::join(MpInterval(-kInf, 0.0), log(x.upper_point()));
  }
  MpInterval r{MpInterval::Raw{}};
  mpfi_log(r.v_, x.v_);
  return checked(r, r.v_);
}

MpInterval sin(const MpInterval& x) {
  if (!x.bounded()) return MpInterval(-1.0, 1.0);
  MpInterval r{MpInterval::Raw{}};
  mpfi_sin(r.v_, x.v_);
  return checked(r, r.v_);
}

MpInterval cos(const MpInterval& x) {
  if (!x.bounded()) return MpInterval(-1.0, 1.0);
  MpInterval r{MpInterval::Raw{}};
  mpfi_cos(r.v_, x.v_);
  return checked(r, r.v_);
}

MpInterval atan2(const MpInterval& y, const MpInterval& x) {
  if (mpfi_is_zero(y.v_) && mpfi_is_zero(x.v_)) {
    detail::note_domain();
    return MpInterval(-4.0, 4.0);
  }
  MpInterval r{MpInterval::Raw{}};
  mpfi_atan2(r.v_, y.v_, x.v_);
  return checked(r, r.v_);
}

MpInterval pow(const MpInterval& x, const MpInterval& y) {
  if (x.hi_sign() < 0 || !y.bounded()) {
    detail::note_domain();
    return MpInterval::entire();
  }
  if (x.lo_sign() > 0) return exp(y * log(x));
  if (x.lo_sign() < 0) detail::note_domain();  // the negative part is not in the domain
  // x touches 0: x^y on [0, hi] for y > 0 is [0, sup], the sup at hi (monotone in x)
  if (!(y.lo_sign() > 0)) {
    detail::note_domain();
    return MpInterval::entire();
  }
  if (x.hi_sign() == 0) return MpInterval(0.0);
  return MpInterval::join(MpInterval(0.0), exp(y * log(x.upper_point())));
}

MpInterval pow_q(const MpInterval& x, const MpInterval& y) {
  if (!(y.lo_sign() > 0)) {
    detail::note_domain();
    return MpInterval::entire();
  }
  if (x.hi_sign() <= 0) return MpInterval(0.0);
  if (x.lo_sign() > 0) return exp(y * log(x));
  return MpInterval::join(MpInterval(0.0), exp(y * log(x.upper_point())));
}

bool isfinite(const MpInterval& x) {
  if (x.bounded()) return true;
  detail::note_undecided();
  return false;
}

// ---- overloads of the core's customisation points -----------------------------------------

namespace {
constexpr int kTerms = 18;  // as interval_core.hpp: |c_18| < 1/37! on t <= 1

/// Σ_{n<18} c_n t^n + [−1, 1] |c_18| t_hi^18, c_n = (−1)^n / (2n + 1 + shift)!, t ⊂ [0, 1]
/// (alternating, terms decreasing in magnitude from n = 18 on: |c_{n+1} t / c_n| < 1).
MpInterval alternating_series(const MpInterval& t, int shift) {
  MpInterval c[kTerms + 1];
  c[0] = MpInterval(1.0) / MpInterval(shift == 0 ? 1.0 : 2.0);
  for (int n = 1; n <= kTerms; ++n)
    c[n] = -c[n - 1] / MpInterval(double((2 * n + shift) * (2 * n + 1 + shift)));
  MpInterval p = c[kTerms - 1];
  for (int n = kTerms - 2; n >= 0; --n) p = c[n] + t * p;
  MpInterval tn(1.0);
  const MpInterval th = t.upper_point();
  for (int n = 0; n < kTerms; ++n) tn = tn * th;
  const MpInterval r = abs(c[kTerms]) * tn;
  return p + MpInterval::join(-r, r);
}

MpInterval coefficient(bool is_A, const MpInterval& t) {
  if (t.lo_sign() < 0 || !t.bounded()) {
    detail::note_domain();
    return MpInterval::entire();
  }
  const auto series = [is_A](const MpInterval& u) { return alternating_series(u, is_A ? 0 : 1); };
  const auto closed = [is_A](const MpInterval& u) {
    const MpInterval theta = sqrt(u);
    return is_A ? sin(theta) / theta : (MpInterval(1.0) - cos(theta)) / u;
  };
  if (t.hi_le(1.0)) return series(t);
  if (t.lo_ge(1.0)) return closed(t);
  return hull(series(MpInterval::join(t, MpInterval(1.0))), closed(MpInterval::join(MpInterval(1.0), t)));
}
}  // namespace

void rodrigues_coefficients(const MpInterval& theta2, MpInterval& A, MpInterval& B) {
  A = coefficient(true, theta2);
  B = coefficient(false, theta2);
}

Vec3<MpInterval> z_K(const Vec3<MpInterval>& s, const MpInterval& q) {
  // As interval_core.hpp: z_i = f(s_i, c_i) = s_i (s_i² + c_i)^{−q}, c_i = Σ_{j≠i} s_j², is
  // increasing in s_i and |f| decreasing in c_i for 0 <= q < 1/2, so its range is at corners.
  if (!(q.lo_sign() >= 0 && q.hi_lt(0.5))) {
    detail::note_domain();
    return Vec3<MpInterval>::Constant(MpInterval::entire());
  }
  const MpInterval s2[3] = {sqr(s(0)), sqr(s(1)), sqr(s(2))};
  const auto f = [&q](const MpInterval& S, const MpInterval& C) {  // S, C points
    if (S.lo_sign() == 0 && S.hi_sign() == 0) return MpInterval(0.0);
    return S * exp(-q * log(sqr(S) + C));
  };
  Vec3<MpInterval> z;
  for (int i = 0; i < 3; ++i) {
    const MpInterval c = s2[(i + 1) % 3] + s2[(i + 2) % 3];
    const MpInterval c0 = c.lo_sign() < 0 ? MpInterval(0.0) : c.lower_point(), c1 = c.upper_point();
    const MpInterval a = s(i).lower_point(), b = s(i).upper_point();
    const MpInterval hi = b.lo_sign() >= 0 ? f(b, c0) : f(b, c1);
    const MpInterval lo = a.hi_sign() <= 0 ? f(a, c0) : f(a, c1);
    z(i) = MpInterval::join(lo, hi);
  }
  return z;
}

MpInterval psi_decrease(const MpInterval& x, const MpInterval& q, const MpInterval& Gamma) {
  // h(x) = −2Γ x a/(a + Γ)², a = x^q: non-increasing on x >= 0, 0 on x <= 0 (interval_core.hpp)
  if (!(q.lo_sign() > 0 && q.hi_lt(1.0) && Gamma.lo_sign() > 0)) {
    detail::note_domain();
    return MpInterval::entire();
  }
  if (x.hi_sign() <= 0) return MpInterval(0.0);
  const auto h = [&](const MpInterval& t) {  // t a positive point
    const MpInterval a = exp(q * log(t));
    return MpInterval(-2.0) * Gamma * t * a / sqr(a + Gamma);
  };
  const MpInterval lo = x.bounded() ? h(x.upper_point()) : MpInterval::entire();
  const MpInterval hi = x.lo_sign() <= 0 ? MpInterval(0.0) : h(x.lower_point());
  return MpInterval::join(lo, hull(lo, hi));
}

}  // namespace certify
}  // namespace ftstune
