// Soundness of the interval scalar: every operation's enclosure contains the exact result,
// checked against MPFR at 256 bits with directed rounding (the check "lo <= exact" is done
// as "lo <= exact rounded down at 256 bits", which is stronger), at seeded random points and
// boxes; plus tightness at points (a result of "the whole line" would pass containment).

#include <mpfr.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <functional>
#include <random>

#include "certify/interval.hpp"
#include "certify/interval_core.hpp"

using namespace ftstune;
using namespace ftstune::certify;

namespace {

/// An MPFR number at 256 bits.
struct Mp {
  mpfr_t v;
  Mp() { mpfr_init2(v, 256); }
  explicit Mp(double x) {
    mpfr_init2(v, 256);
    mpfr_set_d(v, x, MPFR_RNDN);
  }
  ~Mp() { mpfr_clear(v); }
  Mp(const Mp&) = delete;
  Mp& operator=(const Mp&) = delete;
};

using MpFn = std::function<void(mpfr_t out, const double* args, mpfr_rnd_t rnd)>;

/// exact(args) ∈ X, checked with the exact value rounded down (>= lo) and up (<= hi).
bool encloses(const Interval& X, const MpFn& f, const double* args) {
  Mp dn, up;
  f(dn.v, args, MPFR_RNDD);
  f(up.v, args, MPFR_RNDU);
  return mpfr_cmp_d(dn.v, X.lo()) >= 0 && mpfr_cmp_d(up.v, X.hi()) <= 0;
}

double ulps_between(double a, double b) {
  if (a == b) return 0;
  const double u = std::max(std::fabs(std::nextafter(a, INFINITY) - a), std::fabs(std::nextafter(b, INFINITY) - b));
  return std::fabs(b - a) / u;
}

double random_double(std::mt19937_64& rng, int emin, int emax) {
  std::uniform_real_distribution<double> m(0.5, 1.0);
  std::uniform_int_distribution<int> e(emin, emax), sgn(0, 1);
  return (sgn(rng) ? -1 : 1) * std::ldexp(m(rng), e(rng));
}

/// A random box around a random centre, and random points in it (endpoints included).
Interval random_box(std::mt19937_64& rng, double c, double max_radius) {
  std::uniform_real_distribution<double> u(0, 1);
  const double r = max_radius * u(rng);
  return Interval(c - r * u(rng), c + r * u(rng));
}
double point_in(std::mt19937_64& rng, const Interval& X) {
  std::uniform_int_distribution<int> which(0, 9);
  const int w = which(rng);
  if (w == 0) return X.lo();
  if (w == 1) return X.hi();
  std::uniform_real_distribution<double> u(X.lo(), X.hi());
  return u(rng);
}

}  // namespace

TEST_CASE("rounding mode is round-to-nearest", "[certify][interval]") { REQUIRE(rounding_mode_ok()); }

TEST_CASE("+ - * / enclose the exact result at random points and are tight", "[certify][interval]") {
  std::mt19937_64 rng(1);
  const MpFn add = [](mpfr_t o, const double* a, mpfr_rnd_t r) { Mp x(a[0]), y(a[1]); mpfr_add(o, x.v, y.v, r); };
  const MpFn sub = [](mpfr_t o, const double* a, mpfr_rnd_t r) { Mp x(a[0]), y(a[1]); mpfr_sub(o, x.v, y.v, r); };
  const MpFn mul = [](mpfr_t o, const double* a, mpfr_rnd_t r) { Mp x(a[0]), y(a[1]); mpfr_mul(o, x.v, y.v, r); };
  const MpFn div = [](mpfr_t o, const double* a, mpfr_rnd_t r) { Mp x(a[0]), y(a[1]); mpfr_div(o, x.v, y.v, r); };
  long inexact = 0;
  for (int i = 0; i < 20000; ++i) {
    const int range = i % 4 == 0 ? 1000 : 60;  // some with huge/tiny magnitudes
    const double a[2] = {random_double(rng, -range, range), random_double(rng, -range, range)};
    const Interval X(a[0]), Y(a[1]);
    const Interval s = X + Y, d = X - Y, p = X * Y, q = X / Y;
    REQUIRE(encloses(s, add, a));
    REQUIRE(encloses(d, sub, a));
    REQUIRE(encloses(p, mul, a));
    REQUIRE(encloses(q, div, a));
    if (s.bounded()) REQUIRE(ulps_between(s.lo(), s.hi()) <= 1);
    // One ulp, or two below 2^-900 where the residual may underflow and both sides widen.
    const double tol_p = std::fabs(p.mid()) < 0x1p-890 ? 2 : 1;
    const double tol_q = std::fabs(q.mid()) < 0x1p-890 || std::fabs(a[0]) < 0x1p-890 || std::fabs(a[1]) < 0x1p-890 ? 2 : 1;
    if (p.bounded()) REQUIRE(ulps_between(p.lo(), p.hi()) <= tol_p);
    if (q.bounded()) REQUIRE(ulps_between(q.lo(), q.hi()) <= tol_q);
    if (!p.is_point()) ++inexact;
  }
  CHECK(inexact > 10000);  // most products are inexact: the widening was exercised
  // Exact results are not widened.
  CHECK((Interval(0.0) + Interval(0.0)).hi() == 0.0);
  CHECK((Interval(0.0) + Interval(0.0)).lo() == 0.0);
  CHECK((Interval(3.0) * Interval(0.5)).is_point());
  CHECK((Interval(1.5) - Interval(1.5)).is_point());
}

TEST_CASE("interval + - * / contain the results at points of random boxes", "[certify][interval]") {
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> c(-3, 3);
  for (int i = 0; i < 5000; ++i) {
    const Interval X = random_box(rng, c(rng), 2), Y = random_box(rng, c(rng), 2);
    for (int k = 0; k < 10; ++k) {
      const double a[2] = {point_in(rng, X), point_in(rng, Y)};
      REQUIRE(encloses(X + Y, [](mpfr_t o, const double* v, mpfr_rnd_t r) { Mp x(v[0]), y(v[1]); mpfr_add(o, x.v, y.v, r); }, a));
      REQUIRE(encloses(X * Y, [](mpfr_t o, const double* v, mpfr_rnd_t r) { Mp x(v[0]), y(v[1]); mpfr_mul(o, x.v, y.v, r); }, a));
      REQUIRE(encloses(sqr(X), [](mpfr_t o, const double* v, mpfr_rnd_t r) { Mp x(v[0]); mpfr_sqr(o, x.v, r); }, a));
      if (!Y.contains_zero())
        REQUIRE(encloses(X / Y, [](mpfr_t o, const double* v, mpfr_rnd_t r) { Mp x(v[0]), y(v[1]); mpfr_div(o, x.v, y.v, r); }, a));
    }
  }
  // x * x of one object is the square, never negative.
  const Interval Z(-1.0, 2.0);
  CHECK((Z * Z).lo() == 0.0);
  CHECK((Z * Interval(-1.0, 2.0)).lo() == -2.0);
}

namespace {
struct Unary {
  const char* name;
  std::function<Interval(const Interval&)> f;
  std::function<int(mpfr_t, mpfr_t, mpfr_rnd_t)> g;
  double lo, hi;  // sampling range of box centres
};
}  // namespace

TEST_CASE("elementary functions enclose MPFR's values at points of random boxes", "[certify][interval]") {
  const std::vector<Unary> fns = {
      {"sin", [](const Interval& x) { return sin(x); }, mpfr_sin, -20, 20},
      {"cos", [](const Interval& x) { return cos(x); }, mpfr_cos, -20, 20},
      {"exp", [](const Interval& x) { return exp(x); }, mpfr_exp, -30, 30},
      {"log", [](const Interval& x) { return log(x); }, mpfr_log, 1e-3, 50},
      {"atan", [](const Interval& x) { return atan(x); }, mpfr_atan, -20, 20},
      {"sqrt", [](const Interval& x) { return sqrt(x); }, mpfr_sqrt, 1e-3, 50},
      {"abs", [](const Interval& x) { return abs(x); }, [](mpfr_t o, mpfr_t x, mpfr_rnd_t r) { return mpfr_abs(o, x, r); }, -5, 5},
  };
  std::mt19937_64 rng(3);
  for (const Unary& u : fns) {
    INFO(u.name);
    std::uniform_real_distribution<double> c(u.lo, u.hi);
    for (int i = 0; i < 3000; ++i) {
      const double cc = c(rng);
      Interval X = random_box(rng, cc, i % 3 == 0 ? 4.0 : 0.01);
      if (u.lo > 0) X = Interval(std::max(u.lo, X.lo()), std::max(u.lo, X.hi()));
      const Interval Y = u.f(X);
      for (int k = 0; k < 8; ++k) {
        const double a[1] = {point_in(rng, X)};
        INFO("x = " << a[0] << " box " << X << " -> " << Y);
        REQUIRE(encloses(Y, [&](mpfr_t o, const double* v, mpfr_rnd_t r) { Mp x(v[0]); u.g(o, x.v, r); }, a));
      }
      // At a point the enclosure is tight (a few ulps).
      const double x0 = X.mid();
      const Interval P = u.f(Interval(x0));
      INFO("point " << x0 << " -> " << P);
      REQUIRE(ulps_between(P.lo(), P.hi()) <= 2);
    }
  }
}

TEST_CASE("sin and cos include their extrema inside a box", "[certify][interval]") {
  const double pi = 3.14159265358979323846;
  for (int k = -6; k <= 6; ++k) {
    const double c = k * pi / 2;
    const Interval X(c - 1e-3, c + 1e-3);
    const Interval s = sin(X), co = cos(X);
    const int m = ((k % 4) + 4) % 4;  // sin(kπ/2): 0, 1, 0, −1
    if (m == 1) CHECK(s.hi() >= 1.0);
    if (m == 3) CHECK(s.lo() <= -1.0);
    if (m == 0) CHECK(co.hi() >= 1.0);
    if (m == 2) CHECK(co.lo() <= -1.0);
    CHECK(s.hi() <= 1.0);
    CHECK(s.lo() >= -1.0);
  }
  CHECK(cos(Interval(3.0, 3.3)).lo() == -1.0);
  CHECK(sin(Interval(-100.0, 100.0)).lo() == -1.0);
  CHECK(sin(Interval(-100.0, 100.0)).hi() == 1.0);
}

TEST_CASE("atan2 encloses MPFR in all quadrants and across the branch cut", "[certify][interval]") {
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> c(-2, 2);
  for (int i = 0; i < 5000; ++i) {
    const Interval Y = random_box(rng, c(rng), 1.0), X = random_box(rng, c(rng), 1.0);
    const Interval A = atan2(Y, X);
    for (int k = 0; k < 8; ++k) {
      const double a[2] = {point_in(rng, Y), point_in(rng, X)};
      if (a[0] == 0 && a[1] == 0) continue;
      REQUIRE(encloses(A, [](mpfr_t o, const double* v, mpfr_rnd_t r) { Mp y(v[0]), x(v[1]); mpfr_atan2(o, y.v, x.v, r); }, a));
    }
  }
  const Interval cut = atan2(Interval(-0.1, 0.1), Interval(-1.0, -0.5));
  CHECK(cut.lo() <= -3.14159);
  CHECK(cut.hi() >= 3.14159);
}

TEST_CASE("pow(x, q) encloses MPFR, also for x touching 0 and negative q", "[certify][interval]") {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> c(0, 4), qd(-1.5, 1.5);
  for (int i = 0; i < 4000; ++i) {
    Interval X = random_box(rng, c(rng), 1.0);
    X = Interval(std::max(0.0, X.lo()), std::max(0.0, X.hi()));
    if (i % 5 == 0) X = Interval(0.0, X.hi());
    const double q0 = qd(rng);
    const Interval Q(q0, std::nextafter(q0, 2.0));
    const Interval P = pow(X, Q);
    for (int k = 0; k < 8; ++k) {
      const double a[2] = {point_in(rng, X), point_in(rng, Q)};
      if (a[0] == 0 && a[1] < 0) continue;  // +inf: not a real
      INFO(X << " ^ " << Q << " = " << P << " at " << a[0] << ", " << a[1]);
      REQUIRE(encloses(P, [](mpfr_t o, const double* v, mpfr_rnd_t r) { Mp x(v[0]), y(v[1]); mpfr_pow(o, x.v, y.v, r); }, a));
    }
  }
  // Touching 0: 0^q = 0 for q > 0, unbounded for q < 0.
  const Interval q(1.0 / 6);
  CHECK(pow(Interval(0.0, 2.0), q).lo() == 0.0);
  CHECK(std::isinf(pow(Interval(0.0, 2.0), -q).hi()));
  // pow_q: 0 on x <= 0, no domain event; pow: a domain event for negative bases.
  {
    FlagScope s;
    const Interval r = pow_q(Interval(-1.0, 4.0), Interval(0.5));
    CHECK(r.lo() == 0.0);
    CHECK(r.hi() >= 2.0);
    CHECK(s.clean());
  }
  {
    FlagScope s;
    (void)pow(Interval(-1.0, 4.0), Interval(0.5));
    CHECK(s.flags().domain == 1);
  }
  {
    FlagScope s;
    const Interval r = sqrt(Interval(0.0, 4.0));
    CHECK(r.lo() == 0.0);
    CHECK(r.hi() == 2.0);
    CHECK(s.clean());
    (void)sqrt(Interval(-1e-3, 4.0));
    CHECK(s.flags().domain == 1);
  }
}

TEST_CASE("division by an interval containing 0 is the whole line and a domain event", "[certify][interval]") {
  FlagScope s;
  const Interval r = Interval(1.0, 2.0) / Interval(-1.0, 1.0);
  CHECK(std::isinf(r.lo()));
  CHECK(std::isinf(r.hi()));
  CHECK(s.flags().domain == 1);
  const Interval z = Interval(1.0) / Interval(0.0, 1.0);
  CHECK(std::isinf(z.hi()));
  CHECK(s.flags().domain == 2);
}

TEST_CASE("comparisons decide when certain and record an undecided event otherwise", "[certify][interval]") {
  FlagScope s;
  CHECK(Interval(0.0, 1.0) < Interval(2.0, 3.0));
  CHECK_FALSE(Interval(2.0, 3.0) < Interval(0.0, 1.0));
  CHECK(Interval(0.0, 1.0) <= Interval(1.0, 3.0));
  CHECK(Interval(2.0) == Interval(2.0));
  CHECK(Interval(2.0) != Interval(3.0));
  CHECK(s.clean());
  (void)(Interval(0.0, 2.0) < Interval(1.0, 3.0));
  CHECK(s.flags().undecided == 1);
  (void)(Interval(0.0, 2.0) == Interval(1.0));
  CHECK(s.flags().undecided == 2);
  (void)(Interval(0.0, 2.0) > Interval(1.0));
  CHECK(s.flags().undecided == 3);
  {
    FlagScope inner;  // nested scopes add up
    (void)(Interval(0.0, 2.0) >= Interval(1.0));
    CHECK(inner.flags().undecided == 1);
  }
  CHECK(s.flags().undecided == 4);
  CHECK(isfinite(Interval(1.0, 2.0)));
  CHECK(s.flags().undecided == 4);
  (void)isfinite(Interval::entire());
  CHECK(s.flags().undecided == 5);
}

TEST_CASE("Rodrigues coefficients enclose sin θ/θ and (1 − cos θ)/θ² (and derivatives)", "[certify][interval]") {
  std::mt19937_64 rng(6);
  const auto A = [](mpfr_t o, const double* v, mpfr_rnd_t r) {  // sin(√t)/√t, 1024 bits, t > 0
    mpfr_t t, s;
    mpfr_inits2(1024, t, s, (mpfr_ptr)0);
    mpfr_set_d(t, v[0], MPFR_RNDN);
    mpfr_sqrt(t, t, MPFR_RNDN);
    mpfr_sin(s, t, MPFR_RNDN);
    mpfr_div(s, s, t, MPFR_RNDN);
    mpfr_set(o, s, r);  // 1024-bit error ≪ 2^-256: safe for a 256-bit directed check
    mpfr_clears(t, s, (mpfr_ptr)0);
  };
  const auto B = [](mpfr_t o, const double* v, mpfr_rnd_t r) {  // 2 sin²(θ/2)/θ²
    mpfr_t t, s;
    mpfr_inits2(1024, t, s, (mpfr_ptr)0);
    mpfr_set_d(t, v[0], MPFR_RNDN);
    mpfr_sqrt(t, t, MPFR_RNDN);
    mpfr_div_2ui(t, t, 1, MPFR_RNDN);
    mpfr_sin(s, t, MPFR_RNDN);
    mpfr_div(s, s, t, MPFR_RNDN);
    mpfr_sqr(s, s, MPFR_RNDN);
    mpfr_div_2ui(s, s, 1, MPFR_RNDN);
    mpfr_set(o, s, r);
    mpfr_clears(t, s, (mpfr_ptr)0);
  };
  std::uniform_real_distribution<double> e(-40, std::log2(14.0));
  for (int i = 0; i < 4000; ++i) {
    const double t0 = std::exp2(e(rng));
    const Interval T = i % 2 ? Interval(t0) : Interval(t0, t0 * (1 + 1e-3 * (i % 7)));
    Interval a, b;
    rodrigues_coefficients(T, a, b);
    for (int k = 0; k < 4; ++k) {
      const double x[1] = {point_in(rng, T)};
      INFO("t = " << x[0] << " T = " << T << " A = " << a << " B = " << b);
      REQUIRE(encloses(a, A, x));
      REQUIRE(encloses(b, B, x));
    }
    if (T.is_point()) {  // tight at points: a few ulps of the O(1) coefficients
      REQUIRE(a.width() <= 1e-15);
      REQUIRE(b.width() <= 1e-15);
    }
  }
  // At t = 0 exactly: A = 1, B = 1/2, with no branch.
  Interval a, b;
  FlagScope s;
  rodrigues_coefficients(Interval(0.0, 1e-3), a, b);
  CHECK(a.contains(1.0));
  CHECK(b.contains(0.5));
  CHECK(s.clean());
  // Derivative enclosures contain central differences of the double functions.
  for (double t : {1e-6, 0.01, 0.3, 2.0, 9.0, 12.0}) {
    const double h = 1e-5 * std::max(t, 1e-3);
    const auto Ad = [](double u) { return std::sin(std::sqrt(u)) / std::sqrt(u); };
    const auto Bd = [](double u) {  // ½ (sin(θ/2)/(θ/2))²: no cancellation at small θ
      const double h2 = std::sqrt(u) / 2, s = std::sin(h2) / h2;
      return s * s / 2;
    };
    const double dA = (Ad(t + h) - Ad(t - h)) / (2 * h), dB = (Bd(t + h) - Bd(t - h)) / (2 * h);
    const Interval DA = detail::rodrigues_dA(Interval(t - h, t + h));
    const Interval DB = detail::rodrigues_dB(Interval(t - h, t + h));
    INFO("t = " << t << " dA " << dA << " in " << DA << ", dB " << dB << " in " << DB);
    CHECK(DA.lo() - 1e-6 <= dA);
    CHECK(dA <= DA.hi() + 1e-6);
    CHECK(DB.lo() - 1e-6 <= dB);
    CHECK(dB <= DB.hi() + 1e-6);
  }
}

TEST_CASE("z_K's interval enclosure is finite across s_K = 0 and contains the exact values", "[certify][interval]") {
  std::mt19937_64 rng(7);
  const Interval q = Interval(1.0) - Interval(1.0) / Interval(1.2);  // q = 1 − 1/p
  std::uniform_real_distribution<double> c(-0.5, 0.5);
  for (int i = 0; i < 3000; ++i) {
    Vec3<Interval> S;
    const double rad = i % 2 ? 0.3 : 1e-4;
    for (int j = 0; j < 3; ++j) S(j) = random_box(rng, i % 3 == 0 ? 0.0 : c(rng), rad);
    if (i % 3 == 0)
      for (int j = 0; j < 3; ++j) S(j) = Interval(std::min(S(j).lo(), 0.0), std::max(S(j).hi(), 0.0));
    FlagScope flags;
    const Vec3<Interval> Z = z_K(S, q);
    REQUIRE(flags.clean());
    for (int j = 0; j < 3; ++j) REQUIRE(Z(j).bounded());
    for (int k = 0; k < 8; ++k) {
      const double s[3] = {point_in(rng, S(0)), point_in(rng, S(1)), point_in(rng, S(2))};
      for (int j = 0; j < 3; ++j) {
        const auto zj = [j](mpfr_t o, const double* v, mpfr_rnd_t r) {
          mpfr_t n2, t, qq;
          mpfr_inits2(512, n2, t, qq, (mpfr_ptr)0);
          mpfr_set_d(n2, 0.0, MPFR_RNDN);
          for (int m = 0; m < 3; ++m) {
            mpfr_set_d(t, v[m], MPFR_RNDN);
            mpfr_sqr(t, t, MPFR_RNDN);
            mpfr_add(n2, n2, t, MPFR_RNDN);
          }
          if (mpfr_zero_p(n2)) {
            mpfr_set_d(o, 0.0, r);
          } else {
            mpfr_set_d(qq, 1.2, MPFR_RNDN);
            mpfr_ui_div(qq, 1, qq, MPFR_RNDN);
            mpfr_ui_sub(qq, 1, qq, MPFR_RNDN);  // q = 1 − 1/p at 512 bits
            mpfr_neg(qq, qq, MPFR_RNDN);
            mpfr_pow(n2, n2, qq, MPFR_RNDN);
            mpfr_set_d(t, v[j], MPFR_RNDN);
            mpfr_mul(t, t, n2, MPFR_RNDN);
            mpfr_set(o, t, r);
          }
          mpfr_clears(n2, t, qq, (mpfr_ptr)0);
        };
        INFO("component " << j << " of z_K over " << S.transpose() << " = " << Z(j));
        REQUIRE(encloses(Z(j), zj, s));
      }
    }
  }
  // The Jet version: bounded values, unbounded derivatives at s = 0 (not NaN).
  using J3 = IJet<3>;
  Vec3<J3> S;
  for (int j = 0; j < 3; ++j) S(j) = J3(Interval(-1e-3, 1e-3), j);
  FlagScope flags;
  const Vec3<J3> Z = z_K(S, J3(q));
  CHECK(flags.clean());
  for (int j = 0; j < 3; ++j) {
    CHECK(Z(j).a.bounded());
    CHECK_FALSE(Z(j).v[j].bounded());
    CHECK_FALSE(std::isnan(Z(j).v[j].lo()));
  }
}
