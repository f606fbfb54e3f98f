#pragma once
// Closed-loop rollout on the discrete plant (15): problem + scheme + Δt + T in,
// a trajectory of every step's state, reference, errors, inputs and Lyapunov
// values out, with a status. The workspace is preallocated by prepare(); the loop
// allocates nothing.
//
// Step k, discrete scheme (spec §5, "predictive" desired attitude):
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

#include <type_traits>
#include <vector>

#include "attitude_law.hpp"
#include "desired_attitude.hpp"
#include "plant.hpp"
#include "position_law.hpp"
#include "problem.hpp"
#include "so3.hpp"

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

  T V_att() const { return V_psi + V_morse; }  // eq (66), J-weighted
  T V() const { return V_pos + V_att(); }       // the V of eq (97)
};

enum class RolloutStatus { ok, diverged, singular };

inline const char* to_string(RolloutStatus s) {
  switch (s) {
    case RolloutStatus::ok: return "ok";
    case RolloutStatus::diverged: return "diverged";
    case RolloutStatus::singular: return "singular";
  }
  return "?";
}

struct RolloutResult {
  RolloutStatus status = RolloutStatus::ok;
  long step = -1;              // step of the failure, −1 when ok
  const char* message = "";    // static text: what failed
  long rows = 0;               // valid rows in the workspace
};

/// The scheme's position law and desired attitude evaluated at step j and state (b, v).
template <class T>
struct ForceAt {
  long step = -1;
  Vec3<T> b, v;
  bool ok = false;                 // the law and the desired attitude are defined
  const char* error = nullptr;     // why not, when !ok
  Vec3<T> phi;                     // force vector (N)
  Mat3<T> Rd;                      // desired attitude from phi
  DiscretePositionOut<T> pos;      // the discrete law's quantities (discrete scheme)
};

/// What the controller carries from one step to the next, explicitly: no hidden mutable
/// state in a law. `memo` caches the last position-law evaluations keyed by (step, b, v)
/// compared bit for bit: the one- and two-step predictions made at step k are exactly
/// the evaluations steps k+1 and k+2 need when no disturbance intervened (the plant and
/// the prediction share translational_step), so reuse changes no bit of the result.
template <class T>
struct ControllerMemory {
  bool has_prev = false;
  Mat3<T> Rd_prev = Mat3<T>::Identity();
  Vec3<T> Omegad_prev = Vec3<T>::Zero();
  bool reuse = true;
  ForceAt<T> memo[3];
  int next = 0;
};

template <class T>
struct RolloutWorkspace {
  long steps = 0;
  std::vector<ReferenceSample> ref;   // t_j, j = 0 .. steps + 4
  std::vector<StepRecord<T>> rows;    // steps + 1

  void prepare(const Problem& pb) {
    steps = pb.steps();
    ref.resize(static_cast<size_t>(steps + 5));
    for (long j = 0; j < steps + 5; ++j) ref[j] = pb.scenario.reference.at(j * pb.scenario.dt);
    rows.resize(static_cast<size_t>(steps + 1));
  }
};

/// Initial state from the problem's scenario, cast to T.
template <class T>
RigidBodyState<T> initial_state(const Problem& pb) {
  return {pb.scenario.b0.cast<T>(), pb.scenario.v0.cast<T>(), pb.scenario.R0.cast<T>(),
          pb.scenario.Omega0.cast<T>()};
}

namespace detail {

template <class T>
bool all_finite(const Vec3<T>& x) {
  using std::isfinite;
  return isfinite(x(0)) && isfinite(x(1)) && isfinite(x(2));
}
template <class T>
bool all_finite(const Mat3<T>& X) {
  using std::isfinite;
  for (int i = 0; i < 9; ++i)
    if (!isfinite(X(i))) return false;
  return true;
}

/// ½ b̃ᵀb̃ + σᵀσ/(2κ_t), σ = ṽ + κ_t b̃/(b̃ᵀb̃)^q: the continuous scheme's translational V.
template <class T>
T continuous_translational_V(const ContinuousGainsT<T>& cg, const Vec3<T>& b_err,
                             const Vec3<T>& v_err) {
  const T x = b_err.squaredNorm();
  Vec3<T> sigma = v_err;
  if (x > T(0)) sigma += cg.kt * b_err / pow_q(x, cg.q());
  return x / T(2) + sigma.squaredNorm() / (T(2) * cg.kt);
}

}  // namespace detail

/// False when the state is not finite or has left the problem's bounds
/// (options.max_position_error from the reference bd, options.max_angular_velocity).
template <class T>
bool state_within_bounds(const Problem& pb, const RigidBodyState<T>& x, const Vec3d& bd) {
  const Vec3<T> b_err = x.b - bd.template cast<T>();
  const double pmax = pb.options.max_position_error, wmax = pb.options.max_angular_velocity;
  return detail::all_finite(x.b) && detail::all_finite(x.v) && detail::all_finite(x.R) &&
         detail::all_finite(x.Omega) && !(b_err.squaredNorm() > T(pmax * pmax)) &&
         !(x.Omega.squaredNorm() > T(wmax * wmax));
}

/// Writes the state at step k and its reference into a row (the rest is the law's).
template <class T>
void begin_row(StepRecord<T>& row, long k, double t, const RigidBodyState<T>& x, const ReferenceSample& ref) {
  row.k = k;
  row.t = t;
  row.b = x.b;
  row.v = x.v;
  row.R = x.R;
  row.Omega = x.Omega;
  row.bd = ref.b;
  row.vd = ref.v;
}

/// The status message of a rollout that left the bounds.
inline constexpr const char* kLeftBounds =
    "state left the bounds (options.max_position_error / max_angular_velocity) or is not finite";

/// Evaluates the chosen scheme at step k and writes the law's quantities into `row`;
/// returns the force vector the plant receives and sets F = exp(Δt Ω_k^).
template <class T>
class ClosedLoop {
 public:
  ClosedLoop(const Problem& pb, Scheme scheme, const PlantT<T>& plant, const DiscreteGainsT<T>& dg,
             const ContinuousGainsT<T>& cg, const std::vector<ReferenceSample>& ref)
      : pb_(pb), scheme_(scheme), plant_(plant), dg_(dg), cg_(cg), ref_(ref),
        dt_(T(pb.scenario.dt)) {}

  /// Returns nullptr on success, else a static message (the law is singular).
  const char* control(long k, const RigidBodyState<T>& x, ControllerMemory<T>& mem,
                      StepRecord<T>& row, Vec3<T>& applied_force, Mat3<T>& F) const {
    F = so3_exp(Vec3<T>(dt_ * x.Omega));
    // Scores common to both schemes (spec §8): discrete V_pos, V_l and continuous V_ct.
    const PositionErrors<T> e = errors(x.b, x.v, k);
    ForceAt<T> s0;
    DiscretePositionOut<T> pd;
    if (scheme_ == Scheme::discrete) {
      s0 = law_at(k, x.b, x.v, mem);
      pd = s0.pos;
      if (pd.status != LawStatus::ok) return s0.error;
    } else {
      pd = discrete_position_law(dg_, plant_, e, x.v, dt_);
    }
    row.V_pos = e.b_err.dot(dg_.P * e.b_err) / T(2);
    row.l = pd.status == LawStatus::ok ? pd.l : Vec3<T>::Zero();
    row.V_l = pd.status == LawStatus::ok ? pd.V_l : T(0);
    const Vec3<T> b_err_a = x.b - ref_[k].b.template cast<T>();
    const Vec3<T> v_err_a = x.v - ref_[k].v.template cast<T>();
    row.V_ct = detail::continuous_translational_V(cg_, b_err_a, v_err_a);
    if (scheme_ == Scheme::continuous) s0 = law_at(k, x.b, x.v, mem);
    if (!s0.ok) return s0.error;
    return scheme_ == Scheme::discrete ? control_discrete(k, x, mem, row, applied_force, F, s0)
                                       : control_continuous(k, x, mem, row, applied_force, F, s0);
  }

 private:
  PositionErrors<T> errors(const Vec3<T>& b, const Vec3<T>& v, long j) const {
    return discrete_position_errors(b, v, ref_[j].b, ref_[j + 1].b, ref_[j + 2].b, dt_);
  }

  Vec3<T> applied(const Vec3<T>& phi, const T& f, const Mat3<T>& R) const {
    return pb_.options.coupling == Coupling::underactuated ? Vec3<T>(f * R.col(2)) : phi;
  }

  /// The scheme's own position law (and the desired attitude it implies) at (b, v), step j.
  ForceAt<T> law_at(long j, const Vec3<T>& b, const Vec3<T>& v, ControllerMemory<T>& mem) const {
    if constexpr (std::is_same_v<T, double>) {
      if (mem.reuse)
        for (const ForceAt<T>& m : mem.memo)
          if (m.step == j && (m.b.array() == b.array()).all() && (m.v.array() == v.array()).all()) return m;
    }
    ForceAt<T> out;
    out.step = j;
    out.b = b;
    out.v = v;
    if (scheme_ == Scheme::discrete) {
      out.pos = discrete_position_law(dg_, plant_, errors(b, v, j), v, dt_);
      out.phi = out.pos.phi;
      out.ok = out.pos.status == LawStatus::ok;
      if (!out.ok) out.error = "position law (37) singular: b_err = 0 with v_err != 0";
    } else {
      const Vec3<T> be = b - ref_[j].b.template cast<T>();
      const Vec3<T> ve = v - ref_[j].v.template cast<T>();
      const ContinuousPositionOut<T> o =
          continuous_position_law(cg_, plant_, be, ve, Vec3<T>(ref_[j].a.template cast<T>()));
      out.phi = o.phi;
      out.ok = o.status == LawStatus::ok;
      if (!out.ok) out.error = "continuous position law (91) singular: b_err = 0 with v_err != 0";
    }
    if (out.ok) {
      const DesiredAttitude<T> d = desired_attitude(out.phi, pb_.options.heading);
      out.ok = d.ok;
      out.Rd = d.Rd;
      if (!d.ok) out.error = "desired attitude undefined (|phi| = 0 or b3d parallel to heading)";
    }
    if constexpr (std::is_same_v<T, double>) {
      if (mem.reuse) {
        mem.memo[mem.next] = out;
        mem.next = (mem.next + 1) % 3;
      }
    }
    return out;
  }

  /// One- and two-step prediction of the desired attitude (spec §5): R_d,k+1, R_d,k+2.
  const char* predict(long k, const RigidBodyState<T>& x, const Mat3<T>& F, const Vec3<T>& applied0,
                      ControllerMemory<T>& mem, Mat3<T>& Rd1, Mat3<T>& Rd2, Mat3<T>& R1) const {
    R1 = x.R * F;
    Vec3<T> b1, v1, b2, v2;
    const Vec3<T> zero = Vec3<T>::Zero();
    translational_step(plant_, dt_, x.b, x.v, applied0, zero, b1, v1);
    const ForceAt<T> s1 = law_at(k + 1, b1, v1, mem);
    if (!s1.ok) return "law undefined at the predicted step k+1 (singular position law or desired attitude)";
    const T f1 = thrust_magnitude(s1.phi, R1, pb_.options.thrust);
    translational_step(plant_, dt_, b1, v1, applied(s1.phi, f1, R1), zero, b2, v2);
    const ForceAt<T> s2 = law_at(k + 2, b2, v2, mem);
    if (!s2.ok) return "law undefined at the predicted step k+2 (singular position law or desired attitude)";
    Rd1 = s1.Rd;
    Rd2 = s2.Rd;
    return nullptr;
  }

  const char* control_discrete(long k, const RigidBodyState<T>& x, ControllerMemory<T>& mem,
                               StepRecord<T>& row, Vec3<T>& applied_force, const Mat3<T>& F,
                               const ForceAt<T>& s0) const {
    const DesiredAttitude<T> d0{s0.Rd, true};
    row.phi = s0.phi;
    row.f = thrust_magnitude(s0.phi, x.R, pb_.options.thrust);
    applied_force = applied(s0.phi, row.f, x.R);
    AttitudeLawInput<T> in;
    in.Q = d0.Rd.transpose() * x.R;
    in.F = F;
    in.Omega = x.Omega;
    if (pb_.options.desired_attitude == DesiredAttitudeMode::predictive) {
      Mat3<T> Rd1, Rd2, R1;
      if (const char* err = predict(k, x, F, applied_force, mem, Rd1, Rd2, R1)) return err;
      in.Omegad = so3_log(Mat3<T>(d0.Rd.transpose() * Rd1)) / dt_;
      in.Omegad_next = so3_log(Mat3<T>(Rd1.transpose() * Rd2)) / dt_;
      in.Q_next = Rd1.transpose() * R1;
    } else {
      in.Omegad = mem.has_prev ? Vec3<T>(so3_log(Mat3<T>(mem.Rd_prev.transpose() * d0.Rd)) / dt_)
                               : Vec3<T>::Zero();
      const Mat3<T> Fd = so3_exp(Vec3<T>(dt_ * in.Omegad));
      in.Omegad_next = in.Omegad;
      in.Q_next = Fd.transpose() * in.Q * F;  // eq (17)
      mem.has_prev = true;
      mem.Rd_prev = d0.Rd;
    }
    const DiscreteAttitudeOut<T> att = discrete_attitude_law(dg_, plant_.J, in, dt_);
    row.tau = att.tau;
    row.Rd = d0.Rd;
    row.Omegad = in.Omegad;
    row.omega = att.omega;
    row.psi = att.psi;
    row.Phi = att.Phi;
    row.V_psi = att.V_psi;
    row.V_morse = att.V_morse;
    row.att_err = attitude_error_angle(in.Q);
    return nullptr;
  }

  const char* control_continuous(long k, const RigidBodyState<T>& x, ControllerMemory<T>& mem,
                                 StepRecord<T>& row, Vec3<T>& applied_force, const Mat3<T>& F,
                                 const ForceAt<T>& s0) const {
    const Vec3<T> phi0 = s0.phi;
    const DesiredAttitude<T> d0{s0.Rd, true};
    row.phi = phi0;
    row.f = thrust_magnitude(phi0, x.R, pb_.options.thrust);
    applied_force = applied(phi0, row.f, x.R);
    Vec3<T> Omegad, Omegad_dot;
    if (pb_.options.desired_rates == DesiredRates::predictive) {
      Mat3<T> Rd1, Rd2, R1;
      if (const char* err = predict(k, x, F, applied_force, mem, Rd1, Rd2, R1)) return err;
      Omegad = so3_log(Mat3<T>(d0.Rd.transpose() * Rd1)) / dt_;
      const Vec3<T> Omegad1 = so3_log(Mat3<T>(Rd1.transpose() * Rd2)) / dt_;
      Omegad_dot = (Omegad1 - Omegad) / dt_;
    } else {
      if (mem.has_prev) {
        Omegad = so3_log(Mat3<T>(mem.Rd_prev.transpose() * d0.Rd)) / dt_;
        Omegad_dot = (Omegad - mem.Omegad_prev) / dt_;
      } else {
        Omegad.setZero();
        Omegad_dot.setZero();
      }
      mem.has_prev = true;
      mem.Rd_prev = d0.Rd;
      mem.Omegad_prev = Omegad;
    }
    const Mat3<T> Q = d0.Rd.transpose() * x.R;
    const ContinuousAttitudeOut<T> att = continuous_attitude_law(
        cg_, plant_.J, Q, x.Omega, Omegad, Omegad_dot, pb_.options.continuous_torque);
    if (att.status != LawStatus::ok)
      return "continuous attitude law (90) singular: s_K = 0 with ds_K/dt != 0";
    row.tau = att.tau;
    row.Rd = d0.Rd;
    row.Omegad = Omegad;
    row.omega = att.omega;
    row.psi = att.Psi;
    row.Phi = T(0);
    row.V_psi = att.V_psi;
    row.V_morse = att.V_morse;
    row.att_err = attitude_error_angle(Q);
    return nullptr;
  }

  const Problem& pb_;
  Scheme scheme_;
  const PlantT<T>& plant_;
  const DiscreteGainsT<T>& dg_;
  const ContinuousGainsT<T>& cg_;
  const std::vector<ReferenceSample>& ref_;
  T dt_;
};

/// Runs the closed loop from x0 for pb.steps() steps. `ws` must have been prepared for pb.
/// Rows 0..result.rows−1 of ws.rows are valid; row k holds the state at step k and the
/// inputs applied over [t_k, t_{k+1}) (the last row: what the law commands at t_N).
/// `reuse_predictions` (default) lets a step reuse the law evaluations its predecessor
/// made for it when the state matches bit for bit; false recomputes all (same result).
template <class T>
RolloutResult rollout(const Problem& pb, Scheme scheme, const PlantT<T>& plant,
                      const DiscreteGainsT<T>& dg, const ContinuousGainsT<T>& cg,
                      const RigidBodyState<T>& x0, RolloutWorkspace<T>& ws,
                      bool reuse_predictions = true) {
  RolloutResult res;
  const long N = ws.steps;
  const T dt = T(pb.scenario.dt);
  const Mat3<T> J_inv = plant.J.inverse();
  const ClosedLoop<T> loop(pb, scheme, plant, dg, cg, ws.ref);
  ControllerMemory<T> mem;
  mem.reuse = reuse_predictions;
  RigidBodyState<T> x = x0;
  for (long k = 0; k <= N; ++k) {
    StepRecord<T>& row = ws.rows[k];
    begin_row(row, k, k * pb.scenario.dt, x, ws.ref[k]);
    Vec3<T> applied_force;
    Mat3<T> F;
    if (const char* err = loop.control(k, x, mem, row, applied_force, F)) {
      res.status = RolloutStatus::singular;
      res.step = k;
      res.message = err;
      res.rows = k;
      return res;
    }
    if (!detail::all_finite(row.tau) || !detail::all_finite(applied_force)) {
      res.status = RolloutStatus::diverged;
      res.step = k;
      res.message = "control input is not finite";
      res.rows = k;
      return res;
    }
    if (k == N) break;
    const double t = row.t;
    const Vec3<T> fd = pb.disturbance.force.at(t, k).cast<T>();
    const Vec3<T> td = pb.disturbance.torque.at(t, k).cast<T>();
    x = lgvi_step(plant, J_inv, dt, x, F, applied_force, row.tau, fd, td);
    if (!state_within_bounds(pb, x, ws.ref[k + 1].b)) {
      res.status = RolloutStatus::diverged;
      res.step = k + 1;
      res.message = kLeftBounds;
      res.rows = k + 1;
      return res;
    }
  }
  res.rows = N + 1;
  return res;
}

/// Convenience: the problem's own gains and initial state, in double.
inline RolloutResult rollout(const Problem& pb, Scheme scheme, RolloutWorkspace<double>& ws,
                             bool reuse_predictions = true) {
  return rollout<double>(pb, scheme, pb.plant, pb.discrete, pb.continuous, initial_state<double>(pb),
                         ws, reuse_predictions);
}

extern template RolloutResult rollout<double>(const Problem&, Scheme, const PlantT<double>&,
                                              const DiscreteGainsT<double>&,
                                              const ContinuousGainsT<double>&,
                                              const RigidBodyState<double>&,
                                              RolloutWorkspace<double>&, bool);

}  // namespace ftstune
