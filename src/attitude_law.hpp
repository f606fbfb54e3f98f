#pragma once
// Attitude laws: the discrete FTS law of section 5 (eqs 57-80) and the continuous
// FTS torque of section 7 (eq 90, in the derived form of docs/readings.md and as printed).

#include "src/gains.hpp"
#include "src/names.hpp"
#include "src/status.hpp"

namespace ftstune {

/// s_K(Q) = Σ_i k_i (Qᵀe_i) × e_i, eq (57); d/dt <K, I − Q> = ωᵀ s_K.
template <class T>
Vec3<T> s_K(const Mat3<T>& Q, const Vec3<T>& K) {
  return Vec3<T>(K(2) * Q(2, 1) - K(1) * Q(1, 2),
                 K(0) * Q(0, 2) - K(2) * Q(2, 0),
                 K(1) * Q(1, 0) - K(0) * Q(0, 1));
}

/// z_K = s_K / (s_Kᵀ s_K)^q, eq (60); z_K = 0 where s_K = 0.
/// Customisation point like pow_q (call it unqualified): an interval scalar overloads it with
/// a finite enclosure across s_K = 0 (certify/interval_core.hpp).
template <class T>
Vec3<T> z_K(const Vec3<T>& s, const T& q) {
  const T n2 = s.squaredNorm();
  const mask_t<T> zero = n2 <= T(0);
  if (all(zero)) return Vec3<T>::Zero();
  if (none(zero)) return s / pow_q(n2, q);
  return where(zero, Vec3<T>(Vec3<T>::Zero()), Vec3<T>(s / pow_q(where(zero, T(1), n2), q)));
}

/// <I − Q, K> from the diagonal, tr K − Σ k_i Q_ii as eq (66) prints it: loses every digit near
/// Q = I (kept as the reference the accurate form is tested against).
template <class T>
T morse_direct(const Mat3<T>& Q, const Vec3<T>& K) {
  return K(0) * (T(1) - Q(0, 0)) + K(1) * (T(1) - Q(1, 1)) + K(2) * (T(1) - Q(2, 2));
}

/// Morse function <I − Q, K> = tr K − Σ k_i Q_ii, eq (66), evaluated without cancellation.
/// For Q = exp(θ n^): <I − Q, K> = (1 − cos θ)(tr K − nᵀKn) = 2 sin²(θ/2) nᵀ(tr K·I − K)n (docs/verification.md, section 2).
/// With v = vee(Q) = sin θ n and c = (tr Q − 1)/2 = cos θ, 1 − cos θ = sin²θ/(1 + cos θ), so
///   <I − Q, K> = vᵀ(tr K·I − K)v / (1 + c) = Σ_i (tr K − k_i) v_i² / (1 + c)   (K diagonal),
/// a sum of non-negative terms computed from the skew part of Q, whose entries are O(θ) and
/// carry O(u) absolute error: the relative error is a few u for every θ < π/2, where
/// 1 − Q_ii loses every digit as θ → 0 (Q_ii = 1 − O(θ²) rounds to 1 below θ ≈ 1e-8). For
/// θ ≥ π/2 (c ≤ 0) the direct form has no cancellation that matters: the sum is ≥ k2 + k3
/// and each 1 − Q_ii is either accurate or negligible against it; 1 + c would cancel there.
/// Both forms agree exactly on SO(3); no transcendental function is evaluated.
template <class T>
T morse(const Mat3<T>& Q, const Vec3<T>& K) {
  const T c = (Q.trace() - T(1)) / T(2);
  const mask_t<T> skew_form = c > T(0);
  if (none(skew_form)) return morse_direct(Q, K);
  const Vec3<T> v = vee(Q);
  const T trK = K(0) + K(1) + K(2);
  const T accurate =
      ((trK - K(0)) * v(0) * v(0) + (trK - K(1)) * v(1) * v(1) + (trK - K(2)) * v(2) * v(2)) / (T(1) + c);
  if (all(skew_form)) return accurate;
  return where(skew_form, accurate, morse_direct(Q, K));  // mixed lanes: each its own form
}

/// Inputs of the discrete attitude law at step k.
template <class T>
struct AttitudeLawInput {
  Mat3<T> Q;           // Q_k = R_d,kᵀ R_k
  Mat3<T> Q_next;      // Q_{k+1} = F_d,kᵀ Q_k F_k, eq (17)
  Mat3<T> F;           // F_k = exp(Δt Ω_k^)
  Vec3<T> Omega;       // Ω_k
  Vec3<T> Omegad;      // Ω_d,k
  Vec3<T> Omegad_next; // Ω_d,k+1
  bool has_z = false;  // z below is z_K(Q_k), eq (60), known to the caller (the last step's z_next)
  Vec3<T> z;
};

template <class T>
struct DiscreteAttitudeOut {
  Vec3<T> u;          // torque impulse u_k, eq (80)
  Vec3<T> tau;        // τ_k = u_k / Δt
  Vec3<T> omega;      // ω_k = Ω_k − Q_kᵀ Ω_d,k, eq (9)
  Vec3<T> psi;        // ψ_k, eq (63)
  Vec3<T> Omega_next; // Ω_{k+1} the law targets, eq (79)
  Vec3<T> z_next;     // z_K(Q_{k+1}), eq (60)
  T Phi = T(0);       // Φ_k, eq (69)
  T V_psi = T(0);     // ½ ψᵀJψ (eq 66, J-weighted as in (67))
  T V_morse = T(0);   // k_p <I − Q, K>
  law_status_t<T> status;  // singular when the torque is not finite
};

/// u_k = J(Φ_k ψ_k − k_l z_K(Q_{k+1}) + Q_{k+1}ᵀ Ω_d,k+1) − F_kᵀ J Ω_k, eqs (61)/(80).
template <class T>
DiscreteAttitudeOut<T> discrete_attitude_law(const DiscreteGainsT<T>& gains, const Mat3<T>& J,
                                             const AttitudeLawInput<T>& in, const T& dt) {
  DiscreteAttitudeOut<T> out;
  const T q = gains.q();
  out.omega = in.Omega - in.Q.transpose() * in.Omegad;             // (9)
  out.psi = out.omega + gains.kl * (in.has_z ? in.z : z_K(s_K(in.Q, gains.K), q));  // (63)
  const T x = out.psi.dot(J * out.psi);
  const T a = pow_q(x, q);
  out.Phi = (a - gains.Gamma) / (a + gains.Gamma);                 // (69)
  out.z_next = z_K(s_K(in.Q_next, gains.K), q);
  const Vec3<T> omega_next = out.Phi * out.psi - gains.kl * out.z_next;  // (62)/(76)
  out.Omega_next = omega_next + in.Q_next.transpose() * in.Omegad_next;  // (79)
  out.u = J * out.Omega_next - in.F.transpose() * (J * in.Omega);       // (80)
  out.tau = out.u / dt;
  out.V_psi = x / T(2);
  out.V_morse = gains.kp * morse(in.Q, gains.K);
  fail_where(out.status, !finite_mask(out.u), StatusCode::singular,
             "discrete attitude law (80): the torque u_k is not finite");
  return out;
}

/// <I − exp(r^), K> without cancellation (docs/verification.md, section 2): (1 − cos θ) nᵀ(tr K·I − K) n =
/// B(θ²) rᵀ(tr K·I − K) r with B = (1 − cos θ)/θ² the Rodrigues coefficient. Each r_i enters
/// once, through r_i², so an interval enclosure of it is tight (certify).
template <class T>
T morse_rotvec(const Vec3<T>& r, const Vec3<T>& K) {
  const T theta2 = r.squaredNorm();
  T A, B;
  rodrigues_coefficients(theta2, A, B);
  const T r0 = r(0), r1 = r(1), r2 = r(2);
  return B * ((K(1) + K(2)) * (r0 * r0) + (K(0) + K(2)) * (r1 * r1) + (K(0) + K(1)) * (r2 * r2));
}

/// The Morse part of (66) over one step at hover, Q_{k+1} = Q_k F_k:
/// <I − Q F, K> − <I − Q, K> = −<Q (F − I), K>, from E = F − I (so3_exp_minus_identity): the
/// O(Δt) increment computed directly, not as a difference of two O(1) values (certify).
template <class T>
T morse_increment(const Mat3<T>& Q, const Mat3<T>& F_minus_I, const Vec3<T>& K) {
  const Mat3<T> QE = Q * F_minus_I;
  return -(K(0) * QE(0, 0) + K(1) * QE(1, 1) + K(2) * QE(2, 2));
}

/// The same when tracking, Q_{k+1} = F_dᵀ Q F (17): with E = F − I, E_d = F_d − I,
/// Q_{k+1} − Q = E_dᵀ Q + Q E + E_dᵀ Q E, and the increment is −<that, K>.
template <class T>
T morse_increment(const Mat3<T>& Q, const Mat3<T>& Fd_minus_I, const Mat3<T>& F_minus_I, const Vec3<T>& K) {
  const Mat3<T> QE = Q * F_minus_I;
  const Mat3<T> D = Fd_minus_I.transpose() * (Q + QE) + QE;
  return -(K(0) * D(0, 0) + K(1) * D(1, 1) + K(2) * D(2, 2));
}

// ---------------------------------------------------------------------------
// Continuous FTS torque, section 7. Ψ = ω + κ_r z_K(Q) (92, κ read as κ_r),
// H(x) = I − 2q x xᵀ/(xᵀx) (93), ṡ_K = w = Σ k_i ((Qᵀe_i) × ω) × e_i,
// ż_K = H(s_K) w / (s_Kᵀ s_K)^q.

/// w(Q, ω) = ṡ_K = Σ_i k_i ((Qᵀe_i) × ω) × e_i.
template <class T>
Vec3<T> s_K_rate(const Mat3<T>& Q, const Vec3<T>& omega, const Vec3<T>& K) {
  Vec3<T> w = Vec3<T>::Zero();
  for (int i = 0; i < 3; ++i) {
    const Vec3<T> r = Q.row(i).transpose();  // Qᵀ e_i
    w += K(i) * r.cross(omega).cross(Vec3<T>::Unit(i));
  }
  return w;
}

enum class ContinuousTorque { derived, literal };
template <>
struct EnumNames<ContinuousTorque> {
  static constexpr std::pair<ContinuousTorque, const char*> list[] = {{ContinuousTorque::derived, "derived"},
                                                                      {ContinuousTorque::literal, "literal"}};
};

template <class T>
struct ContinuousAttitudeOut {
  Vec3<T> tau;        // τ_c (N m)
  Vec3<T> omega;      // ω
  Vec3<T> Psi;        // Ψ, eq (92)
  T V_psi = T(0);     // ½ ΨᵀJΨ
  T V_morse = T(0);   // k_p <I − Q, K>
  T Vdot = T(0);      // analytic −(ΨᵀLΨ)^{1/p} − k_p κ_r (s_Kᵀs_K)^{1/p}
  law_status_t<T> status;  // singular where ż_K is unbounded or the torque is not finite
};

/// derived: τ_c = Ω × JΩ − J(ω × QᵀΩ_d) + J QᵀΩ̇_d − κ_r J ż_K − k_p s_K − LΨ/(ΨᵀLΨ)^q,
///   which gives exactly V̇ = −(ΨᵀLΨ)^{1/p} − k_p κ_r (s_Kᵀ s_K)^{1/p} (docs/readings.md).
/// literal: eq (90) as printed, reading "κ_r J(ω + QᵀΩ_d) × z_K" as κ_r (JΩ) × z_K:
///   τ_c = J(QᵀΩ̇_d − κ_r ż_K) + (QᵀΩ_d)^ J(QᵀΩ_d − κ_r z_K) + κ_r J(z_K × QᵀΩ_d)
///         + κ_r (JΩ) × z_K − k_p s_K − LΨ/(ΨᵀLΨ)^q.
/// Per lane for a lane type: a singular lane goes on with ż_K = 0 and gets τ = 0.
template <class T>
ContinuousAttitudeOut<T> continuous_attitude_law(const ContinuousGainsT<T>& gains, const Mat3<T>& J,
                                                 const Mat3<T>& Q, const Vec3<T>& Omega,
                                                 const Vec3<T>& Omegad, const Vec3<T>& Omegad_dot,
                                                 ContinuousTorque form) {
  ContinuousAttitudeOut<T> out;
  const T q = gains.q();
  const Vec3<T> Od = Q.transpose() * Omegad;  // QᵀΩ_d
  out.omega = Omega - Od;                       // (9)
  const Vec3<T> s = s_K(Q, gains.K);
  const T s2 = s.squaredNorm();
  const Vec3<T> z = z_K(s, q);
  const Vec3<T> w = s_K_rate(Q, out.omega, gains.K);
  Vec3<T> zdot = Vec3<T>::Zero();
  const mask_t<T> s_pos = s2 > T(0);
  const mask_t<T> singular = !s_pos && !(w.squaredNorm() == T(0));
  fail_where(out.status, singular, StatusCode::singular,
             "continuous attitude law (90) singular: s_K = 0 with ds_K/dt != 0");
  if (all(singular)) {
    out.tau.setZero();
    return out;
  }
  if (any(s_pos)) {
    const T s2s = where(s_pos, s2, T(1));  // lanes with s_K = 0 evaluate at 1 and keep ż_K = 0
    const Mat3<T> H = Mat3<T>::Identity() - T(2) * q * s * s.transpose() / s2s;  // (93)
    zdot = H * w / pow_q(s2s, q);
    if (!all(s_pos)) zdot = where(s_pos, zdot, Vec3<T>(Vec3<T>::Zero()));
  }
  out.Psi = out.omega + gains.kr * z;  // (92)
  const T y = out.Psi.dot(gains.L * out.Psi);
  Vec3<T> damp = Vec3<T>::Zero();
  const mask_t<T> y_pos = y > T(0);
  if (all(y_pos)) damp = gains.L * out.Psi / pow_q(y, q);
  else if (any(y_pos)) damp = where(y_pos, Vec3<T>(gains.L * out.Psi / pow_q(where(y_pos, y, T(1)), q)), damp);
  const Vec3<T> Od_dot = Q.transpose() * Omegad_dot;
  if (form == ContinuousTorque::derived) {
    out.tau = Omega.cross(J * Omega) - J * out.omega.cross(Od) + J * Od_dot -
              gains.kr * (J * zdot) - gains.kp * s - damp;
  } else {
    out.tau = J * (Od_dot - gains.kr * zdot) + hat(Od) * (J * (Od - gains.kr * z)) +
              gains.kr * (J * z.cross(Od)) + gains.kr * (J * Omega).cross(z) - gains.kp * s -
              damp;  // (90) as printed
  }
  out.V_psi = out.Psi.dot(J * out.Psi) / T(2);
  out.V_morse = gains.kp * morse(Q, gains.K);
  out.Vdot = -pow_q(y, T(1) - q) - gains.kp * gains.kr * pow_q(s2, T(1) - q);
  const mask_t<T> bad = !finite_mask(out.tau);
  fail_where(out.status, bad, StatusCode::singular, "continuous attitude law (90): the torque is not finite");
  if (any(bad || singular)) out.tau = where(bad || singular, Vec3<T>(Vec3<T>::Zero()), out.tau);
  return out;
}

}  // namespace ftstune
