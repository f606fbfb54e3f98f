#pragma once
// SO(3) maps: hat (eq 3), vee, exp (Rodrigues), log, attitude error angle (eq 96).
// Templated on the scalar so ceres::Jet passes through; every branch avoids
// sqrt/atan2 at exactly zero so Jet derivatives stay finite at the identity.
// Arguments are Eigen expressions (MatrixBase): so3_log(A * B) needs no wrapper; each
// function evaluates its argument once.

#include <Eigen/Dense>
#include <cmath>

#include "src/angle_core.hpp"
#include "src/lanes.hpp"

namespace ftstune {

template <class T> using Vec3 = Eigen::Matrix<T, 3, 1>;
template <class T> using Mat3 = Eigen::Matrix<T, 3, 3>;
using Vec3d = Vec3<double>;
using Mat3d = Mat3<double>;

/// x^ : R^3 -> so(3), eq (3): hat(x) y = x × y.
template <class D>
Mat3<typename D::Scalar> hat(const Eigen::MatrixBase<D>& x_in) {
  using T = typename D::Scalar;
  const Vec3<T> x = x_in;
  Mat3<T> X;
  X << T(0), -x(2), x(1),
       x(2), T(0), -x(0),
       -x(1), x(0), T(0);
  return X;
}

/// Inverse of hat; for a general matrix it returns vee of its skew part.
template <class D>
Vec3<typename D::Scalar> vee(const Eigen::MatrixBase<D>& X_in) {
  using T = typename D::Scalar;
  const Mat3<T> X = X_in;
  return Vec3<T>((X(2, 1) - X(1, 2)) / T(2), (X(0, 2) - X(2, 0)) / T(2), (X(1, 0) - X(0, 1)) / T(2));
}

/// Below this θ² (θ ≈ 0.1 rad) the Rodrigues coefficients and asin(s)/s are evaluated by their
/// series (no sin, cos or atan2: one step's rotation and a converged attitude error lie here).
inline constexpr double kSeriesTheta2 = 1e-2;

/// Rodrigues coefficients A = sin θ/θ and B = (1 − cos θ)/θ² as functions of θ² = theta2.
/// Below θ² = 1e-2 they use their Taylor series in θ² to θ¹⁰ (the first term left out is below
/// 2e-22 of the value).
/// Customisation point: so3_exp and so3_exp_minus_identity call it unqualified, so a scalar
/// type may supply its own overload (found by argument-dependent lookup). An interval scalar
/// must (certify/interval_core.hpp): the branch on θ² is undecided on a box straddling 1e-2,
/// and the truncated series does not enclose the exact coefficients.
template <class T>
void rodrigues_coefficients(const T& theta2, T& A, T& B) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const mask_t<T> small = theta2 < T(kSeriesTheta2);  // per lane; series lanes see θ² = 1 in Rodrigues
  A = T(0);
  B = T(0);
  if (any(small)) {
    const T t = theta2;
    A = T(1) - t * (T(1.0 / 6) - t * (T(1.0 / 120) - t * (T(1.0 / 5040) - t * (T(1.0 / 362880) - t * T(1.0 / 39916800)))));
    B = T(0.5) - t * (T(1.0 / 24) - t * (T(1.0 / 720) - t * (T(1.0 / 40320) - t * (T(1.0 / 3628800) - t * T(1.0 / 479001600)))));
  }
  if (!all(small)) {
    const T t2 = where(small, T(1), theta2);
    const T theta = sqrt(t2);
    T sin_theta, cos_theta;
    sin_cos(theta, sin_theta, cos_theta);
    const T A_gen = sin_theta / theta;
    // (1 − cos θ)/θ² cancels for small θ (~100 ulp at θ = 0.1): A²/(1 + cos θ) is the same
    // value without cancellation while cos θ > 0
    const T B_gen = where(cos_theta > T(0), T(A_gen * A_gen / (T(1) + cos_theta)), T((T(1) - cos_theta) / t2));
    A = where(small, A, A_gen);
    B = where(small, B, B_gen);
  }
}

/// asin(s)/s by its series in s² = s2 < kSeriesTheta2, to s¹⁴ (the first term left out is below
/// 2e-18 of the value): θ/sin θ for θ < π/2.
template <class T>
T asin_over_s(const T& s2) {
  return T(1) + s2 * (T(1.0 / 6) + s2 * (T(3.0 / 40) + s2 * (T(5.0 / 112) + s2 * (T(35.0 / 1152) +
         s2 * (T(63.0 / 2816) + s2 * (T(231.0 / 13312) + s2 * T(143.0 / 10240)))))));
}

/// exp : so(3) -> SO(3), Rodrigues: I + (sin θ/θ) W + ((1 − cos θ)/θ²) W².
template <class D>
Mat3<typename D::Scalar> so3_exp(const Eigen::MatrixBase<D>& w_in) {
  using T = typename D::Scalar;
  const Vec3<T> w = w_in;
  const T theta2 = w.squaredNorm();
  T A, B;
  rodrigues_coefficients(theta2, A, B);
  const Mat3<T> W = hat(w);
  return Mat3<T>::Identity() + A * W + B * (W * W);
}

/// exp(w^) − I = A W + B W², without forming exp(w^): the O(|w|) increment is not recovered
/// by cancellation against the O(1) diagonal of exp(w^) (certify's Morse increment).
template <class D>
Mat3<typename D::Scalar> so3_exp_minus_identity(const Eigen::MatrixBase<D>& w_in) {
  using T = typename D::Scalar;
  const Vec3<T> w = w_in;
  const T theta2 = w.squaredNorm();
  T A, B;
  rodrigues_coefficients(theta2, A, B);
  const Mat3<T> W = hat(w);
  return A * W + B * (W * W);
}

/// log : SO(3) -> so(3) as a rotation vector with angle in [0, π].
/// Three regimes: below θ ≈ 0.1 the series of asin(s)/s (s = sin θ, asin_over_s: no sqrt at
/// zero, no atan2); the generic atan2 form; and near π the axis from the
/// symmetric part (R + Rᵀ)/2 = cos θ I + (1 − cos θ) n nᵀ, signed by the skew part.
template <class D>
Vec3<typename D::Scalar> so3_log(const Eigen::MatrixBase<D>& R_in) {
  using T = typename D::Scalar;
  using std::atan2;
  using std::sqrt;
  const Mat3<T> R = R_in;
  const Vec3<T> v = vee(R);  // sin θ · n
  const T s2 = v.squaredNorm();
  T c = (R.trace() - T(1)) / T(2);
  c = where(c > T(1), T(1), c);
  c = where(c < T(-1), T(-1), c);
  // per lane for a lane type: each regime is evaluated when some lane is in it, on arguments
  // made benign for the lanes that are not, and every lane selects its own regime
  const mask_t<T> series = c > T(0) && s2 < T(kSeriesTheta2);
  Vec3<T> out_series = Vec3<T>::Zero();
  if (any(series)) {
    out_series = v * asin_over_s(s2);
    if (all(series)) return out_series;
  }
  const T s = sqrt(s2);
  const T theta = atan2(s, c);
  const mask_t<T> generic = !series && c > T(-0.99);
  Vec3<T> out_generic = Vec3<T>::Zero();
  if (any(generic)) {
    out_generic = v * (theta / where(generic, s, T(1)));
    if (all(generic)) return out_generic;
  }
  const mask_t<T> near_pi = !series && !generic;
  // Near π: n nᵀ = (S − c I)/(1 − c); take the column with the largest diagonal (the first on
  // ties). Lanes not near π see θ = π about e1.
  const T cp = where(near_pi, c, T(-1));
  const Mat3<T> Rp = where(near_pi, R, Mat3<T>(Vec3<T>(T(1), T(-1), T(-1)).asDiagonal()));
  const Vec3<T> vp = where(near_pi, v, Vec3<T>(Vec3<T>::Zero()));
  const Mat3<T> nn = ((Rp + Rp.transpose()) / T(2) - cp * Mat3<T>::Identity()) / (T(1) - cp);
  const mask_t<T> pick1 = nn(1, 1) > nn(0, 0);
  const T d01 = where(pick1, nn(1, 1), nn(0, 0));
  const mask_t<T> pick2 = nn(2, 2) > d01;
  const Vec3<T> col = where(pick2, Vec3<T>(nn.col(2)), where(pick1, Vec3<T>(nn.col(1)), Vec3<T>(nn.col(0))));
  const T dii = where(pick2, nn(2, 2), d01);
  Vec3<T> n = col / sqrt(dii);
  n = where(n.dot(vp) < T(0), Vec3<T>(-n), n);
  const Vec3<T> out_pi = where(near_pi, theta, T(M_PI)) * n;
  if (all(near_pi)) return out_pi;
  return where(series, out_series, where(generic, out_generic, out_pi));
}

/// Principal rotation angle of an attitude error Q, eq (96): acos((tr Q − 1)/2).
/// Computed as atan2(|vee(Q)|, (tr Q − 1)/2), the same angle without acos's loss
/// of accuracy near 0 (acos gives ~1e-8 rad of rounding noise at Q = I); below θ ≈ 0.1 as
/// |vee(Q)| asin_over_s(|vee(Q)|²); above, for double and lanes, by the core's own atan2
/// (src/angle_core.hpp, within 2 ulp: lanes need no libm call; the angle is an output, no law
/// reads it).
template <class D>
typename D::Scalar attitude_error_angle(const Eigen::MatrixBase<D>& Q_in) {
  using T = typename D::Scalar;
  using std::atan2;
  using std::sqrt;
  const Mat3<T> Q = Q_in;
  const T s2 = vee(Q).squaredNorm();
  const T c = (Q.trace() - T(1)) / T(2);
  const mask_t<T> zero = s2 == T(0);
  if (all(zero)) return where(c > T(0), T(0), T(M_PI));
  const T s = sqrt(where(zero, T(1), s2));
  const mask_t<T> series = !zero && c > T(0) && s2 < T(kSeriesTheta2);
  if (all(series)) return s * asin_over_s(s2);
  T generic;
  if constexpr (std::is_same_v<T, double> || is_lane_type_v<T>)
    generic = powcore::angle_core<T>(s, c);  // the same operations on every lane (src/angle_core.hpp)
  else
    generic = atan2(s, c);
  if (none(zero) && none(series)) return generic;
  const T by_series = any(series) ? T(s * asin_over_s(s2)) : T(0);
  return where(zero, where(c > T(0), T(0), T(M_PI)), where(series, by_series, generic));
}

/// ‖RᵀR − I‖ (Frobenius): how far a matrix is from SO(3)'s orthogonality.
template <class D>
typename D::Scalar orthogonality_error(const Eigen::MatrixBase<D>& R_in) {
  using T = typename D::Scalar;
  const Mat3<T> R = R_in;
  return (R.transpose() * R - Mat3<T>::Identity()).norm();
}

}  // namespace ftstune
