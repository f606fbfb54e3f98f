// The fully actuated translational loop over one step: see position_step.hpp.
#include "certify/position_step.hpp"
#include "src/errors.hpp"

#include <cmath>
#include <limits>

namespace ftstune {
namespace certify {

PositionStep::PositionStep(const PositionStepConfig& cfg) : cfg_(cfg), P_(cfg.gains.P) {
  if (!(cfg.dt > 0) || !std::isfinite(cfg.dt)) throw ProblemError("certify: dt must be > 0");
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      if (P_(i, j) != P_(j, i)) throw ProblemError("certify: discrete.P must be symmetric");
      if (i != j && P_(i, j) != 0) diagonal_ = false;
    }
  const double q = cfg.gains.q();
  if (!(q > 0 && q < 0.5)) throw ProblemError("certify: discrete.p must be in (1, 2)");
  if (!(cfg.gains.beta > 0 && cfg.gains.kappa > 0)) throw ProblemError("certify: beta and kappa must be > 0");
}

PieceLayout PositionStep::layout() const {
  PieceLayout L;
  int p = 0;
  if (cfg_.form != StepForm::literal) L.g_term[p++] = 0;
  if (cfg_.form != StepForm::reduced) L.g_term[p++] = 0;
  if (cfg_.condition == Condition::rate) L.g_term[p++] = 1;
  L.g_pieces = p;
  L.v_pieces = 1;
  L.v_term[0] = 0;
  return L;
}

PositionStep::StepDouble PositionStep::step_double(const double* x) const {
  using ftstune::pow_q;
  const DiscreteGains& G = cfg_.gains;
  const double dt = cfg_.dt;
  const Vec3d b(x[0], x[1], x[2]), v(x[3], x[4], x[5]), zero = Vec3d::Zero();
  StepDouble s;
  const PositionErrors<double> e = discrete_position_errors(b, v, zero, zero, zero, dt);
  const DiscretePositionOut<double> out = discrete_position_law(G, cfg_.plant, e, v, dt);
  if (!out.status.ok()) {
    s.singular = true;
    s.dV = s.dV_reduced = s.V = s.V_next = std::numeric_limits<double>::quiet_NaN();
    return s;
  }
  Vec3d bn, vn;
  translational_step(cfg_.plant, dt, b, v, out.phi, zero, bn, vn);  // φ applied exactly (fully actuated)
  const PositionErrors<double> e1 = discrete_position_errors(bn, vn, zero, zero, zero, dt);
  const DiscretePositionOut<double> out1 = discrete_position_law(G, cfg_.plant, e1, vn, dt);
  const double q = G.q();
  if (cfg_.function == PositionLyapunov::V_l) {
    s.V = out.V_l;
    s.V_next = out1.status.ok() ? out1.V_l : std::numeric_limits<double>::quiet_NaN();
    s.dV_reduced = psi_decrease(2 * out.V_l, q, G.kappa);
    s.l_residual = (out1.l - out.Lk * out.l).norm();
  } else {
    s.V = out.V_pos;
    s.V_next = 0.5 * bn.dot(G.P * bn);
    s.dV_reduced = dt * v.dot(G.P * b) + 0.5 * dt * dt * v.dot(G.P * v);
  }
  s.dV = s.V_next - s.V;
  if (cfg_.condition == Condition::rate) {
    const double add = cfg_.rate_gamma * pow_q(s.V, cfg_.rate_alpha);
    s.dV += add;
    s.dV_reduced += add;
  }
  return s;
}

void PositionStep::replay(const double* x, double& g, double& V) const {
  const StepDouble s = step_double(x);
  g = s.dV;
  V = s.V;
}

}  // namespace certify
}  // namespace ftstune
