#pragma once
// The continuous rigid-body plant of eqs (10)-(13), integrated with SUNDIALS CVODE:
//   ḃ = v,  m v̇ = m g e3 − F − φ_D,  Ṙ = R Ω^,  J Ω̇ = JΩ × Ω + τ + τ_D
// with the attitude carried as a unit quaternion q (q̇ = ½ q ⊗ (0, Ω)), normalised
// inside the right-hand side and renormalised at every sample, so R(q/|q|) is
// orthogonal to machine precision; |q| − 1 drift is reported.
//
// Closed loops (CvodeMode):
//   sampled:    either scheme's law evaluated at t_k from the plant's state and held
//               (zero-order hold) over [t_k, t_k+1); CVODE restarted (CVodeReInit) at
//               every sample so the input discontinuity is never integrated across.
//   continuous: the continuous FTS law (90)-(91) evaluated inside the right-hand side,
//               with Ω_d, Ω̇_d the exact time derivatives of the desired attitude its own
//               force generates (second-order Taylor arithmetic through φ_c(t) and
//               R_d(φ_c)). The law is not Lipschitz at zero error: integration stops
//               (CVODE root finding) when the translational V (½b̃ᵀb̃ + σᵀσ/2κ_t) or the
//               attitude V (½ΨᵀJΨ + k_p<I − Q, K>) falls below cvode.v_stop (default 1e-8);
//               the summary reports the stop time. Without the stop, CVODE's steps
//               collapse where |b̃|^{−2q} terms of φ̈_c blow up (CV_TOO_MUCH_WORK).

#include <string>

#include "src/problem.hpp"
#include "src/rollout.hpp"

namespace ftstune {

struct CvodeStats {
  long steps = 0;
  long rhs_evals = 0;
  long error_test_failures = 0;
  long nonlinear_failures = 0;
  long restarts = 0;                      // CVodeReInit calls (one per sample)
  double max_orthogonality_error = 0.0;   // max ‖RᵀR − I‖ over the stored states
  double final_orthogonality_error = 0.0;
  double max_quaternion_drift = 0.0;      // max ||q| − 1| before renormalisation
  bool converged_early = false;           // continuous mode: V < v_stop reached
  double stop_time = 0.0;                 // t at which V < v_stop was reached
  std::string message;                    // CVODE's message on failure
};

/// Closed loop on the CVODE plant, sampled on the problem's Δt grid into `ws` (same rows
/// as the discrete rollout). A failure of CVODE is status `solver_failed` at the sample
/// where it happened, its message (and `stats.message`) holding CVODE's flag name and
/// text; nothing is thrown through CVODE. Throws UsageError for the continuous
/// mode with the discrete scheme (it has no continuous-time form).
RolloutResult rollout_cvode(const Problem& pb, Scheme scheme, CvodeMode mode,
                            RolloutWorkspace<double>& ws, CvodeStats& stats);

/// Open loop: the plant driven by given force (inertial, N) and torque (body, N m)
/// functions of time and of the current state (so a force may turn with the body) from x0 to
/// each time in `times`; states written to `out`. Used by the tests (torque-free body, free
/// fall, convergence order, a thrust along R(t) e3).
using OpenLoopInput = void (*)(double t, const RigidBodyState<double>& x, const void* ctx, Vec3d& force, Vec3d& torque);
Status integrate_open_loop(const Plant& plant, const CvodeSettings& settings,
                         const RigidBodyState<double>& x0, const std::vector<double>& times,
                         OpenLoopInput input, const void* ctx,
                         std::vector<RigidBodyState<double>>& out, CvodeStats& stats);

/// The continuous-time law at (t, x) as the continuous mode evaluates it: its V
/// (½b̃ᵀb̃ + σᵀσ/2κ_t + ½ΨᵀJΨ + k_p<I − Q, K>) and the analytic V̇
/// −κ_t(b̃ᵀb̃)^{1/p} − (σᵀP_rσ)^{1/p} − (ΨᵀLΨ)^{1/p} − k_pκ_r(s_Kᵀs_K)^{1/p}; a singular status
/// where the law is.
struct ContinuousLyapunov {
  Status status;  // singular where the law is
  double V = 0, Vdot = 0;
};
ContinuousLyapunov continuous_lyapunov(const Problem& pb, double t, const RigidBodyState<double>& x);

/// Unit quaternion (w, x, y, z) ↔ rotation matrix (body → inertial).
Mat3d quaternion_to_rotation(const Eigen::Vector4d& q);
Eigen::Vector4d rotation_to_quaternion(const Mat3d& R);

}  // namespace ftstune
