#pragma once
// What a closed-loop rollout records: one row per step (the state at step k, its
// reference, and the inputs and Lyapunov values of the law at k), the preallocated
// workspace that holds the rows, and the rollout's result.

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "src/lanes.hpp"
#include "src/problem.hpp"
#include "src/status.hpp"
#include "src/vehicle.hpp"

namespace ftstune {

/// One row of the trajectory: the state at step k and the inputs applied from k to k+1.
template <class T>
struct StepRecord {
  long k = 0;
  double t = 0;
  Vec3<T> b, v;       // state
  Mat3<T> R;
  Vec3<T> Omega;
  Vec3d bd, vd;       // analytic b_d(t_k), v_d(t_k)
  Vec3<T> phi;        // force vector the position law asks for (N, inertial)
  T f = T(0);         // thrust magnitude (N)
  Vec3<T> tau;        // torque (N m, body)
  Mat3<T> Rd;         // desired attitude R_d,k
  Vec3<T> Omegad;     // desired angular velocity Ω_d,k
  Vec3<T> omega;      // angular velocity error ω_k, eq (9)
  Vec3<T> psi;        // ψ_k (63) for the discrete scheme, Ψ (92) for the continuous one
  Vec3<T> l;          // l_k (37), discrete gains
  T Phi = T(0);       // Φ_k (69), discrete scheme only
  T V_pos = T(0);     // ½ b̃ᵀPb̃ (35), discrete P, discrete b̃
  T V_l = T(0);       // ½ lᵀl (46), discrete gains
  T V_psi = T(0);     // ½ ψᵀJψ of the scheme's own attitude variable
  T V_morse = T(0);   // k_p <I − Q, K> with the scheme's own k_p, K
  T V_ct = T(0);      // ½ b̃ᵀb̃ + σᵀσ/(2κ_t), section 7, analytic reference
  T att_err = T(0);   // eq (96)
  T f_applied = T(0);       // the thrust the vehicle applies over [t_k, t_k+1) (its mean): f unless
  Vec3<T> tau_applied;      // actuators delay, clip or lag it; likewise the torque
  mask_t<T> clipped = mask_t<T>(false);  // saturation changed the command applied at this step

  T V_att() const { return V_psi + V_morse; }  // eq (66), J-weighted
  T V() const { return V_pos + V_att(); }       // the V of eq (97)
  /// The scheme's own V: 𝒱_l + V_att (discrete) or V_ct + V_att (continuous).
  T V_own(Scheme s) const { return (s == Scheme::discrete ? V_l : V_ct) + V_att(); }

  /// The first of the law's scalar outputs that is not finite (an overflow somewhere in the
  /// law or its Lyapunov values), or nullptr.
  const char* first_non_finite() const;
};

/// The law's scalar outputs a rollout requires finite, in the order they are checked, and the
/// name a failure's message gives each ("... is not finite (overflow)").
template <class T>
struct FiniteField {
  T StepRecord<T>::*field;
  const char* name;
};
template <class T>
inline constexpr FiniteField<T> kFiniteFields[] = {
    {&StepRecord<T>::f, "the thrust f"},
    {&StepRecord<T>::V_pos, "V_pos (35)"},
    {&StepRecord<T>::V_l, "V_l (46)"},
    {&StepRecord<T>::V_psi, "the psi part of V_att (66)"},
    {&StepRecord<T>::V_morse, "the Morse part of V_att (66)"},
    {&StepRecord<T>::V_ct, "V_ct, the continuous scheme's translational V"},
    {&StepRecord<T>::att_err, "the attitude error angle (96)"}};

template <class T>
const char* StepRecord<T>::first_non_finite() const {
  using std::isfinite;
  for (const FiniteField<T>& c : kFiniteFields<T>)
    if (!isfinite(this->*c.field)) return c.name;
  return nullptr;
}

/// How a rollout ended: rows 0..rows−1 of the workspace are complete; `step` is the step of
/// the failure (−1 when ok). When the state at the failing step is known (the law failed
/// there, or the state left its bounds), row `rows` holds that state and its reference
/// (not the law's outputs) and state_rows = rows + 1; else state_rows = rows.
struct RolloutResult {
  Status status;
  long step = -1;
  long rows = 0;
  long state_rows = 0;

  bool ok() const { return status.ok(); }
  /// A failure at `step` after `rows` complete rows; `state_known`: row `rows` holds the
  /// state at the failure.
  static RolloutResult failed(StatusCode code, std::string why, long step, long rows, bool state_known = true) {
    return {Status::failure(code, std::move(why)), step, rows, rows + (state_known ? 1 : 0)};
  }
};

/// `out` = the reference at t_j = j dt, j = 0 .. count − 1; returns the first j whose sample
/// is not finite (−1: none).
inline long sample_reference(const Reference& reference, double dt, long count, std::vector<ReferenceSample>& out) {
  out.resize(static_cast<size_t>(count));
  long non_finite = -1;
  for (long j = 0; j < count; ++j) {
    ReferenceSample& r = out[static_cast<size_t>(j)];
    r = reference.at(j * dt);
    if (non_finite < 0 && !(r.b.allFinite() && r.v.allFinite() && r.a.allFinite() && r.j.allFinite() &&
                            r.s.allFinite() && std::isfinite(r.yaw) && std::isfinite(r.yaw_rate) &&
                            std::isfinite(r.yaw_acc)))
      non_finite = j;
  }
  return non_finite;
}

/// The rows of one rollout and the reference samples it reads, allocated once by
/// prepare(); a rollout checks that the workspace was prepared for its time grid and
/// reference (fits) and allocates nothing per step.
template <class T>
struct RolloutWorkspace {
  long steps = 0;
  double dt = 0;
  Reference reference;                // what ref was sampled from
  std::vector<ReferenceSample> ref;   // t_j, j = 0 .. steps + 4
  std::vector<StepRecord<T>> rows;    // steps + 1
  long reference_non_finite = -1;     // the first j whose reference sample overflowed (−1: none)
  std::vector<Command<T>> delay_line;  // the actuators' delay line (vehicle.delay_steps + 1)

  void prepare(const Problem& pb) {
    steps = pb.steps();
    dt = pb.scenario.dt;
    reference = pb.scenario.reference;
    reference_non_finite = sample_reference(reference, dt, steps + 5, ref);
    rows.resize(static_cast<size_t>(steps + 1));
    delay_line.assign(static_cast<size_t>(pb.vehicle.actuators.delay_steps) + 1, Command<T>{});
  }
  bool fits(const Problem& pb) const {
    return steps == pb.steps() && dt == pb.scenario.dt && reference == pb.scenario.reference &&
           ref.size() == static_cast<size_t>(steps + 5) && rows.size() == static_cast<size_t>(steps + 1) &&
           delay_line.size() == static_cast<size_t>(pb.vehicle.actuators.delay_steps) + 1;
  }
  /// Throws std::logic_error (a caller's bug) unless the workspace fits pb.
  void require_fits(const Problem& pb) const {
    if (!fits(pb))
      throw std::logic_error("rollout workspace prepared for " + std::to_string(steps) + " steps of dt = " +
                             std::to_string(dt) + " does not fit the problem (" + std::to_string(pb.steps()) +
                             " steps of dt = " + std::to_string(pb.scenario.dt) + "): call prepare(problem)");
  }
};

}  // namespace ftstune
