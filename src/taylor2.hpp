#pragma once
// Taylor2: a second-order Taylor number x(s) = v + d s + dd s²/2 in one variable, for
// exact first and second time derivatives through the (templated) laws: the continuous-
// time desired attitude needs Ω_d and Ω̇_d of R_d(φ_c(t)). Ceres' nested Jets do not
// convert from double, which the laws' T(2)-style constants need; this type does.

#include <Eigen/Core>
#include <cmath>

namespace ftstune {

struct Taylor2 {
  double v = 0, d = 0, dd = 0;  // value, first and second derivative
  Taylor2() = default;
  Taylor2(double x) : v(x) {}  // NOLINT: implicit, like a scalar constant
  Taylor2(double x, double dx, double ddx) : v(x), d(dx), dd(ddx) {}

  Taylor2& operator+=(const Taylor2& o) { v += o.v, d += o.d, dd += o.dd; return *this; }
  Taylor2& operator-=(const Taylor2& o) { v -= o.v, d -= o.d, dd -= o.dd; return *this; }
  Taylor2& operator*=(const Taylor2& o) { return *this = *this * o; }
  Taylor2& operator/=(const Taylor2& o) { return *this = *this / o; }

  friend Taylor2 operator+(const Taylor2& a, const Taylor2& b) { return {a.v + b.v, a.d + b.d, a.dd + b.dd}; }
  friend Taylor2 operator-(const Taylor2& a, const Taylor2& b) { return {a.v - b.v, a.d - b.d, a.dd - b.dd}; }
  friend Taylor2 operator-(const Taylor2& a) { return {-a.v, -a.d, -a.dd}; }
  friend Taylor2 operator+(const Taylor2& a) { return a; }
  friend Taylor2 operator*(const Taylor2& a, const Taylor2& b) {
    return {a.v * b.v, a.d * b.v + a.v * b.d, a.dd * b.v + 2 * a.d * b.d + a.v * b.dd};
  }
  friend Taylor2 operator/(const Taylor2& a, const Taylor2& b) {
    const double z = a.v / b.v;
    const double zd = (a.d - z * b.d) / b.v;
    return {z, zd, (a.dd - 2 * zd * b.d - z * b.dd) / b.v};
  }
  friend bool operator<(const Taylor2& a, const Taylor2& b) { return a.v < b.v; }
  friend bool operator>(const Taylor2& a, const Taylor2& b) { return a.v > b.v; }
  friend bool operator<=(const Taylor2& a, const Taylor2& b) { return a.v <= b.v; }
  friend bool operator>=(const Taylor2& a, const Taylor2& b) { return a.v >= b.v; }
  friend bool operator==(const Taylor2& a, const Taylor2& b) { return a.v == b.v; }
  friend bool operator!=(const Taylor2& a, const Taylor2& b) { return a.v != b.v; }

  /// x^y for a constant exponent y (its derivatives are ignored: exponents are gains).
  friend Taylor2 pow(const Taylor2& x, const Taylor2& y) {
    const double q = y.v;
    const double f = std::pow(x.v, q), f1 = q * std::pow(x.v, q - 1), f2 = q * (q - 1) * std::pow(x.v, q - 2);
    return {f, f1 * x.d, f2 * x.d * x.d + f1 * x.dd};
  }
  friend Taylor2 sqrt(const Taylor2& x) {
    const double f = std::sqrt(x.v);
    return {f, x.d / (2 * f), x.dd / (2 * f) - x.d * x.d / (4 * f * x.v)};
  }
  friend Taylor2 abs(const Taylor2& x) { return x.v < 0 ? -x : x; }
  friend bool isfinite(const Taylor2& x) { return std::isfinite(x.v) && std::isfinite(x.d) && std::isfinite(x.dd); }
};

}  // namespace ftstune

namespace Eigen {
template <>
struct NumTraits<ftstune::Taylor2> : NumTraits<double> {
  typedef ftstune::Taylor2 Real;
  typedef ftstune::Taylor2 NonInteger;
  typedef ftstune::Taylor2 Nested;
  typedef ftstune::Taylor2 Literal;
  enum { IsComplex = 0, IsInteger = 0, IsSigned = 1, RequireInitialization = 1, ReadCost = 3, AddCost = 3, MulCost = 9 };
};
}  // namespace Eigen
