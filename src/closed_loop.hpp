#pragma once
// The closed loop at one step: a model built once (problem, scheme, plant and gains in the
// scalar type, Δt) and the controller that evaluates the chosen scheme at step k, writes
// the law's quantities into the step's row and returns the force vector the plant receives.
// Written once for every scalar type: double, ceres::Jet, and the SIMD lane types of batch/
// (W rollouts in lock-step, one per lane, each bitwise its double rollout): every branch on
// a value is a mask (src/lanes.hpp), and a lane that fails records its failure and stops
// mattering to the others (ControllerMemory::running).
//
// Step k, discrete scheme ("predictive" desired attitude, docs/readings.md):
//   φ_k  = position law (47) at (b_k, v_k)           → R_d,k, f_k
//   R_{k+1} = R_k exp(Δt Ω_k^), (b_{k+1}, v_{k+1}) from (15) with f_k (no disturbance)
//   φ_{k+1} → R_d,k+1, f_{k+1};  (b_{k+2}, v_{k+2}) → φ_{k+2} → R_d,k+2
//   Ω_d,k = vee(log(R_d,kᵀR_d,k+1))/Δt,  Ω_d,k+1 = vee(log(R_d,k+1ᵀR_d,k+2))/Δt
//   Q_k = R_d,kᵀR_k,  Q_{k+1} = R_d,k+1ᵀR_{k+1} (= F_d,kᵀQ_kF_k, eq 17)
//   u_k  = attitude law (80)
// "lagged": Ω_d,k = vee(log(R_d,k−1ᵀR_d,k))/Δt (Ω_d,0 = 0), R_d,k+1 ≈ R_d,k exp(ΔtΩ_d,k^),
//   Ω_d,k+1 ≈ Ω_d,k.
// Continuous scheme: (91) and (90) at t_k with the analytic b_d, v_d, v̇_d, held over the
// step; Ω_d,k and Ω̇_d,k = (Ω_d,k+1 − Ω_d,k)/Δt from the same one- and two-step
// prediction of its own desired attitude, or by backward differences (Ω_d,0 = Ω̇_d,0 = 0).

#include <array>
#include <type_traits>
#include <vector>

#include "src/attitude_law.hpp"
#include "src/desired_attitude.hpp"
#include "src/plant.hpp"
#include "src/position_law.hpp"
#include "src/problem.hpp"
#include "src/so3.hpp"
#include "src/step_record.hpp"

namespace ftstune {

/// Everything a rollout needs besides the initial state and the workspace, built once:
/// the problem (options, reference, disturbances), the scheme, and the plant and gains in
/// the scalar type T (so tuning can differentiate with respect to them).
template <class T>
struct ClosedLoopModel {
  const Problem* problem = nullptr;
  Scheme scheme = Scheme::discrete;
  PlantT<T> plant;     // the model the laws and their predictions use
  PlantT<T> vehicle;   // the rigid body the plant step integrates ([vehicle], else the model)
  DiscreteGainsT<T> discrete;
  ContinuousGainsT<T> continuous;
  T dt = T(0);
  long steps = 0;
  Mat3<T> J_inv;       // the vehicle's J⁻¹
  /// false: a discrete run's rows hold V_ct = 0 instead of the continuous scheme's
  /// translational V (a pow per step that no cost, summary or campaign record of a discrete
  /// run reads; simulate's trajectory shows it). The continuous scheme always records it.
  bool record_V_ct = true;
  bool records_V_ct() const { return record_V_ct || scheme == Scheme::continuous; }
  /// Each lane's problem (a plain scalar: `problem`), for what a lane may have of its own
  /// besides the plant, vehicle and gains above: disturbances, sensor noise, actuator limits.
  /// Everything else (options, reference, time grid, the delay) is `problem`'s for all lanes.
  std::array<const Problem*, lane_traits<T>::lanes> lane_problem{};
  bool lanes_differ = false;  // some lane's problem is not `problem`

  const Problem& pb() const { return *problem; }
  const Problem& lane_pb(int l) const { return *lane_problem[static_cast<size_t>(l)]; }
};

/// The model of `pb` with its scheme and the given plant and gains (`pb` must outlive it).
/// The vehicle is the problem's [vehicle] where it differs from the model, else `plant`.
template <class T>
ClosedLoopModel<T> closed_loop_model(const Problem& pb, Scheme scheme, const PlantT<T>& plant,
                                     const DiscreteGainsT<T>& discrete, const ContinuousGainsT<T>& continuous) {
  ClosedLoopModel<T> m;
  m.problem = &pb;
  m.scheme = scheme;
  m.plant = plant;
  m.vehicle = pb.vehicle.m || pb.vehicle.J ? pb.vehicle_plant().cast<T>() : plant;
  m.discrete = discrete;
  m.continuous = continuous;
  m.dt = T(pb.scenario.dt);
  m.steps = pb.steps();
  m.J_inv = m.vehicle.J.inverse();
  m.lane_problem.fill(&pb);
  return m;
}

/// The model of `pb` with the problem's own plant and gains, in double.
inline ClosedLoopModel<double> closed_loop_model(const Problem& pb, Scheme scheme) {
  return closed_loop_model<double>(pb, scheme, pb.plant, pb.discrete, pb.continuous);
}

/// The scheme's position law and desired attitude evaluated at step j and state (b, v).
template <class T>
struct ForceAt {
  long step = -1;
  Vec3<T> b, v;
  law_status_t<T> status;          // the law and the desired attitude are defined
  Vec3<T> phi;                     // force vector (N)
  Mat3<T> Rd;                      // desired attitude from phi
  DiscretePositionOut<T> pos;      // the discrete law's quantities (discrete scheme)
};

/// Reusing an earlier evaluation because its inputs match bit for bit is sound for double and
/// for lane types (the same inputs give the same bits); not for ceres::Jet or Taylor2, whose ==
/// compares values and not derivatives.
template <class T>
inline constexpr bool reuse_by_bits_v = std::is_same_v<T, double> || is_lane_type_v<T>;

/// Coefficient-wise a == b (per lane for a lane type). Equal values, not bits: +0 == −0, so a
/// reuse may differ from a recomputation in the sign of a zero, the same way in the scalar and
/// the lane code (NaN never matches).
template <class DA, class DB>
mask_t<typename DA::Scalar> same_values(const Eigen::MatrixBase<DA>& a, const Eigen::MatrixBase<DB>& b) {
  mask_t<typename DA::Scalar> m = a(0) == b(0);
  for (Eigen::Index i = 1; i < a.size(); ++i) m = m && a(i) == b(i);
  return m;
}

/// What step k's discrete attitude law leaves for step k+1 (predictive): when the plant
/// reached the predicted state, step k+1's Q_k is step k's Q_{k+1} (= R_d,k+1ᵀ R_k F_k, and
/// R_{k+1} = R_k F_k is the same product) and its Ω_d,k is step k's Ω_d,k+1 (the same R_d,k+1,
/// R_d,k+2). Step k+1 reuses z_K(Q_{k+1}) (60) and Ω_d,k+1 only where its own inputs equal these
/// bit for bit (on every running lane), so reuse changes no bit of the result.
template <class T>
struct AttitudeCarry {
  bool enabled = true;  // false: never reuse (rollout's reuse_predictions = false)
  bool valid = false;
  Mat3<T> Q_next;       // Q_{k+1}
  Vec3<T> z_next;       // z_K(Q_{k+1}), eq (60)
  Mat3<T> Rd1, Rd2;     // R_d,k+1, R_d,k+2 of the prediction
  Vec3<T> Omegad_next;  // Ω_d,k+1 = vee(log(R_d,k+1ᵀ R_d,k+2))/Δt

  /// Ω_d,k = vee(log(R_d,kᵀ R_d,k+1))/Δt, from the carry when (Rd0, Rd1) are its (Rd1, Rd2).
  Vec3<T> desired_rate(const Mat3<T>& Rd0, const Mat3<T>& Rd1_now, const T& dt, const mask_t<T>& running) const {
    if constexpr (reuse_by_bits_v<T>)
      if (valid && all(!running || (same_values(Rd0, Rd1) && same_values(Rd1_now, Rd2)))) return Omegad_next;
    return so3_log(Rd0.transpose() * Rd1_now) / dt;
  }
  /// Sets in.z (z_K(Q_k)) when Q_k is the carried Q_{k+1}.
  void offer_z(AttitudeLawInput<T>& in, const mask_t<T>& running) const {
    if constexpr (reuse_by_bits_v<T>)
      if (valid && all(!running || same_values(in.Q, Q_next))) {
        in.has_z = true;
        in.z = z_next;
      }
  }
  /// Keeps what step k computed for step k+1.
  void keep(const AttitudeLawInput<T>& in, const DiscreteAttitudeOut<T>& att, const Mat3<T>& Rd1_, const Mat3<T>& Rd2_) {
    if constexpr (reuse_by_bits_v<T>) {
      valid = enabled;
      Q_next = in.Q_next;
      z_next = att.z_next;
      Rd1 = Rd1_;
      Rd2 = Rd2_;
      Omegad_next = in.Omegad_next;
    }
  }
};

/// What the controller carries from one step to the next, explicitly: no hidden mutable
/// state in a law. `memo` holds the last position-law evaluations keyed by (step, b, v)
/// compared bit for bit: the one- and two-step predictions made at step k are exactly
/// the evaluations steps k+1 and k+2 need when no disturbance intervened (the plant and
/// the prediction share translational_step), so reuse changes no bit of the result.
/// A step uses at most three entries (steps k, k+1, k+2), pinned while it runs.
template <class T>
struct ControllerMemory {
  mask_t<T> running = mask_t<T>(true);  // lanes still running: memo entries must match on these
  bool has_prev = false;
  Mat3<T> Rd_prev = Mat3<T>::Identity();
  Vec3<T> Omegad_prev = Vec3<T>::Zero();
  bool reuse = true;
  static constexpr int kSlots = 4;
  ForceAt<T> memo[kSlots];
  int next = 0;
  unsigned pinned = 0;
  AttitudeCarry<T> carry;
};

/// Each lane's first failure within one step of the controller, and where it happened (the
/// prefix of its message: "" for the law at k itself).
template <class T>
struct StepFailure {
  law_status_t<T> status;
  std::array<const char*, lane_traits<T>::lanes> at{};

  /// Lanes failing in `s` and not before take its failure, at `where_`.
  void add(const law_status_t<T>& s, const char* where_) {
    const mask_t<T> fresh = merge_failure(status, s);
    if (none(fresh)) return;
    for (int l = 0; l < lane_traits<T>::lanes; ++l)
      if (lane_of(fresh, l)) at[static_cast<size_t>(l)] = where_;
  }
  mask_t<T> failed() const { return !ok_mask(status); }
};

namespace detail {
/// ½ b̃ᵀb̃ + σᵀσ/(2κ_t), σ = ṽ + κ_t b̃/(b̃ᵀb̃)^q: the continuous scheme's translational V.
template <class T>
T continuous_translational_V(const ContinuousGainsT<T>& cg, const Vec3<T>& b_err, const Vec3<T>& v_err) {
  const T x = b_err.squaredNorm();
  Vec3<T> sigma = v_err;
  const mask_t<T> x_pos = x > T(0);
  if (all(x_pos))
    sigma += cg.kt * b_err / pow_q(x, cg.q());
  else if (any(x_pos))
    sigma = where(x_pos, Vec3<T>(sigma + cg.kt * b_err / pow_q(where(x_pos, x, T(1)), cg.q())), sigma);
  return x / T(2) + sigma.squaredNorm() / (T(2) * cg.kt);
}
}  // namespace detail

/// The discrete position scores of a row (both schemes are scored with them, docs/readings.md):
/// V_pos (35) with the discrete P, l_k (37) and 𝒱_l (46) (zero where the law is singular).
template <class T>
void record_position_scores(StepRecord<T>& row, const PositionErrors<T>& e, const DiscretePositionOut<T>& pd,
                            const Mat3<T>& P) {
  row.V_pos = e.b_err.dot(P * e.b_err) / T(2);
  const mask_t<T> ok = ok_mask(pd.status);
  row.l = where(ok, pd.l, Vec3<T>(Vec3<T>::Zero()));
  row.V_l = where(ok, pd.V_l, T(0));
}

/// The same from the law's output alone, whose V_pos is (35) at the row's state.
template <class T>
void record_position_scores(StepRecord<T>& row, const DiscretePositionOut<T>& pd) {
  row.V_pos = pd.V_pos;
  const mask_t<T> ok = ok_mask(pd.status);
  row.l = where(ok, pd.l, Vec3<T>(Vec3<T>::Zero()));
  row.V_l = where(ok, pd.V_l, T(0));
}

/// The attitude part of a row from the discrete law's output.
template <class T>
void record_attitude(StepRecord<T>& row, const DiscreteAttitudeOut<T>& att, const Mat3<T>& Rd, const Vec3<T>& Omegad,
                     const Mat3<T>& Q) {
  row.tau = att.tau;
  row.Rd = Rd;
  row.Omegad = Omegad;
  row.omega = att.omega;
  row.psi = att.psi;
  row.Phi = att.Phi;
  row.V_psi = att.V_psi;
  row.V_morse = att.V_morse;
  row.att_err = attitude_error_angle(Q);
}

/// The attitude part of a row from the continuous law's output (Φ is the discrete law's only).
template <class T>
void record_attitude(StepRecord<T>& row, const ContinuousAttitudeOut<T>& att, const Mat3<T>& Rd,
                     const Vec3<T>& Omegad, const Mat3<T>& Q) {
  row.tau = att.tau;
  row.Rd = Rd;
  row.Omegad = Omegad;
  row.omega = att.omega;
  row.psi = att.Psi;
  row.Phi = T(0);
  row.V_psi = att.V_psi;
  row.V_morse = att.V_morse;
  row.att_err = attitude_error_angle(Q);
}

/// Evaluates the model's scheme at step k and writes the law's quantities into `row`.
template <class T>
class ClosedLoop {
 public:
  ClosedLoop(const ClosedLoopModel<T>& model, const std::vector<ReferenceSample>& ref)
      : m_(model), pb_(model.pb()), ref_(ref) {}

  /// The Lyapunov values of a row scored on the true state x when the law read a noisy
  /// measurement: V_pos, l_k, 𝒱_l and V_ct at (b, v); ω, ψ (or Ψ), V_psi, V_morse and the
  /// attitude error with the law's own R_d and Ω_d.
  void rescore(long k, const RigidBodyState<T>& x, StepRecord<T>& row) const {
    const PositionErrors<T> e = errors(x.b, x.v, k);
    record_position_scores(row, e, discrete_position_law(m_.discrete, m_.plant, e, x.v, m_.dt), m_.discrete.P);
    row.V_ct = m_.records_V_ct() ? detail::continuous_translational_V(m_.continuous, Vec3<T>(x.b - ref_[k].b.template cast<T>()),
                                                                      Vec3<T>(x.v - ref_[k].v.template cast<T>()))
                                 : T(0);
    const Mat3<T> Q = row.Rd.transpose() * x.R;
    const bool discrete = m_.scheme == Scheme::discrete;
    const T q = discrete ? m_.discrete.q() : m_.continuous.q();
    const Vec3<T>& K = discrete ? m_.discrete.K : m_.continuous.K;
    row.omega = x.Omega - Q.transpose() * row.Omegad;                                                // (9)
    row.psi = row.omega + (discrete ? m_.discrete.kl : m_.continuous.kr) * z_K(s_K(Q, K), q);      // (63) / (92)
    row.V_psi = row.psi.dot(m_.plant.J * row.psi) / T(2);
    row.V_morse = (discrete ? m_.discrete.kp : m_.continuous.kp) * morse(Q, K);
    row.att_err = attitude_error_angle(Q);
  }

  /// The law at step k on the state it reads, x: the row's law columns, the force vector the
  /// law believes the plant receives (f R e3, or φ), F = exp(Δt Ω_k^) and R1 = R_k F (the
  /// attitude the plant reaches, which the prediction needs too). Each lane's first failure
  /// goes into `fail`; the step ends early once every running lane has failed.
  void control(long k, const RigidBodyState<T>& x, ControllerMemory<T>& mem, StepRecord<T>& row,
               Vec3<T>& applied_force, Mat3<T>& F, Mat3<T>& R1, StepFailure<T>& fail) const {
    mem.pinned = 0;
    F = so3_exp(m_.dt * x.Omega);
    R1 = x.R * F;
    // Scores common to both schemes: discrete V_pos, V_l and continuous V_ct.
    const ForceAt<T>* s0 = nullptr;
    if (m_.scheme == Scheme::discrete) {
      s0 = &law_at(k, x.b, x.v, mem);
      fail.add(s0->pos.status, "");
      if (done(fail, mem)) return;
      record_position_scores(row, s0->pos);  // the law's own V_pos (35): the same expression
    } else {
      const PositionErrors<T> e = errors(x.b, x.v, k);
      record_position_scores(row, e, discrete_position_law(m_.discrete, m_.plant, e, x.v, m_.dt), m_.discrete.P);
    }
    if (m_.records_V_ct()) {
      const Vec3<T> b_err_a = x.b - ref_[k].b.template cast<T>();
      const Vec3<T> v_err_a = x.v - ref_[k].v.template cast<T>();
      row.V_ct = detail::continuous_translational_V(m_.continuous, b_err_a, v_err_a);
    } else {
      row.V_ct = T(0);
    }
    if (m_.scheme == Scheme::continuous) s0 = &law_at(k, x.b, x.v, mem);
    fail.add(s0->status, "");
    if (done(fail, mem)) return;
    row.phi = s0->phi;
    row.f = thrust_magnitude(s0->phi, x.R, pb_.options.thrust);
    applied_force = applied(s0->phi, row.f, x.R);
    if (m_.scheme == Scheme::discrete) control_discrete(k, x, mem, row, applied_force, F, R1, *s0, fail);
    else control_continuous(k, x, mem, row, applied_force, R1, *s0, fail);
  }

 private:
  /// Every lane still running has failed this step (a plain scalar: the step failed).
  static bool done(const StepFailure<T>& fail, const ControllerMemory<T>& mem) {
    return all(fail.failed() || !mem.running);
  }

  PositionErrors<T> errors(const Vec3<T>& b, const Vec3<T>& v, long j) const {
    return discrete_position_errors(b, v, ref_[j].b, ref_[j + 1].b, ref_[j + 2].b, m_.dt);
  }

  Vec3<T> applied(const Vec3<T>& phi, const T& f, const Mat3<T>& R) const {
    return pb_.options.coupling == Coupling::underactuated ? Vec3<T>(f * R.col(2)) : phi;
  }

  /// The scheme's own position law (and the desired attitude it implies) at (b, v), step j:
  /// an entry of mem.memo, valid until the next control() call. An entry serves when its
  /// inputs match on every running lane (the same inputs give the same bits).
  const ForceAt<T>& law_at(long j, const Vec3<T>& b, const Vec3<T>& v, ControllerMemory<T>& mem) const {
    if constexpr (reuse_by_bits_v<T>) {
      if (mem.reuse)
        for (int i = 0; i < ControllerMemory<T>::kSlots; ++i) {
          const ForceAt<T>& m = mem.memo[i];
          if (m.step == j && all(!mem.running || (same_values(m.b, b) && same_values(m.v, v)))) {
            mem.pinned |= 1u << i;
            return m;
          }
        }
    }
    int slot = mem.next;
    for (int n = 0; n < ControllerMemory<T>::kSlots && ((mem.pinned >> slot) & 1u); ++n)
      slot = (slot + 1) % ControllerMemory<T>::kSlots;  // a step pins at most 3 of the 4
    mem.next = (slot + 1) % ControllerMemory<T>::kSlots;
    mem.pinned |= 1u << slot;
    ForceAt<T>& out = mem.memo[slot];
    out.step = j;
    out.b = b;
    out.v = v;
    if (m_.scheme == Scheme::discrete) {
      out.pos = discrete_position_law(m_.discrete, m_.plant, errors(b, v, j), v, m_.dt);
      out.phi = out.pos.phi;
      out.status = out.pos.status;
    } else {
      const Vec3<T> be = b - ref_[j].b.template cast<T>();
      const Vec3<T> ve = v - ref_[j].v.template cast<T>();
      const ContinuousPositionOut<T> o =
          continuous_position_law(m_.continuous, m_.plant, be, ve, Vec3<T>(ref_[j].a.template cast<T>()));
      out.phi = o.phi;
      out.status = o.status;
    }
    if (any(ok_mask(out.status))) {
      const DesiredAttitude<T> d = desired_attitude(out.phi, heading_at(ref_[j], pb_.options.heading));
      merge_failure(out.status, d.status);
      out.Rd = d.Rd;
    }
    return out;
  }

  /// One- and two-step prediction of the desired attitude: the memo entries of steps k+1 and
  /// k+2 (R_d,k+1, R_d,k+2), or nullptr once every running lane has failed.
  std::pair<const ForceAt<T>*, const ForceAt<T>*> predict(long k, const RigidBodyState<T>& x, const Mat3<T>& R1,
                                                          const Vec3<T>& applied0, ControllerMemory<T>& mem,
                                                          StepFailure<T>& fail) const {
    Vec3<T> b1, v1, b2, v2;
    const Vec3<T> zero = Vec3<T>::Zero();
    translational_step(m_.plant, m_.dt, x.b, x.v, applied0, zero, b1, v1);
    const ForceAt<T>& s1 = law_at(k + 1, b1, v1, mem);
    fail.add(s1.status, "at the predicted step k+1: ");
    if (done(fail, mem)) return {nullptr, nullptr};
    const T f1 = thrust_magnitude(s1.phi, R1, pb_.options.thrust);
    translational_step(m_.plant, m_.dt, b1, v1, applied(s1.phi, f1, R1), zero, b2, v2);
    const ForceAt<T>& s2 = law_at(k + 2, b2, v2, mem);
    fail.add(s2.status, "at the predicted step k+2: ");
    if (done(fail, mem)) return {nullptr, nullptr};
    return {&s1, &s2};
  }

  void control_discrete(long k, const RigidBodyState<T>& x, ControllerMemory<T>& mem, StepRecord<T>& row,
                        const Vec3<T>& applied_force, const Mat3<T>& F, const Mat3<T>& R1, const ForceAt<T>& s0,
                        StepFailure<T>& fail) const {
    const T dt = m_.dt;
    AttitudeLawInput<T> in;
    in.Q = s0.Rd.transpose() * x.R;
    in.F = F;
    in.Omega = x.Omega;
    const bool predictive = pb_.options.desired_attitude == DesiredAttitudeMode::predictive;
    std::pair<const ForceAt<T>*, const ForceAt<T>*> s12{nullptr, nullptr};
    if (predictive) {
      s12 = predict(k, x, R1, applied_force, mem, fail);
      if (!s12.first) return;
      const Mat3<T>& Rd1 = s12.first->Rd;
      const Mat3<T>& Rd2 = s12.second->Rd;
      in.Omegad = mem.carry.desired_rate(s0.Rd, Rd1, dt, mem.running);
      in.Omegad_next = so3_log(Rd1.transpose() * Rd2) / dt;
      in.Q_next = Rd1.transpose() * R1;
      mem.carry.offer_z(in, mem.running);
    } else {
      in.Omegad = mem.has_prev ? Vec3<T>(so3_log(mem.Rd_prev.transpose() * s0.Rd) / dt) : Vec3<T>(Vec3<T>::Zero());
      const Mat3<T> Fd = so3_exp(dt * in.Omegad);
      in.Omegad_next = in.Omegad;
      in.Q_next = Fd.transpose() * in.Q * F;  // eq (17)
      mem.has_prev = true;
      mem.Rd_prev = s0.Rd;
    }
    const DiscreteAttitudeOut<T> att = discrete_attitude_law(m_.discrete, m_.plant.J, in, dt);
    fail.add(att.status, "");
    if (done(fail, mem)) return;
    if (predictive) mem.carry.keep(in, att, s12.first->Rd, s12.second->Rd);
    record_attitude(row, att, s0.Rd, in.Omegad, in.Q);
  }

  void control_continuous(long k, const RigidBodyState<T>& x, ControllerMemory<T>& mem, StepRecord<T>& row,
                          const Vec3<T>& applied_force, const Mat3<T>& R1, const ForceAt<T>& s0,
                          StepFailure<T>& fail) const {
    const T dt = m_.dt;
    Vec3<T> Omegad, Omegad_dot;
    if (pb_.options.desired_rates == DesiredRates::predictive) {
      const auto [s1, s2] = predict(k, x, R1, applied_force, mem, fail);
      if (!s1) return;
      Omegad = so3_log(s0.Rd.transpose() * s1->Rd) / dt;
      const Vec3<T> Omegad1 = so3_log(s1->Rd.transpose() * s2->Rd) / dt;
      Omegad_dot = (Omegad1 - Omegad) / dt;
    } else {
      if (mem.has_prev) {
        Omegad = so3_log(mem.Rd_prev.transpose() * s0.Rd) / dt;
        Omegad_dot = (Omegad - mem.Omegad_prev) / dt;
      } else {
        Omegad.setZero();
        Omegad_dot.setZero();
      }
      mem.has_prev = true;
      mem.Rd_prev = s0.Rd;
      mem.Omegad_prev = Omegad;
    }
    const Mat3<T> Q = s0.Rd.transpose() * x.R;
    const ContinuousAttitudeOut<T> att = continuous_attitude_law(
        m_.continuous, m_.plant.J, Q, x.Omega, Omegad, Omegad_dot, pb_.options.continuous_torque);
    fail.add(att.status, "");
    if (done(fail, mem)) return;
    record_attitude(row, att, s0.Rd, Omegad, Q);
  }

  const ClosedLoopModel<T>& m_;
  const Problem& pb_;
  const std::vector<ReferenceSample>& ref_;
};

}  // namespace ftstune
