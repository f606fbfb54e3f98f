#pragma once
// The attitude loop over one step as a certify problem.
//
// Coordinates x = (r_x, r_y, r_z, ω_x, ω_y, ω_z) at hover, and when tracking also
// (Ω_d,k, Ω_d,k+1): Q_k = exp(r^) (R_d,k = I without loss of generality: the error dynamics
// see R_d only through Q and the body-frame Ω_d), ω_k = Ω_k − Q_kᵀΩ_d,k (9). One step of the
// discrete attitude law (60)-(80) (discrete_attitude_law) on the LGVI rotational dynamics (15)
// (lgvi_step) with the problem's J, gains and Δt:
//   Ω_k = ω_k + Q_kᵀΩ_d,k,  F_k = exp(Δt Ω_k^),  F_d,k = exp(Δt Ω_d,k^) (hover: I),
//   Q_{k+1} = F_d,kᵀ Q_k F_k (17),  J Ω_{k+1} = F_kᵀ J Ω_k + u_k,
// and V_att = ½ ψᵀJψ + k_p <I − Q, K> (66, J-weighted), ψ = ω + k_l z_K(Q) (63).
// Condition decrease: g = ΔV_att < 0; rate: g = ΔV_att + γ V_att(k)^α < 0.
//
// ΔV_att is enclosed as the sum of two terms, each by one or two algebraically equal forms
// (intersected when both are asked for; see docs/certify.md for why each is exact):
//   ψ term     reduced: h(ψ_kᵀJψ_k), h(x) = ½(Φ(x)² − 1) x, by ψ_{k+1} = Φ_k ψ_k (68), which
//              holds exactly because the plant (15) applies the law's u_k (80) exactly (the
//              desired rates Ω_d,k+1 of the law and of ω_{k+1} cancel);
//              literal: ½ψ_{k+1}ᵀJψ_{k+1} − ½ψ_kᵀJψ_k through discrete_attitude_law and
//              lgvi_step, ψ_{k+1} = Ω_{k+1} − Q_{k+1}ᵀΩ_d,k+1 + k_l z_K(Q_{k+1}).
//   Morse term increment: −k_p <Q_{k+1} − Q_k, K> with Q_{k+1} − Q_k from F − I and F_d − I
//              (morse_increment, so3_exp_minus_identity: no O(1) cancellation);
//              entries: k_p (morse(Q_{k+1}) − morse(Q_k)), the core's morse().
// V_att(k) (the excluded set) = ½ψ_kᵀJψ_k + k_p B(θ²) rᵀ(tr K·I − K) r (morse_rotvec).
// replay() is the plain-double path a rollout runs: the core's law, plant and morse().

#include <stdexcept>

#include "certify/centred_form.hpp"
#include "certify/certify_spec.hpp"
#include "src/attitude_law.hpp"
#include "src/gains.hpp"
#include "src/plant.hpp"

namespace ftstune {
namespace certify {

struct AttitudeStepConfig {
  DiscreteGains gains;  // p, K, k_l, k_p, Γ are used
  Mat3d J = Plant().J;  // symmetric positive definite
  double dt = 0.01;
  PsiForm psi_form = PsiForm::reduced;
  MorseForm morse_form = MorseForm::increment;
  Condition condition = Condition::decrease;
  double rate_gamma = 0, rate_alpha = 0.5;
};

/// Tracking = false: hover (6 coordinates, Ω_d,k = Ω_d,k+1 = 0, F_d = I exactly);
/// true: 12 coordinates, the last six Ω_d,k and Ω_d,k+1.
template <bool Tracking>
class AttitudeStep {
 public:
  static constexpr int kDim = Tracking ? 12 : 6;
  /// Throws ProblemError when dt <= 0, J is not symmetric, p is outside (1, 2) or Γ <= 0.
  explicit AttitudeStep(const AttitudeStepConfig& cfg);

  const AttitudeStepConfig& config() const { return cfg_; }
  PieceLayout layout() const;

  template <class T>
  void operator()(const T* x, T* g, T* V) const;

  /// Plain-double g and V_att(k) through the core's law, plant and morse (what a rollout does).
  void replay(const double* x, double& g, double& V) const;

  struct StepDouble {
    double dV = 0;          // literal: V(k+1) − V(k) through the core (+ γV^α for rate)
    double dV_reduced = 0;  // h(ψᵀJψ) + k_p morse_increment (+ γV^α for rate)
    double V = 0, V_next = 0;
    double psi_residual = 0;  // |ψ_{k+1} − Φ_k ψ_k| (eq 68)
  };
  StepDouble step_double(const double* x) const;

 private:
  template <class T>
  T quad(const Vec3<T>& v) const {  // vᵀJv; each v_i enters the diagonal part as v_i²
    T s = T(J_(0, 0)) * (v(0) * v(0)) + T(J_(1, 1)) * (v(1) * v(1)) + T(J_(2, 2)) * (v(2) * v(2));
    if (!diagonal_)
      s = s + T(2 * J_(0, 1)) * (v(0) * v(1)) + T(2 * J_(0, 2)) * (v(0) * v(2)) + T(2 * J_(1, 2)) * (v(1) * v(2));
    return s;
  }
  AttitudeStepConfig cfg_;
  Mat3d J_;
  bool diagonal_ = true;
};

extern template class AttitudeStep<false>;
extern template class AttitudeStep<true>;

template <bool Tracking>
template <class T>
void AttitudeStep<Tracking>::operator()(const T* x, T* g, T* V) const {
  using ftstune::pow_q;  // the core's (double); interval scalars bring theirs by ADL
  using ftstune::z_K;
  const DiscreteGainsT<T> G = cfg_.gains.template cast<T>();
  const T dt(cfg_.dt);
  const T q = G.q();
  const Vec3<T> r(x[0], x[1], x[2]);
  const Vec3<T> w(x[3], x[4], x[5]);  // ω_k
  const Mat3<T> Q = so3_exp(r);
  const Vec3<T> psi = w + G.kl * z_K(s_K(Q, G.K), q);  // (63)
  const T xpsi = quad(psi);                            // ψ_kᵀ J ψ_k
  Vec3<T> Omega = w, Od = Vec3<T>::Zero(), Od_next = Vec3<T>::Zero();
  if constexpr (Tracking) {
    Od = Vec3<T>(x[6], x[7], x[8]);
    Od_next = Vec3<T>(x[9], x[10], x[11]);
    Omega = w + Q.transpose() * Od;  // (9)
  }
  const Vec3<T> dtW(dt * Omega);
  int p = 0;
  if (cfg_.psi_form != PsiForm::literal) g[p++] = psi_decrease(xpsi, q, G.Gamma);
  if (cfg_.psi_form != PsiForm::reduced || cfg_.morse_form != MorseForm::increment) {
    const Mat3<T> F = so3_exp(dtW);
    Mat3<T> Qn = Q * F;  // (17)
    if constexpr (Tracking) Qn = so3_exp(Vec3<T>(dt * Od)).transpose() * Qn;
    if (cfg_.psi_form != PsiForm::reduced) {
      const PlantT<T> plant{T(1), T(0), J_.template cast<T>()};
      const Mat3<T> Jinv = plant.J.inverse();  // encloses the exact J⁻¹ (a rollout rounds it)
      const Vec3<T> zero = Vec3<T>::Zero();
      const AttitudeLawInput<T> in{Q, Qn, F, Omega, Od, Od_next, false, zero};  // z_K(Q_k) computed by the law
      const DiscreteAttitudeOut<T> out = discrete_attitude_law(G, plant.J, in, dt);
      const RigidBodyState<T> xs{zero, zero, Q, Omega};
      const RigidBodyState<T> nx = lgvi_step(plant, Jinv, dt, xs, F, zero, out.tau, zero, zero);
      const Vec3<T> psi_next = nx.Omega - Qn.transpose() * Od_next + G.kl * z_K(s_K(Qn, G.K), q);
      g[p++] = (quad(psi_next) - xpsi) / T(2);
    }
    if (cfg_.morse_form != MorseForm::increment) g[p++] = G.kp * (morse(Qn, G.K) - morse(Q, G.K));
  }
  if (cfg_.morse_form != MorseForm::entries) {
    if constexpr (Tracking)
      g[p++] = G.kp * morse_increment(Q, so3_exp_minus_identity(Vec3<T>(dt * Od)), so3_exp_minus_identity(dtW), G.K);
    else
      g[p++] = G.kp * morse_increment(Q, so3_exp_minus_identity(dtW), G.K);
  }
  V[0] = xpsi / T(2);
  V[1] = G.kp * morse_rotvec(r, G.K);
  if (cfg_.condition == Condition::rate) g[p++] = T(cfg_.rate_gamma) * pow_q(T(V[0] + V[1]), T(cfg_.rate_alpha));
}

}  // namespace certify
}  // namespace ftstune
