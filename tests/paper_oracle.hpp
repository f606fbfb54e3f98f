#pragma once
// One step of each law and of the plant, written a second time from the paper's equations
// (docs/readings.md states the readings) in long double with plain arrays: no src/ header, no
// Eigen, none of src's rearrangements (the position law is the printed (55), not its safe form;
// F = exp(Δt Ω^) is Rodrigues' formula; J⁻¹ is Cramer's rule). Tests compare src with it
// (tests/test_paper_oracle.cpp); tests/baseline/README.md says what that proves.
#include <cmath>

namespace oracle {

using Real = long double;

struct V3 {
  Real x[3] = {0, 0, 0};
  Real& operator[](int i) { return x[i]; }
  Real operator[](int i) const { return x[i]; }
};
struct M3 {
  V3 r[3];  // rows
  Real operator()(int i, int j) const { return r[i][j]; }
  Real& operator()(int i, int j) { return r[i][j]; }
};

inline V3 operator+(V3 a, const V3& b) { for (int i = 0; i < 3; ++i) a[i] += b[i]; return a; }
inline V3 operator-(V3 a, const V3& b) { for (int i = 0; i < 3; ++i) a[i] -= b[i]; return a; }
inline V3 operator*(Real s, V3 a) { for (int i = 0; i < 3; ++i) a[i] *= s; return a; }
inline V3 operator/(V3 a, Real s) { for (int i = 0; i < 3; ++i) a[i] /= s; return a; }
inline Real dot(const V3& a, const V3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline Real norm(const V3& a) { return std::sqrt(dot(a, a)); }
inline V3 cross(const V3& a, const V3& b) {
  return {{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]}};
}
inline V3 unit(int i) { V3 e; e[i] = 1; return e; }
inline M3 identity() { M3 I; for (int i = 0; i < 3; ++i) I(i, i) = 1; return I; }
inline M3 transpose(const M3& A) { M3 T; for (int i = 0; i < 3; ++i) for (int j = 0; j < 3; ++j) T(i, j) = A(j, i); return T; }
inline V3 operator*(const M3& A, const V3& v) { V3 w; for (int i = 0; i < 3; ++i) w[i] = dot(A.r[i], v); return w; }
inline M3 operator*(const M3& A, const M3& B) {
  M3 C;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) C(i, j) += A(i, k) * B(k, j);
  return C;
}
inline M3 operator+(M3 A, const M3& B) { for (int i = 0; i < 3; ++i) A.r[i] = A.r[i] + B.r[i]; return A; }
inline M3 operator*(Real s, M3 A) { for (int i = 0; i < 3; ++i) A.r[i] = s * A.r[i]; return A; }
inline M3 hat(const V3& w) {
  M3 W;
  W(0, 1) = -w[2]; W(0, 2) = w[1];
  W(1, 0) = w[2];  W(1, 2) = -w[0];
  W(2, 0) = -w[1]; W(2, 1) = w[0];
  return W;
}
/// J⁻¹ v by Cramer's rule.
inline V3 solve(const M3& J, const V3& v) {
  auto det = [](const V3& c0, const V3& c1, const V3& c2) { return dot(c0, cross(c1, c2)); };
  const V3 c0{{J(0, 0), J(1, 0), J(2, 0)}}, c1{{J(0, 1), J(1, 1), J(2, 1)}}, c2{{J(0, 2), J(1, 2), J(2, 2)}};
  const Real D = det(c0, c1, c2);
  return {{det(v, c1, c2) / D, det(c0, v, c2) / D, det(c0, c1, v) / D}};
}
/// exp(w^) = I + (sin θ/θ) w^ + ((1 − cos θ)/θ²) w^², θ = |w| (Rodrigues).
inline M3 expm(const V3& w) {
  const Real th = norm(w);
  const Real A = th < 1e-6L ? 1 - th * th / 6 : std::sin(th) / th;
  const Real B = th < 1e-6L ? 0.5L - th * th / 24 : (1 - std::cos(th)) / (th * th);
  const M3 W = hat(w);
  return identity() + A * W + B * (W * W);
}

/// The desired attitude from the force (sections 2.2 and 8): b3d = φ/|φ|,
/// b2d = (b3d × b1c)/|b3d × b1c|, R_d = [b2d × b3d, b2d, b3d] (columns).
inline M3 desired_attitude(const V3& phi, const V3& heading) {
  const V3 b3 = phi / norm(phi);
  const V3 c = cross(b3, heading);
  const V3 b2 = c / norm(c);
  const V3 b1 = cross(b2, b3);
  M3 Rd;
  for (int i = 0; i < 3; ++i) Rd(i, 0) = b1[i], Rd(i, 1) = b2[i], Rd(i, 2) = b3[i];
  return Rd;
}

struct DiscreteGains {
  Real p, beta, kappa, kl, Gamma;
  M3 P;
  V3 K;
  Real q() const { return 1 - 1 / p; }
};
struct ContinuousGains {
  Real p, kt, kp, kr;
  M3 Pr, L;
  V3 K;
  Real q() const { return 1 - 1 / p; }
};
struct Vehicle {
  Real m, g;
  M3 J;
};

/// The errors the discrete position law sees at step k: b̃_k against b_d,k and ṽ_k against the
/// finite-difference desired velocity v_d,k = (b_d,k+1 − b_d,k)/Δt (docs/readings.md).
struct PositionErrors {
  V3 b_err, v_err, b_err_next, vd_next;
};
inline PositionErrors position_errors(const V3& b, const V3& v, const V3& bd0, const V3& bd1, const V3& bd2, Real dt) {
  PositionErrors e;
  e.b_err = b - bd0;
  e.v_err = v - (bd1 - bd0) / dt;
  e.b_err_next = e.b_err + dt * e.v_err;  // b̃_{k+1} = b̃_k + Δt ṽ_k
  e.vd_next = (bd2 - bd1) / dt;
  return e;
}

/// l_k = Δt ṽ_k + β (b̃_{k+1} + b̃_k) / (b̃_kᵀ P b̃_k)^q, eq (37).
inline V3 l_k(const DiscreteGains& g, const PositionErrors& e, Real dt) {
  const Real d = std::pow(dot(e.b_err, g.P * e.b_err), g.q());
  return dt * e.v_err + (g.beta / d) * (e.b_err_next + e.b_err);
}

/// The force φ_k = φ̄_k / Δt of eq (47) with ṽ_{k+1} as eq (55) prints it (a, c, d > 0).
inline V3 position_force(const DiscreteGains& g, const Vehicle& veh, const PositionErrors& e, const V3& v, Real dt) {
  const Real q = g.q();
  const V3 l = l_k(g, e, dt);
  const Real a = std::pow(dot(l, l), q);
  const Real c = std::pow(dot(e.b_err_next, g.P * e.b_err_next), q);
  const Real d = std::pow(dot(e.b_err, g.P * e.b_err), q);
  const Real ka = g.kappa / a, bc = g.beta / c, bd = g.beta / d;
  const V3 braces = ((1 - ka) * dt) * e.v_err - (2 * bc * (1 + ka)) * e.b_err_next +
                    (bd * (1 - ka)) * (e.b_err_next + e.b_err);
  const V3 v_err_next = (1 / (dt * (1 + ka) * (1 + bc))) * braces;  // (55)
  const V3 impulse = veh.m * (v + (dt * veh.g) * unit(2) - e.vd_next) - veh.m * v_err_next;  // (47)
  return impulse / dt;
}

/// s_K(Q) = Σ_i k_i (Qᵀe_i) × e_i, eq (57).
inline V3 s_K(const M3& Q, const V3& K) {
  V3 s;
  for (int i = 0; i < 3; ++i) s = s + K[i] * cross(transpose(Q) * unit(i), unit(i));
  return s;
}
/// z_K = s_K / (s_Kᵀ s_K)^q, zero where s_K = 0, eq (60).
inline V3 z_K(const M3& Q, const V3& K, Real q) {
  const V3 s = s_K(Q, K);
  const Real s2 = dot(s, s);
  return s2 > 0 ? s / std::pow(s2, q) : V3{};
}
/// <I − Q, K> = Σ_i k_i (1 − Q_ii), eq (66) as printed.
inline Real morse(const M3& Q, const V3& K) {
  return K[0] * (1 - Q(0, 0)) + K[1] * (1 - Q(1, 1)) + K[2] * (1 - Q(2, 2));
}

struct AttitudeStep {
  V3 omega, psi, tau;
  Real Phi;
};
/// ω_k (9), ψ_k (63), Φ_k (69) and τ_k = u_k/Δt of eq (80) with Ω_{k+1} from (62) and (79),
/// Q_{k+1} = F_d,kᵀ Q_k F_k with F_d,k = R_d,kᵀ R_d,k+1 and F_k = exp(Δt Ω_k^).
inline AttitudeStep attitude_step(const DiscreteGains& g, const M3& J, Real dt, const M3& R, const V3& Omega,
                                  const M3& Rd0, const V3& Omegad0, const M3& Rd1, const V3& Omegad1) {
  const Real q = g.q();
  const M3 Q = transpose(Rd0) * R;
  const M3 F = expm(dt * Omega);
  const M3 Fd = transpose(Rd0) * Rd1;
  const M3 Q1 = transpose(Fd) * Q * F;
  AttitudeStep out;
  out.omega = Omega - transpose(Q) * Omegad0;
  out.psi = out.omega + g.kl * z_K(Q, g.K, q);
  const Real a = std::pow(dot(out.psi, J * out.psi), q);
  out.Phi = (a - g.Gamma) / (a + g.Gamma);
  const V3 omega1 = out.Phi * out.psi - g.kl * z_K(Q1, g.K, q);
  const V3 Omega1 = omega1 + transpose(Q1) * Omegad1;
  out.tau = (J * Omega1 - transpose(F) * (J * Omega)) / dt;
  return out;
}

/// The continuous position law (91) with (94)-(95): the applied force m φ_c (N).
/// b̃, ṽ against the analytic reference; ad = v̇_d.
inline V3 continuous_force(const ContinuousGains& g, const Vehicle& veh, const V3& b_err, const V3& v_err, const V3& ad) {
  const Real q = g.q();
  const Real x = dot(b_err, b_err);
  const V3 z = b_err / std::pow(x, q);                                                      // (94)
  const V3 zdot = v_err / std::pow(x, q) - (2 * q * dot(b_err, v_err) / std::pow(x, 1 + q)) * b_err;  // (95)
  const V3 sigma = v_err + g.kt * z;
  const Real y = dot(sigma, g.Pr * sigma);
  const V3 phic = veh.g * unit(2) - ad + g.kt * (zdot + b_err) + (g.kt / std::pow(y, q)) * (g.Pr * sigma);  // (91)
  return veh.m * phic;
}

/// The continuous attitude torque in the form that gives V̇ = −(ΨᵀLΨ)^{1/p} − k_p κ_r (s_Kᵀs_K)^{1/p}
/// (docs/readings.md): τ_c = Ω × JΩ − J(ω × QᵀΩ_d) + J QᵀΩ̇_d − κ_r J ż_K − k_p s_K − LΨ/(ΨᵀLΨ)^q,
/// Ψ = ω + κ_r z_K (92), ż_K = H(s_K) w/(s_Kᵀs_K)^q, H(x) = I − 2q x xᵀ/(xᵀx) (93),
/// w = Σ_i k_i ((Qᵀe_i) × ω) × e_i.
inline V3 continuous_torque(const ContinuousGains& g, const M3& J, const M3& Q, const V3& Omega, const V3& Omegad,
                            const V3& Omegad_dot) {
  const Real q = g.q();
  const V3 Od = transpose(Q) * Omegad;
  const V3 omega = Omega - Od;
  const V3 s = s_K(Q, g.K);
  const Real s2 = dot(s, s);
  V3 w;
  for (int i = 0; i < 3; ++i) w = w + g.K[i] * cross(cross(transpose(Q) * unit(i), omega), unit(i));
  const V3 Hw = w - (2 * q * dot(s, w) / s2) * s;
  const V3 zdot = Hw / std::pow(s2, q);
  const V3 Psi = omega + g.kr * (s / std::pow(s2, q));
  const Real y = dot(Psi, g.L * Psi);
  return cross(Omega, J * Omega) - J * cross(omega, Od) + J * (transpose(Q) * Omegad_dot) - g.kr * (J * zdot) -
         g.kp * s - (1 / std::pow(y, q)) * (g.L * Psi);
}

struct State {
  V3 b, v;
  M3 R;
  V3 Omega;
};
/// One step of the LGVI plant (15) under the inertial force `force` (N) and the body torque
/// `tau` (N m): b + Δt v, v + Δt g e3 − Δt force/m, R F, J⁻¹(FᵀJΩ + Δt τ), F = exp(Δt Ω^).
inline State lgvi_step(const Vehicle& veh, Real dt, const State& x, const V3& force, const V3& tau) {
  const M3 F = expm(dt * x.Omega);
  State n;
  n.b = x.b + dt * x.v;
  n.v = x.v + (dt * veh.g) * unit(2) - (dt / veh.m) * force;
  n.R = x.R * F;
  n.Omega = solve(veh.J, transpose(F) * (veh.J * x.Omega) + dt * tau);
  return n;
}

}  // namespace oracle
