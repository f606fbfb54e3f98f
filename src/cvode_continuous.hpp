#pragma once
// The continuous FTS law (90)-(91) at (t, x) as the CVODE plant's continuous mode evaluates it
// inside the right-hand side: φ_c, the desired attitude it generates with its exact Ω_d and
// Ω̇_d (second-order Taylor arithmetic through φ_c(t) along the closed loop), τ_c, V and the
// analytic V̇. Internal to src/cvode_*.cpp.

#include "src/cvode_plant.hpp"

namespace ftstune::cvode_detail {

struct ContinuousEval {
  Status status;  // singular where the law is
  Vec3d phi, applied, tau, Omegad, Omegad_dot;
  Mat3d Rd;
  ContinuousPositionOut<double> pos;
  ContinuousAttitudeOut<double> att;
  double V = 0;  // ½b̃ᵀb̃ + σᵀσ/(2κ_t) + ½ΨᵀJΨ + k_p<I − Q, K>
  double Vdot = 0;  // the law's analytic V̇ (exact for the fully actuated plant, no disturbance)
};
/// The law at (t, x), k the sample interval t is in (for random disturbances).
ContinuousEval continuous_law(const Problem& pb, double t, const RigidBodyState<double>& x, long k);

}  // namespace ftstune::cvode_detail
