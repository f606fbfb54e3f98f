// The attitude loop over one step: see attitude_step.hpp.
#include "certify/attitude_step.hpp"
#include "src/errors.hpp"

#include <cmath>

namespace ftstune {
namespace certify {

template <bool Tracking>
AttitudeStep<Tracking>::AttitudeStep(const AttitudeStepConfig& cfg) : cfg_(cfg), J_(cfg.J) {
  if (!(cfg.dt > 0) || !std::isfinite(cfg.dt)) throw ProblemError("certify: dt must be > 0");
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      if (J_(i, j) != J_(j, i)) throw ProblemError("certify: plant.J must be symmetric");
      if (i != j && J_(i, j) != 0) diagonal_ = false;
    }
  const double q = cfg.gains.q();
  if (!(q > 0 && q < 0.5)) throw ProblemError("certify: discrete.p must be in (1, 2)");
  if (!(cfg.gains.Gamma > 0)) throw ProblemError("certify: discrete.Gamma must be > 0");
}

template <bool Tracking>
PieceLayout AttitudeStep<Tracking>::layout() const {
  PieceLayout L;
  int p = 0;
  if (cfg_.psi_form != PsiForm::literal) L.g_term[p++] = 0;
  if (cfg_.psi_form != PsiForm::reduced) L.g_term[p++] = 0;
  if (cfg_.morse_form != MorseForm::increment) L.g_term[p++] = 1;
  if (cfg_.morse_form != MorseForm::entries) L.g_term[p++] = 1;
  if (cfg_.condition == Condition::rate) L.g_term[p++] = 2;
  L.g_pieces = p;
  L.v_pieces = 2;
  L.v_term[0] = 0;
  L.v_term[1] = 1;
  return L;
}

template <bool Tracking>
typename AttitudeStep<Tracking>::StepDouble AttitudeStep<Tracking>::step_double(const double* x) const {
  using ftstune::pow_q;  // the core's double versions (certify's overloads are for intervals)
  using ftstune::z_K;
  const DiscreteGains& G = cfg_.gains;
  const double dt = cfg_.dt;
  const Mat3d J = cfg_.J;
  const Mat3d Jinv = J.inverse();  // as a rollout precomputes it
  const Vec3d r(x[0], x[1], x[2]), w(x[3], x[4], x[5]);
  Vec3d Od = Vec3d::Zero(), Od_next = Vec3d::Zero();
  if (Tracking) {
    Od = Vec3d(x[6], x[7], x[8]);
    Od_next = Vec3d(x[9], x[10], x[11]);
  }
  const Mat3d Q = so3_exp(r);
  const Vec3d Omega = Tracking ? Vec3d(w + Q.transpose() * Od) : w;
  const Mat3d F = so3_exp(Vec3d(dt * Omega));
  const Mat3d Fd = Tracking ? so3_exp(Vec3d(dt * Od)) : Mat3d::Identity();
  const Mat3d Qn = Fd.transpose() * Q * F;
  const Vec3d zero = Vec3d::Zero();
  const AttitudeLawInput<double> in{Q, Qn, F, Omega, Od, Od_next};
  const DiscreteAttitudeOut<double> out = discrete_attitude_law(G, J, in, dt);
  const Plant plant{1.0, 0.0, J};
  const RigidBodyState<double> xs{zero, zero, Q, Omega};
  const RigidBodyState<double> nx = lgvi_step(plant, Jinv, dt, xs, F, zero, out.tau, zero, zero);
  const double q = G.q();
  const Vec3d omega_next = nx.Omega - Qn.transpose() * Od_next;
  const Vec3d psi_next = omega_next + G.kl * z_K(s_K(Qn, G.K), q);
  StepDouble s;
  s.V = out.V_psi + out.V_morse;  // the law's own V_att(k) (66)
  s.V_next = 0.5 * psi_next.dot(J * psi_next) + G.kp * morse(Qn, G.K);
  s.dV = s.V_next - s.V;
  const double xpsi = out.psi.dot(J * out.psi);
  const Mat3d E = so3_exp_minus_identity(Vec3d(dt * Omega));
  const double dmorse = Tracking ? morse_increment(Q, Mat3d(so3_exp_minus_identity(Vec3d(dt * Od))), E, G.K)
                                 : morse_increment(Q, E, G.K);
  s.dV_reduced = psi_decrease(xpsi, q, G.Gamma) + G.kp * dmorse;
  s.psi_residual = (psi_next - out.Phi * out.psi).norm();
  if (cfg_.condition == Condition::rate) {
    const double add = cfg_.rate_gamma * pow_q(s.V, cfg_.rate_alpha);
    s.dV += add;
    s.dV_reduced += add;
  }
  return s;
}

template <bool Tracking>
void AttitudeStep<Tracking>::replay(const double* x, double& g, double& V) const {
  const StepDouble s = step_double(x);
  g = s.dV;
  V = s.V;
}

template class AttitudeStep<false>;
template class AttitudeStep<true>;

}  // namespace certify
}  // namespace ftstune
