// Interval versions of the core's branchy functions: see interval_core.hpp.

#include "certify/interval_core.hpp"

#include <algorithm>

namespace ftstune {
namespace certify {
namespace detail {

RodriguesSeries::RodriguesSeries() {
  cA[0] = Interval(1.0);
  cB[0] = Interval(1.0) / Interval(2.0);
  for (int n = 1; n <= kTerms; ++n) {
    cA[n] = -cA[n - 1] / Interval(double((2 * n) * (2 * n + 1)));      // (−1)^n/(2n+1)!
    cB[n] = -cB[n - 1] / Interval(double((2 * n + 1) * (2 * n + 2)));  // (−1)^n/(2n+2)!
  }
  // A'(t) = Σ_m (m+1) cA_{m+1} t^m, B'(t) likewise; the last entry is only used for the
  // remainder bound, cA[kTerms + 1] ≈ cA[kTerms] / ((2kTerms+2)(2kTerms+3)) is bounded by it.
  for (int m = 0; m < kTerms; ++m) {
    dA[m] = Interval(double(m + 1)) * cA[m + 1];
    dB[m] = Interval(double(m + 1)) * cB[m + 1];
  }
  dA[kTerms] = Interval(double(kTerms + 1)) * cA[kTerms];  // >= |(kTerms+1) cA_{kTerms+1}|
  dB[kTerms] = Interval(double(kTerms + 1)) * cB[kTerms];
}

const RodriguesSeries& rodrigues_series() {
  static const RodriguesSeries s;  // thread-safe initialisation (C++11)
  return s;
}

Interval series_eval(const Interval* c, const Interval& t) {
  Interval p = c[kTerms - 1];
  for (int n = kTerms - 2; n >= 0; --n) p = c[n] + t * p;
  // Alternating series with terms decreasing in magnitude from index kTerms on (t <= 1):
  // |remainder| <= |c_kTerms| t^kTerms.
  Interval tn(1.0);
  const Interval th(t.hi());
  for (int n = 0; n < kTerms; ++n) tn = tn * th;
  const double r = (abs(c[kTerms]) * tn).hi();
  return p + Interval(-r, r);
}

namespace {
enum class Coef { A, B, dA, dB };

Interval closed_form(Coef which, const Interval& t) {  // t >= kSeriesMax > 0
  const Interval theta = sqrt(t);
  const Interval A = sin(theta) / theta;
  const Interval B = (Interval(1.0) - cos(theta)) / t;
  switch (which) {
    case Coef::A: return A;
    case Coef::B: return B;
    case Coef::dA: return (cos(theta) - A) / (Interval(2.0) * t);  // dA/dt
    case Coef::dB: return (A / Interval(2.0) - B) / t;              // dB/dt
  }
  return Interval::entire();
}

Interval series_part(Coef which, const Interval& t) {  // 0 <= t <= kSeriesMax
  const RodriguesSeries& s = rodrigues_series();
  switch (which) {
    case Coef::A: {  // decreasing on [0, π²]: endpoint values
      const Interval hi_end = series_eval(s.cA, Interval(t.hi()));
      const Interval lo_end = series_eval(s.cA, Interval(t.lo()));
      return Interval(hi_end.lo(), lo_end.hi());
    }
    case Coef::B: {  // decreasing on [0, 4π²]
      const Interval hi_end = series_eval(s.cB, Interval(t.hi()));
      const Interval lo_end = series_eval(s.cB, Interval(t.lo()));
      return Interval(hi_end.lo(), lo_end.hi());
    }
    case Coef::dA: return series_eval(s.dA, t);
    case Coef::dB: return series_eval(s.dB, t);
  }
  return Interval::entire();
}

Interval coefficient(Coef which, const Interval& t) {
  if (t.lo() < 0) {  // θ² < 0: not a squared angle (the remainder bound assumes t >= 0)
    note_domain();
    return Interval::entire();
  }
  if (t.hi() == kInf) {
    note_domain();
    return Interval::entire();
  }
  // Two explicit pieces, each enclosed by a formula valid on it; no comparison is undecided.
  if (t.hi() <= kSeriesMax) return series_part(which, t);
  if (t.lo() >= kSeriesMax) return closed_form(which, t);
  return hull(series_part(which, Interval(t.lo(), kSeriesMax)),
              closed_form(which, Interval(kSeriesMax, t.hi())));
}
}  // namespace

Interval rodrigues_A(const Interval& t) { return coefficient(Coef::A, t); }
Interval rodrigues_B(const Interval& t) { return coefficient(Coef::B, t); }
Interval rodrigues_dA(const Interval& t) { return coefficient(Coef::dA, t); }
Interval rodrigues_dB(const Interval& t) { return coefficient(Coef::dB, t); }

}  // namespace detail

void rodrigues_coefficients(const Interval& theta2, Interval& A, Interval& B) {
  A = detail::rodrigues_A(theta2);
  B = detail::rodrigues_B(theta2);
}

Vec3<Interval> detail::z_K_interval(const Vec3<Interval>& s, const Interval& q) {
  if (!(q.lo() >= 0 && q.hi() < 0.5)) {  // the monotonicity argument needs 0 <= q < 1/2
    detail::note_domain();
    return Vec3<Interval>::Constant(Interval::entire());
  }
  const Interval s2[3] = {sqr(s(0)), sqr(s(1)), sqr(s(2))};
  // f(s, c) = s (s² + c)^{−q} at a corner (s, c exact doubles), enclosed.
  const auto f = [&q](double sv, double cv) -> Interval {
    if (sv == 0) return Interval(0.0);
    const Interval S(sv);
    return S * pow(sqr(S) + Interval(cv), -q);
  };
  Vec3<Interval> z;
  for (int i = 0; i < 3; ++i) {
    const Interval c = s2[(i + 1) % 3] + s2[(i + 2) % 3];
    const double c0 = std::max(0.0, c.lo()), c1 = c.hi();
    const double a = s(i).lo(), b = s(i).hi();
    const double hi = b >= 0 ? f(b, c0).hi() : f(b, c1).hi();
    const double lo = a <= 0 ? f(a, c0).lo() : f(a, c1).lo();
    z(i) = Interval(lo, hi);
  }
  return z;
}

namespace {
Interval h_point(double t, const Interval& q, const Interval& G) {  // h(t), t > 0 finite
  const Interval x(t);
  const Interval a = pow(x, q);
  return Interval(-2.0) * G * x * a / sqr(a + G);
}
}  // namespace

Interval detail::psi_decrease_interval(const Interval& x, const Interval& q, const Interval& Gamma) {
  if (!(q.lo() > 0 && q.hi() < 1 && Gamma.lo() > 0)) {
    detail::note_domain();
    return Interval::entire();
  }
  if (x.hi() <= 0) return Interval(0.0);
  // h non-increasing: h(X) = [h(X.hi), h(X.lo)] with h = 0 on x <= 0.
  const double lo = x.hi() == detail::kInf ? -detail::kInf : h_point(x.hi(), q, Gamma).lo();
  const double hi = x.lo() <= 0 ? 0.0 : h_point(x.lo(), q, Gamma).hi();
  return Interval(lo, std::max(lo, hi));
}

Interval psi_decrease_derivative(const Interval& x, const Interval& q, const Interval& Gamma) {
  const Interval a = pow_q(x, q);
  const Interval d = a + Gamma;
  return Interval(-2.0) * Gamma * a * ((Interval(1.0) - q) * a + (Interval(1.0) + q) * Gamma) / (d * d * d);
}

}  // namespace certify
}  // namespace ftstune
