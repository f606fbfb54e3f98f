#pragma once
// Interval-safe versions of the core's branchy functions, for Interval and for
// ceres::Jet<Interval, N> (interval forward-mode derivatives). They are found by
// argument-dependent lookup from the core's unqualified calls (pow_q, z_K,
// rodrigues_coefficients; see the [certify] notes in src/), so including this header
// before instantiating a core template on an interval scalar is all it takes.
//
// Derivative enclosures (Jet part): for each elementary operation with value enclosure
// f(X) the derivative part is f'(X)·dX, with f'(X) an enclosure of f' over the whole
// argument interval X (a Clarke-gradient enclosure where f is only Lipschitz, e.g. abs at 0,
// and an unbounded interval where f' is unbounded, e.g. x^q at 0). By the chain rule the
// Jet's derivative part encloses ∂f/∂x_j over the whole box, which is what the mean-value
// form (centred_form.hpp) needs.

#include <ceres/jet.h>

#include <type_traits>

#include "certify/interval.hpp"
#include "src/numeric.hpp"  // pow_q
#include "src/so3.hpp"

namespace ftstune {
namespace certify {

template <int N>
using IJet = ceres::Jet<Interval, N>;

// ---------------------------------------------------------------------------------------
// Rodrigues coefficients A(t) = sin θ/θ, B(t) = (1 − cos θ)/θ², t = θ² (so3.hpp, patch P1).
// Both are entire functions of t. For 0 <= t <= kSeriesMax they are evaluated from their
// alternating Taylor series in t with kTerms terms plus the remainder bound |R| <= first
// omitted term (valid because the terms decrease in magnitude from there on for these t),
// all in interval arithmetic: no branch on t, and an enclosure of the exact coefficients at
// t = 0 too. Beyond kSeriesMax: the closed forms, where θ >= 1 (no division by ~0).

namespace detail {
inline constexpr int kTerms = 18;
inline constexpr double kSeriesMax = 1.0;  // θ <= 1: no cancellation; |term 18| < 1/37! < 1e-43

/// Enclosures of the Taylor coefficients (cA_n = (−1)^n/(2n+1)!, cB_n = (−1)^n/(2n+2)!,
/// and those of A'(t), B'(t)), computed once in interval arithmetic.
struct RodriguesSeries {
  Interval cA[kTerms + 1], cB[kTerms + 1], dA[kTerms + 1], dB[kTerms + 1];
  RodriguesSeries();
};
const RodriguesSeries& rodrigues_series();

/// Σ_{n<kTerms} c_n t^n + [−1, 1]·|c_kTerms|·t_hi^kTerms (Horner in interval arithmetic).
Interval series_eval(const Interval* c, const Interval& t);

/// A(t), B(t), A'(t), B'(t) enclosed over the interval t (t >= 0).
Interval rodrigues_A(const Interval& t);
Interval rodrigues_B(const Interval& t);
Interval rodrigues_dA(const Interval& t);
Interval rodrigues_dB(const Interval& t);
}  // namespace detail

/// Interval overload of ftstune::rodrigues_coefficients (src/so3.hpp).
void rodrigues_coefficients(const Interval& theta2, Interval& A, Interval& B);

template <int N>
void rodrigues_coefficients(const IJet<N>& theta2, IJet<N>& A, IJet<N>& B) {
  A = IJet<N>(detail::rodrigues_A(theta2.a), detail::rodrigues_dA(theta2.a) * theta2.v);
  B = IJet<N>(detail::rodrigues_B(theta2.a), detail::rodrigues_dB(theta2.a) * theta2.v);
}

// ---------------------------------------------------------------------------------------
// pow_q (gains.hpp): 0 for x <= 0, x^q for x > 0. Interval version in interval.hpp.

/// Jet version: value pow_q(X), derivative q x^{q−1} over X ∩ (0, inf) joined with 0
/// (the derivative on x < 0): [0, +inf) when X touches 0. The exponent must be a constant
/// (zero derivative part), as it is in the core (a gain); otherwise a domain event.
template <int N>
IJet<N> pow_q(const IJet<N>& x, const IJet<N>& q) {
  for (int j = 0; j < N; ++j)
    if (!(q.v[j].is_point() && q.v[j].lo() == 0)) ftstune::certify::detail::note_domain();
  const Interval value = pow_q(x.a, q.a);
  Interval d;
  if (x.a.hi() <= 0) {
    d = Interval(0.0);
  } else if (x.a.lo() > 0) {
    d = q.a * pow(x.a, q.a - Interval(1.0));
  } else {
    d = hull(Interval(0.0), q.a * pow(Interval(0.0, x.a.hi()), q.a - Interval(1.0)));
  }
  return IJet<N>(value, d * x.v);
}

// ---------------------------------------------------------------------------------------
// z_K(s) = s / (sᵀs)^q (attitude_law.hpp, eq 60), 0 at s = 0.
//
// Interval version, finite and tight across s = 0: component i is f(s_i, c_i) =
// s_i (s_i² + c_i)^{−q} with c_i = Σ_{j≠i} s_j² >= 0. For 0 <= q < 1/2, f is increasing
// in s_i (∂f/∂s_i = (s_i² + c)^{−q−1}((1 − 2q)s_i² + c) >= 0) and |f| is decreasing in c,
// so over s_i ∈ [a, b], c_i ∈ [c0, c1] (treated as independent: an over-approximation)
//   sup f = f(b, c0) if b >= 0 else f(b, c1),   inf f = f(a, c0) if a <= 0 else f(a, c1),
// with f(0, ·) = 0 (the limit; |f| <= |s_i|^{1−2q}). Each corner value is itself enclosed
// in interval arithmetic and its outer bound taken.
namespace detail {
Vec3<Interval> z_K_interval(const Vec3<Interval>& s, const Interval& q);
}
/// (Non-template: preferred by overload resolution over the core's template. Code inside
/// namespace certify that calls z_K on doubles must say `using ftstune::z_K;`.)
inline Vec3<Interval> z_K(const Vec3<Interval>& s, const Interval& q) { return detail::z_K_interval(s, q); }

/// Jet version: value as above; derivative ∂z/∂s = (sᵀs)^{−q} (I − 2q u uᵀ), u = s/|s|,
/// with u_i u_j enclosed in [−1, 1] (diagonal [0, 1]) where sᵀs touches 0 (then the factor
/// (sᵀs)^{−q} is unbounded, and so is every derivative that s actually depends on).
template <int N>
Vec3<IJet<N>> z_K(const Vec3<IJet<N>>& s, const IJet<N>& q) {
  for (int j = 0; j < N; ++j)
    if (!(q.v[j].is_point() && q.v[j].lo() == 0)) ftstune::certify::detail::note_domain();
  const Vec3<Interval> sa(s(0).a, s(1).a, s(2).a);
  const Vec3<Interval> za = detail::z_K_interval(sa, q.a);
  const Interval n2 = sqr(sa(0)) + sqr(sa(1)) + sqr(sa(2));
  const Interval P = pow(Interval(std::max(0.0, n2.lo()), n2.hi()), -q.a);
  Vec3<IJet<N>> z;
  for (int i = 0; i < 3; ++i) {
    Eigen::Matrix<Interval, N, 1> dz = Eigen::Matrix<Interval, N, 1>::Constant(Interval(0.0));
    for (int j = 0; j < 3; ++j) {
      Interval u;
      if (n2.lo() > 0) {
        u = intersect((sa(i) * sa(j)) / n2, i == j ? Interval(0.0, 1.0) : Interval(-1.0, 1.0));
      } else {
        u = i == j ? Interval(0.0, 1.0) : Interval(-1.0, 1.0);
      }
      const Interval Dij = P * ((i == j ? Interval(1.0) : Interval(0.0)) - Interval(2.0) * q.a * u);
      dz += Dij * s(j).v;
    }
    z(i) = IJet<N>(za(i), dz);
  }
  return z;
}

// ---------------------------------------------------------------------------------------
// The ψ part of the one-step decrease, h(x) = ½(Φ² − 1) x with Φ = (a − Γ)/(a + Γ),
// a = pow_q(x, q) (eqs 68-69: ½ψ_{k+1}ᵀJψ_{k+1} − ½ψ_kᵀJψ_k = h(ψ_kᵀJψ_k)).
// h(x) = −2Γ x a/(a + Γ)², h = 0 for x <= 0, and for x > 0
//   h'(x) = −2Γ a ((1 − q) a + (1 + q) Γ)/(a + Γ)³ < 0,
// finite at x = 0 (h is C¹ there), so h is non-increasing: h(X) = [h(X.hi), h(X.lo)].

template <class T>
T psi_decrease(const T& x, const T& q, const T& Gamma) {
  using ftstune::pow_q;  // the core's, for double (and ceres::Jet<double>)
  const T a = pow_q(x, q);
  const T Phi = (a - Gamma) / (a + Gamma);
  return (Phi * Phi - T(1)) * x / T(2);
}

namespace detail {
Interval psi_decrease_interval(const Interval& x, const Interval& q, const Interval& Gamma);
}
inline Interval psi_decrease(const Interval& x, const Interval& q, const Interval& Gamma) {
  return detail::psi_decrease_interval(x, q, Gamma);
}
/// h'(x) over the interval x (the formula above; 0 on the part x <= 0).
Interval psi_decrease_derivative(const Interval& x, const Interval& q, const Interval& Gamma);

template <int N>
IJet<N> psi_decrease(const IJet<N>& x, const IJet<N>& q, const IJet<N>& Gamma) {
  for (int j = 0; j < N; ++j)
    if (!(q.v[j].is_point() && q.v[j].lo() == 0 && Gamma.v[j].is_point() && Gamma.v[j].lo() == 0))
      ftstune::certify::detail::note_domain();
  return IJet<N>(detail::psi_decrease_interval(x.a, q.a, Gamma.a),
                 psi_decrease_derivative(x.a, q.a, Gamma.a) * x.v);
}

/// The value (scalar) part of a double, an Interval or a Jet.
inline const Interval& value_of(const Interval& x) { return x; }
template <int N>
const Interval& value_of(const IJet<N>& x) {
  return x.a;
}

}  // namespace certify
}  // namespace ftstune
