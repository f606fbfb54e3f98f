#pragma once
// Discrete FTS position law, section 4: eqs (35), (37), (47), (49)-(50), (55).
//
//   l_k   = Δt ṽ_k + β (b̃_{k+1} + b̃_k) / (b̃_kᵀ P b̃_k)^q            (37)
//   Δt ṽ_{k+1} = [ ((a − κ)/(a + κ)) c l_k − 2β b̃_{k+1} ] / (c + β)    (55, safe form)
//   φ̄_k  = m (v_k + Δt g e3 − v_d,k+1) − m ṽ_{k+1}                   (47)
//
// with a = (l_kᵀl_k)^q, c = (b̃_{k+1}ᵀPb̃_{k+1})^q, d = (b̃_kᵀPb̃_k)^q, q = 1 − 1/p.
// (47) prints ṽd_{k+1}; it is the desired velocity v_d,k+1 (docs/readings.md).

#include "src/gains.hpp"
#include "src/lanes.hpp"
#include "src/status.hpp"

namespace ftstune {

/// Discrete position tracking errors at step k, in the discrete reading (docs/readings.md):
/// v_d,k = (b_d,k+1 − b_d,k)/Δt makes b̃_{k+1} = b̃_k + Δt ṽ_k exact.
template <class T>
struct PositionErrors {
  Vec3<T> b_err;       // b̃_k
  Vec3<T> v_err;       // ṽ_k
  Vec3<T> b_err_next;  // b̃_{k+1} = b̃_k + Δt ṽ_k
  Vec3<T> vd_next;     // v_d,k+1
};

template <class T>
PositionErrors<T> discrete_position_errors(const Vec3<T>& b, const Vec3<T>& v,
                                           const Vec3d& bd_k, const Vec3d& bd_k1,
                                           const Vec3d& bd_k2, const T& dt) {
  PositionErrors<T> e;
  e.b_err = b - bd_k.template cast<T>();
  const Vec3<T> vd_k = (bd_k1 - bd_k).template cast<T>() / dt;
  e.v_err = v - vd_k;
  e.b_err_next = e.b_err + dt * e.v_err;
  e.vd_next = (bd_k2 - bd_k1).template cast<T>() / dt;
  return e;
}

template <class T>
struct DiscretePositionOut {
  Vec3<T> phi;          // force φ_k = φ̄_k / Δt (N), inertial frame
  Vec3<T> l;            // l_k, eq (37)
  Vec3<T> v_err_next;   // target ṽ_{k+1}, eq (55)
  T V_pos = T(0);       // ½ b̃ᵀPb̃, eq (35)
  T V_l = T(0);         // ½ lᵀl, eq (46)
  T B = T(0);           // B(b̃_k), eq (38)
  T Lk = T(0);          // L_k, eq (50)
  law_status_t<T> status;  // singular where the law is undefined or its output is not finite
};

/// The law in the form that stays finite where b̃_{k+1} or l_k is exactly zero.
/// The true singularity of (37), b̃_k = 0 with b̃_{k+1} + b̃_k ≠ 0 (ṽ_k ≠ 0), and any
/// overflow of β(...)/d, is reported as a singular status with φ = 0.
template <class T>
DiscretePositionOut<T> discrete_position_law(const DiscreteGainsT<T>& gains, const PlantT<T>& plant,
                                             const PositionErrors<T>& e, const Vec3<T>& v,
                                             const T& dt) {
  DiscretePositionOut<T> out;
  const T q = gains.q();
  const Vec3<T> sum = e.b_err_next + e.b_err;
  const T x_k = e.b_err.dot(gains.P * e.b_err);
  const T x_k1 = e.b_err_next.dot(gains.P * e.b_err_next);
  const T d = pow_q(x_k, q);
  const T c = pow_q(x_k1, q);
  out.V_pos = x_k / T(2);
  out.B = (d - gains.beta) / (d + gains.beta);  // eq (38)

  Vec3<T> pull = Vec3<T>::Zero();  // β (b̃_{k+1} + b̃_k) / d
  const mask_t<T> d_pos = d > T(0);
  mask_t<T> singular = mask_t<T>(false);
  if (all(d_pos)) {
    pull = gains.beta * sum / d;
  } else {
    singular = !d_pos && !(sum.squaredNorm() == T(0));
    fail_where(out.status, singular, StatusCode::singular, "position law (37) singular: b_err = 0 with v_err != 0");
    if (all(singular)) {
      out.phi.setZero();
      return out;
    }
    // lanes (a plain scalar: none) with d > 0 next to lanes with d = 0; singular lanes go on
    // with pull = 0 and get φ = 0 below
    if (any(d_pos)) pull = where(d_pos, Vec3<T>(gains.beta * sum / where(d_pos, d, T(1))), pull);
  }
  out.l = dt * e.v_err + pull;  // eq (37)
  const T a = pow_q(T(out.l.squaredNorm()), q);
  out.V_l = out.l.squaredNorm() / T(2);
  out.Lk = (a - gains.kappa) / (a + gains.kappa);  // eq (50)
  // eq (55), safe form: Δt ṽ_{k+1} = [L_k c l_k − 2β b̃_{k+1}] / (c + β)
  out.v_err_next = (out.Lk * c * out.l - T(2) * gains.beta * e.b_err_next) / ((c + gains.beta) * dt);
  const Vec3<T> e3(T(0), T(0), T(1));
  // eq (47) divided by Δt: φ_k = (m/Δt)(v_k + Δt g e3 − v_d,k+1 − ṽ_{k+1})
  out.phi = plant.m * (v + dt * plant.g * e3 - e.vd_next - out.v_err_next) / dt;
  const mask_t<T> bad = !(finite_mask(out.phi) && finite_mask(out.l));
  fail_where(out.status, bad, StatusCode::singular, "position law (47): the force phi_k or l_k (37) is not finite");
  if (any(bad || singular)) out.phi = where(bad || singular, Vec3<T>(Vec3<T>::Zero()), out.phi);
  return out;
}

/// Eq (55) exactly as printed, with κ/a, β/c, β/d: defined only where a, c, d > 0.
/// Kept as the reference the safe form is tested against.
template <class T>
Vec3<T> discrete_position_law_literal_v_next(const DiscreteGainsT<T>& gains,
                                             const PositionErrors<T>& e, const T& dt) {
  using std::pow;
  const T q = gains.q();
  const T d = pow(T(e.b_err.dot(gains.P * e.b_err)), q);
  const T c = pow(T(e.b_err_next.dot(gains.P * e.b_err_next)), q);
  const Vec3<T> l = e.v_err * dt + gains.beta * (e.b_err_next + e.b_err) / d;  // (37)
  const T a = pow(T(l.squaredNorm()), q);
  const T ka = gains.kappa / a;
  const T bc = gains.beta / c;
  const T bd = gains.beta / d;
  return (T(1) / dt) / ((T(1) + ka) * (T(1) + bc)) *
         ((T(1) - ka) * e.v_err * dt - T(2) * bc * (T(1) + ka) * e.b_err_next +
          bd * (T(1) - ka) * (e.b_err_next + e.b_err));  // (55)
}

// ---------------------------------------------------------------------------
// Continuous FTS position law (91), per unit mass, eqs (94)-(95):
//   z = b̃/(b̃ᵀb̃)^q,  ż = ṽ/(b̃ᵀb̃)^q − 2q (b̃ᵀṽ) b̃/(b̃ᵀb̃)^{1+q},  σ = ṽ + κ_t z
//   φ_c = g e3 − v̇_d + κ_t (ż + b̃) + κ_t P_r σ/(σᵀP_rσ)^q
// The applied force vector is m φ_c. V = ½b̃ᵀb̃ + σᵀσ/(2κ_t) gives
// V̇ = −κ_t (b̃ᵀb̃)^{1/p} − (σᵀP_rσ)^{1/p}.

template <class T>
struct ContinuousPositionOut {
  Vec3<T> phi;     // force m φ_c (N)
  Vec3<T> sigma;   // σ
  T V_ct = T(0);   // ½b̃ᵀb̃ + σᵀσ/(2κ_t)
  T Vdot = T(0);   // analytic −κ_t (b̃ᵀb̃)^{1/p} − (σᵀP_rσ)^{1/p}
  law_status_t<T> status;  // singular where the law is undefined or its output is not finite
};

/// b_err, v_err against the analytic reference at t; ad = v̇_d(t). Per lane for a lane type
/// (src/lanes.hpp): a singular lane goes on with z = ż = 0 and gets φ = 0.
template <class T>
ContinuousPositionOut<T> continuous_position_law(const ContinuousGainsT<T>& gains,
                                                 const PlantT<T>& plant, const Vec3<T>& b_err,
                                                 const Vec3<T>& v_err, const Vec3<T>& ad) {
  ContinuousPositionOut<T> out;
  const T q = gains.q();
  const T x = b_err.squaredNorm();
  Vec3<T> z = Vec3<T>::Zero(), zdot = Vec3<T>::Zero();
  const mask_t<T> x_pos = x > T(0);
  const mask_t<T> singular = !x_pos && !(v_err.squaredNorm() == T(0));
  fail_where(out.status, singular, StatusCode::singular, "continuous position law (91) singular: b_err = 0 with v_err != 0");
  if (all(singular)) {
    out.phi.setZero();
    return out;
  }
  if (any(x_pos)) {
    const T xs = where(x_pos, x, T(1));  // lanes with b̃ = 0 evaluate at 1 and keep z = ż = 0
    const T xq = pow_q(xs, q);
    z = b_err / xq;                                                         // (94)
    zdot = v_err / xq - T(2) * q * b_err.dot(v_err) * b_err / (xq * xs);    // (95)
    if (!all(x_pos)) {
      z = where(x_pos, z, Vec3<T>(Vec3<T>::Zero()));
      zdot = where(x_pos, zdot, Vec3<T>(Vec3<T>::Zero()));
    }
  }
  out.sigma = v_err + gains.kt * z;
  const T y = out.sigma.dot(gains.Pr * out.sigma);
  Vec3<T> damp = Vec3<T>::Zero();
  const mask_t<T> y_pos = y > T(0);
  if (all(y_pos)) damp = gains.Pr * out.sigma / pow_q(y, q);
  else if (any(y_pos)) damp = where(y_pos, Vec3<T>(gains.Pr * out.sigma / pow_q(where(y_pos, y, T(1)), q)), damp);
  const Vec3<T> e3(T(0), T(0), T(1));
  const Vec3<T> phic = plant.g * e3 - ad + gains.kt * (zdot + b_err) + gains.kt * damp;  // (91)
  out.phi = plant.m * phic;
  out.V_ct = x / T(2) + out.sigma.squaredNorm() / (T(2) * gains.kt);
  out.Vdot = -gains.kt * pow_q(x, T(1) - q) - pow_q(y, T(1) - q);
  const mask_t<T> bad = !finite_mask(out.phi);
  fail_where(out.status, bad, StatusCode::singular, "continuous position law (91): the force is not finite");
  if (any(bad || singular)) out.phi = where(bad || singular, Vec3<T>(Vec3<T>::Zero()), out.phi);
  return out;
}

}  // namespace ftstune
