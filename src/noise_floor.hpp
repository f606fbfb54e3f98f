#pragma once
// Noise floors of the Lyapunov functions: how precisely each V_k can be computed in double,
// step by step, from the rounding of the quantities it is computed from (docs/verification.md).
//
// An increment V_{k+1} − V_k differs from the increment of the exact-arithmetic closed loop
// started from the same stored state x_k (same reference samples, same desired attitude) by
// (i) the rounding of evaluating V at k and at k+1 and (ii) the rounding of the one-step
// update x_k → x_{k+1} (the law's output and the plant's update). Both are first-order
// propagations of half-ulp errors u = ε/2 of the operands, bounded with absolute values:
//   ν_k(W) ≥ |W_computed(x_k) − W_exact(x_k)| + |∂W/∂x|·|rounding carried by x_k|,
// and the increment is significant when V_{k+1} − V_k > ν_k + ν_{k+1}.
// Vector magnitudes are 1-norms (|x|₁ ≥ |x|₂: a bound, loose by at most √3); matrix norms are
// Frobenius norms (≥ the 2-norm). Only double rows carry floors (other scalar types: 0).

#include <algorithm>
#include <cmath>

#include "src/numeric.hpp"
#include "src/so3.hpp"

namespace ftstune {

/// Unit roundoff of double, u = ε/2: a correctly rounded operation has relative error ≤ u.
inline constexpr double kUnitRoundoff = kEps / 2;

/// Per-entry bound on the rounding of Q = R_dᵀR as the law forms it: 3u for the product
/// (unit columns: Σ|R_d,li||R_lj| ≤ 1), 3u for the update R_{k+1} = R_k F_k and 4u for
/// F_k = exp(Δt Ω_k^) (Rodrigues, three terms).
inline constexpr double kAttitudeEntryRounding = 10 * kUnitRoundoff;

inline double abs_sum(const Vec3d& x) { return std::fabs(x(0)) + std::fabs(x(1)) + std::fabs(x(2)); }

/// A bound on the rounding a stored state carries from the update that produced it (the law's
/// output at the previous step and the plant's update), as norms: position (m), velocity
/// (m/s), angular velocity (rad/s). Zero for the initial state (given exactly).
struct StateRounding {
  double b = 0, v = 0, Omega = 0;
  StateRounding& operator+=(const StateRounding& o) {
    b += o.b, v += o.v, Omega += o.Omega;
    return *this;
  }
};

/// The noise floor ν_k of each Lyapunov part at one step (absolute, in the function's unit).
struct LyapunovFloor {
  double pos = 0;    // V_pos = ½ b̃ᵀPb̃ (35)
  double l = 0;      // 𝒱_l = ½ lᵀl (46)
  double psi = 0;    // ½ ψᵀJψ (66), the scheme's own attitude variable
  double morse = 0;  // k_p <I − Q, K> (66)
  double ct = 0;     // V_ct = ½ b̃ᵀb̃ + σᵀσ/(2κ_t), the continuous scheme's translational V (0 in a discrete run: unused)
};

/// Norms the floors use, computed once per model.
struct FloorConstants {
  double P = 0;      // ‖P‖_F, discrete P of (35)
  double J = 0;      // ‖J‖_F
  double J_inv = 0;  // ‖J⁻¹‖_F
};
inline FloorConstants floor_constants(const Mat3d& P, const Mat3d& J) { return {P.norm(), J.norm(), J.inverse().norm()}; }

/// Rounding of the LGVI update (15) into x_{k+1}: b + Δt v (u|b_{k+1}| + 2uΔt|v|),
/// v + Δt g e3 − Δt(F + F_D)/m, and J⁻¹(F_kᵀJΩ_k + Δt(τ + τ_D)) (the products J Ω, Fᵀ(·),
/// J⁻¹(·) round to 3u of their row sums; F_k carries 4u per entry).
inline StateRounding lgvi_update_rounding(double dt, double g, double m, const FloorConstants& c, const Vec3d& v,
                                          const Vec3d& Omega, const Vec3d& force, const Vec3d& torque,
                                          const Vec3d& b_next, const Vec3d& v_next, const Vec3d& Omega_next) {
  const double u = kUnitRoundoff;
  StateRounding r;
  r.b = u * (abs_sum(b_next) + 2 * dt * abs_sum(v));
  r.v = u * (abs_sum(v) + 2 * dt * g + 3 * dt * abs_sum(force) / m + abs_sum(v_next));
  r.Omega = u * (c.J_inv * (18 * c.J * abs_sum(Omega) + 3 * dt * abs_sum(torque)) + 3 * abs_sum(Omega_next));
  return r;
}

/// Rounding of a state that is only represented (the CVODE plant's output): half an ulp each.
inline StateRounding representation_rounding(const Vec3d& b, const Vec3d& v, const Vec3d& Omega) {
  const double u = kUnitRoundoff;
  return {u * abs_sum(b), u * abs_sum(v), u * abs_sum(Omega)};
}

/// 1/(1 − r) − 1 for a relative error r of a denominator, capped at 1 (the quotient is then
/// unknown to 100 %: the operand is at its own rounding level).
inline double inverse_relative_error(double r) { return r < 0.5 ? r / (1 - r) : 1.0; }

/// Floors of V_pos (35) and 𝒱_l (46) of the discrete position law at step k.
///   b̃_k:       e_b  = ρ_b + u|b̃|₁                       (ρ: the state's rounding)
///   Δt ṽ_k:    e_Δv = Δt(ρ_v + 4u(|v|₁ + |ṽ|₁))           (v_d,k = (b_d,k+1 − b_d,k)/Δt, ṽ, Δt·ṽ)
///   b̃_{k+1}:   e_b1 = e_b + e_Δv + u|b̃_{k+1}|₁
///   x = b̃ᵀPb̃:  δx  = 2(‖P‖x)^½ e_b + ‖P‖e_b² + 6u‖P‖|b̃|²
///   d = x^q:   δd/d ≤ q δx/x + 2u,   pull = β s/d, s = b̃_{k+1} + b̃_k:
///              δpull ≤ (β/d)(δs + |s|₁·r_d) + 2u|pull|₁,  r_d = (δd/d)/(1 − δd/d) (capped at 1)
///   l = Δt ṽ + pull:  e_l = e_Δv + δpull + u|l|₁
///   ν_pos = δx/2,  ν_l = |l| e_l + e_l²/2 + 2u 𝒱_l.
struct PositionFloorInput {
  Vec3d b_err, v_err, b_err_next, v, l;
  double x = 0;      // b̃_kᵀPb̃_k
  double d = 0;      // x^q as the law computed it
  double beta = 0, q = 0, dt = 0;
};
inline void discrete_position_floors(const PositionFloorInput& in, const StateRounding& rho, const FloorConstants& c,
                                     LyapunovFloor& out) {
  const double u = kUnitRoundoff;
  const double e_b = rho.b + u * abs_sum(in.b_err);
  const double e_dv = in.dt * (rho.v + 4 * u * (abs_sum(in.v) + abs_sum(in.v_err)));
  const double e_b1 = e_b + e_dv + u * abs_sum(in.b_err_next);
  const double dx = 2 * std::sqrt(c.P * in.x) * e_b + c.P * e_b * e_b + 6 * u * c.P * in.b_err.squaredNorm();
  out.pos = dx / 2;
  const Vec3d s = in.b_err_next + in.b_err;
  double e_pull = 0;
  if (in.d > 0) {
    const double ds = e_b + e_b1 + u * abs_sum(s);
    const double rd = inverse_relative_error(in.q * dx / in.x + 2 * u);
    const double gain = in.beta / in.d;
    e_pull = gain * (ds + abs_sum(s) * rd) + 2 * u * gain * abs_sum(s);
  }
  const double e_l = e_dv + e_pull + u * abs_sum(in.l);
  const double Vl = in.l.squaredNorm() / 2;
  out.l = std::sqrt(2 * Vl) * e_l + e_l * e_l / 2 + 2 * u * Vl;
}

/// The discrete position law's share in the rounding of v_{k+1}: the target
/// Δt ṽ_{k+1} = [L c l − 2β b̃_{k+1}]/(c + β) (≤ 10u of (|l|₁ + 2|b̃_{k+1}|₁)/Δt), the force
/// φ = m(v + Δt g e3 − v_d,k+1 − ṽ_{k+1})/Δt (3u of the bracket) and f R e3 (3u Δt|φ|₁/m).
inline double discrete_position_law_rounding(double dt, double g, double m, const Vec3d& v, const Vec3d& vd_next,
                                             const Vec3d& v_err_next, const Vec3d& l, const Vec3d& b_err_next,
                                             const Vec3d& phi) {
  const double u = kUnitRoundoff;
  return u * (3 * (abs_sum(v) + dt * g + abs_sum(vd_next) + abs_sum(v_err_next)) +
              10 * (abs_sum(l) + 2 * abs_sum(b_err_next)) / dt + 3 * dt * abs_sum(phi) / m);
}

/// Floor of V_ct = ½ b̃ᵀb̃ + σᵀσ/(2κ_t), σ = ṽ + κ_t b̃/x^q, x = b̃ᵀb̃ (analytic reference):
///   e_b = ρ_b + u|b̃|₁, e_v = ρ_v + u|ṽ|₁, δx = 2|b̃|e_b + e_b² + 4u x,
///   δz ≤ (e_b + |b̃|₁ r)/x^q + 2u|z|₁ (r = inverse_relative_error(q δx/x + 2u)),
///   δσ = e_v + κ_t δz + u|σ|₁,  ν_ct = δx/2 + |σ|δσ/κ_t + δσ²/(2κ_t) + 2u V_ct.
inline double continuous_translational_floor(const Vec3d& b_err, const Vec3d& v_err, const Vec3d& sigma, double xq,
                                             double q, double kt, double V_ct, const StateRounding& rho) {
  const double u = kUnitRoundoff;
  const double x = b_err.squaredNorm();
  const double e_b = rho.b + u * abs_sum(b_err);
  const double e_v = rho.v + u * abs_sum(v_err);
  const double dx = 2 * std::sqrt(x) * e_b + e_b * e_b + 4 * u * x;
  double dz = 0;
  if (xq > 0) dz = (e_b + abs_sum(b_err) * inverse_relative_error(q * dx / x + 2 * u)) / xq + 2 * u * abs_sum(b_err) / xq;
  const double ds = e_v + kt * dz + u * abs_sum(sigma);
  return dx / 2 + sigma.norm() * ds / kt + ds * ds / (2 * kt) + 2 * u * V_ct;
}

/// Floor of ½ψᵀJψ with ψ = ω + k z_K(Q), ω = Ω − QᵀΩ_d (k = k_l, or κ_r for Ψ of (92)):
///   e_Q per entry of Q; s_K's entries k_a Q_ab − k_b Q_ba: e_s = 2√3 k_max (e_Q + 2u);
///   z_K = s/|s|^{2q}: dz/ds = (I − 2q ŝŝᵀ)/|s|^{2q} has norm 1/|s|^{2q}, so with |s|^{2q} = |s|/|z|
///   δz ≤ e_s|z|/(|s| − e_s) + 4u|z|₁ for |s| > 2e_s, else 2(3e_s)^{1−2q} (z is then noise);
///   δω = ρ_Ω + 3(e_Q + 2u)|Ω_d|₁ + u|ω|₁,  δψ = δω + k δz + u|ψ|₁,
///   ν_psi = (2‖J‖V_psi)^½ δψ + ‖J‖δψ²/2 + 4u V_psi.
inline double psi_floor(const Vec3d& psi, const Vec3d& omega, const Vec3d& s, double k, double q, double k_max,
                        const Vec3d& Omegad, double V_psi, const StateRounding& rho, const FloorConstants& c) {
  const double u = kUnitRoundoff, eQ = kAttitudeEntryRounding;
  const double e_s = 2 * std::sqrt(3.0) * k_max * (eQ + 2 * u);
  const double sn = s.norm();
  const Vec3d z = k > 0 ? Vec3d((psi - omega) / k) : Vec3d::Zero();
  const double zn = z.norm();
  const double dz = sn > 2 * e_s ? e_s * zn / (sn - e_s) + 4 * u * abs_sum(z) : 2 * std::pow(3 * e_s, 1 - 2 * q);
  const double d_omega = rho.Omega + 3 * (eQ + 2 * u) * abs_sum(Omegad) + u * abs_sum(omega);
  const double d_psi = d_omega + k * dz + u * abs_sum(psi);
  return std::sqrt(2 * c.J * V_psi) * d_psi + c.J * d_psi * d_psi / 2 + 4 * u * V_psi;
}

/// Floor of k_p <I − Q, K> as morse() evaluates it (diagonal K):
///   c = (tr Q − 1)/2 > 0: U = w/(1 + c), w = Σ(tr K − k_i)v_i², v = vee(Q): δv_i ≤ e_Q,
///     δw ≤ 2 e_Q Σ(tr K − k_i)|v_i| + 3u w, δc ≤ 2e_Q, δU ≤ (δw + U δc)/(1 + c) + 2u U;
///   otherwise U = Σ k_i(1 − Q_ii): δU ≤ (e_Q + u) tr K + 2u U.
inline double morse_floor(const Mat3d& Q, const Vec3d& K, double kp, double U) {
  const double u = kUnitRoundoff, eQ = kAttitudeEntryRounding;
  const double c = (Q.trace() - 1) / 2;
  const double trK = K.sum();
  double dU;
  if (c > 0) {
    const Vec3d v = vee(Q);
    const Vec3d w_i(trK - K(0), trK - K(1), trK - K(2));
    const double w = w_i(0) * v(0) * v(0) + w_i(1) * v(1) * v(1) + w_i(2) * v(2) * v(2);
    const double dw = 2 * eQ * (w_i(0) * std::fabs(v(0)) + w_i(1) * std::fabs(v(1)) + w_i(2) * std::fabs(v(2))) + 3 * u * w;
    dU = (dw + U * 2 * eQ) / (1 + c) + 2 * u * U;
  } else {
    dU = (eQ + u) * trK + 2 * u * U;
  }
  return kp * dU + u * kp * U;
}

/// The discrete attitude law's share in the rounding of Ω_{k+1}: the target
/// Ω_{k+1} = Φψ − k_l z_K(Q_{k+1}) + Q_{k+1}ᵀΩ_d,k+1 (4u of its terms), u_k = JΩ_{k+1} − F_kᵀJΩ_k
/// (6u of both products, through J⁻¹) and Δt(u_k/Δt) (2u|u_k|).
inline double discrete_attitude_law_rounding(const Vec3d& Phi_psi, const Vec3d& kl_z_next, const Vec3d& Omegad_next,
                                             const Vec3d& Omega_next, const Vec3d& Omega, const Vec3d& u_k,
                                             const FloorConstants& c) {
  const double u = kUnitRoundoff;
  return u * (4 * (abs_sum(Phi_psi) + abs_sum(kl_z_next) + 2 * abs_sum(Omegad_next)) +
              c.J_inv * (6 * c.J * (abs_sum(Omega_next) + abs_sum(Omega)) + 2 * abs_sum(u_k)));
}

}  // namespace ftstune
