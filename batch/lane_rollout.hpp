#pragma once
// The closed loop of rollout() (src/rollout.hpp, src/closed_loop.hpp) for a lane type B: W
// rollouts of the discrete scheme in lock-step, one per lane, running the core's laws, SO(3)
// maps and plant instantiated with B. Each step does what the scalar step does, in the same
// order (position law (47) → R_d,k, thrust, one- and two-step prediction → Ω_d,k, Ω_d,k+1,
// attitude law (80), the checks, the plant (15)); a lane that fails stops with the status,
// step and rows the scalar rollout reports for it, its state is frozen and the other lanes go
// on. The loop ends when no lane runs. Supported: what batch_supported() accepts (no sensor
// noise, no actuator model); the rest is refused before the loop. Allocates nothing.

#include <array>
#include <cstdint>
#include <type_traits>

#include "batch/lane_end.hpp"
#include "src/closed_loop.hpp"
#include "src/rollout.hpp"

namespace ftstune::batch {

template <class B>
struct LaneOutcome {
  static constexpr int W = lane_traits<B>::lanes;
  mask_t<B> active = mask_t<B>(true);
  std::array<LaneEnd, W> end{};

  /// Lanes of m still running stop: the scalar's RolloutResult{code, prefix msg, step, rows, state_rows}.
  template <class Msg>
  void stop(const mask_t<B>& m, StatusCode code, const char* prefix, const Msg& msg, long step, long rows,
            long state_rows, const char* suffix = "") {
    const mask_t<B> now = m && active;
    if (none(now)) return;
    const std::uint32_t bits = now.bits();
    for (int i = 0; i < W; ++i)
      if ((bits >> i) & 1u) {
        const char* text;
        if constexpr (std::is_convertible_v<const Msg&, const char*>) text = msg;
        else text = msg[i];
        end[i] = LaneEnd{true, code, prefix, text, suffix, step, rows, state_rows, -1};
      }
    active = active && !m;
  }
};

/// The position law and desired attitude at step j and (b, v), per lane.
template <class B>
struct LaneForceAt {
  long step = -1;
  Vec3<B> b, v, phi;
  Mat3<B> Rd;
  DiscretePositionOut<B> pos;
  law_status_t<B> status;  // the position law's failure, else the desired attitude's
};

/// The discrete scheme's controller for lanes: ClosedLoop<T>::control for Scheme::discrete.
template <class B>
class LaneController {
 public:
  LaneController(const ClosedLoopModel<B>& m, const std::vector<ReferenceSample>& ref, bool reuse)
      : m_(m), pb_(m.pb()), ref_(ref), reuse_(reuse) {
    carry_.enabled = reuse;
  }

  mask_t<B> active = mask_t<B>(true);  // lanes still running (memo entries must match on them)

  /// The law at step k (row, force, F); `st` gets each lane's first failure, with `prefix`
  /// naming where (nullptr: the law at k itself).
  void control(long k, const RigidBodyState<B>& x, StepRecord<B>& row, Vec3<B>& force, Mat3<B>& F, Mat3<B>& R1,
               law_status_t<B>& st, std::array<const char*, lane_traits<B>::lanes>& prefix) {
    pinned_ = 0;
    const B dt = m_.dt;
    F = so3_exp(dt * x.Omega);
    R1 = x.R * F;  // R_{k+1} of (15), which the prediction needs too
    const LaneForceAt<B>& s0 = law_at(k, x.b, x.v);
    const DiscretePositionOut<B>& pd = s0.pos;
    add(st, prefix, pd.status, "");
    if (all(st.failed || !active)) return;
    row.V_pos = pd.V_pos;  // (35), the law's own: the same expression
    const mask_t<B> pd_ok = ok_mask(pd.status);
    row.l = where(pd_ok, pd.l, Vec3<B>(Vec3<B>::Zero()));
    row.V_l = where(pd_ok, pd.V_l, B(0));
    row.V_ct = m_.records_V_ct() ? detail::continuous_translational_V(m_.continuous, Vec3<B>(x.b - ref_[k].b.template cast<B>()),
                                                                      Vec3<B>(x.v - ref_[k].v.template cast<B>()))
                                 : B(0);
    add(st, prefix, s0.status, "");
    if (all(st.failed || !active)) return;
    row.phi = s0.phi;
    row.f = thrust_magnitude(s0.phi, x.R, pb_.options.thrust);
    force = applied(s0.phi, row.f, x.R);
    AttitudeLawInput<B> in;
    const Mat3<B>* Rd1 = nullptr;  // R_d,k+1, R_d,k+2 of the prediction (memo entries, valid this step)
    const Mat3<B>* Rd2 = nullptr;
    in.Q = s0.Rd.transpose() * x.R;
    in.F = F;
    in.Omega = x.Omega;
    if (pb_.options.desired_attitude == DesiredAttitudeMode::predictive) {
      Vec3<B> b1, v1, b2, v2;
      const Vec3<B> zero = Vec3<B>::Zero();
      translational_step(m_.plant, dt, x.b, x.v, force, zero, b1, v1);
      const LaneForceAt<B>& s1 = law_at(k + 1, b1, v1);
      add(st, prefix, s1.status, "at the predicted step k+1: ");
      if (all(st.failed || !active)) return;
      const B f1 = thrust_magnitude(s1.phi, R1, pb_.options.thrust);
      translational_step(m_.plant, dt, b1, v1, applied(s1.phi, f1, R1), zero, b2, v2);
      const LaneForceAt<B>& s2 = law_at(k + 2, b2, v2);
      add(st, prefix, s2.status, "at the predicted step k+2: ");
      if (all(st.failed || !active)) return;
      in.Omegad = carry_.desired_rate(s0.Rd, s1.Rd, dt, active);
      in.Omegad_next = so3_log(s1.Rd.transpose() * s2.Rd) / dt;
      in.Q_next = s1.Rd.transpose() * R1;
      carry_.offer_z(in, active);
      Rd1 = &s1.Rd;
      Rd2 = &s2.Rd;
    } else {
      in.Omegad = has_prev_ ? Vec3<B>(so3_log(Rd_prev_.transpose() * s0.Rd) / dt) : Vec3<B>(Vec3<B>::Zero());
      const Mat3<B> Fd = so3_exp(dt * in.Omegad);
      in.Omegad_next = in.Omegad;
      in.Q_next = Fd.transpose() * in.Q * F;  // eq (17)
      has_prev_ = true;
      Rd_prev_ = s0.Rd;
    }
    const DiscreteAttitudeOut<B> att = discrete_attitude_law(m_.discrete, m_.plant.J, in, dt);
    add(st, prefix, att.status, "");
    if (Rd1) carry_.keep(in, att, *Rd1, *Rd2);
    row.tau = att.tau;
    row.Rd = s0.Rd;
    row.Omegad = in.Omegad;
    row.omega = att.omega;
    row.psi = att.psi;
    row.Phi = att.Phi;
    row.V_psi = att.V_psi;
    row.V_morse = att.V_morse;
    row.att_err = attitude_error_angle(in.Q);
  }

 private:
  static constexpr int kSlots = 4;

  /// Lanes failing in `s` and not before get its message, prefixed.
  static void add(law_status_t<B>& st, std::array<const char*, lane_traits<B>::lanes>& prefix,
                  const law_status_t<B>& s, const char* where_) {
    const mask_t<B> fresh = s.failed && !st.failed;
    if (none(fresh)) return;
    const std::uint32_t bits = fresh.bits();
    for (int i = 0; i < lane_traits<B>::lanes; ++i)
      if ((bits >> i) & 1u) {
        st.code[i] = s.code[i];
        st.msg[i] = s.msg[i];
        prefix[i] = where_;
      }
    st.failed = st.failed || s.failed;
  }

  PositionErrors<B> errors(const Vec3<B>& b, const Vec3<B>& v, long j) const {
    return discrete_position_errors(b, v, ref_[j].b, ref_[j + 1].b, ref_[j + 2].b, m_.dt);
  }
  Vec3<B> applied(const Vec3<B>& phi, const B& f, const Mat3<B>& R) const {
    return pb_.options.coupling == Coupling::underactuated ? Vec3<B>(f * R.col(2)) : phi;
  }

  /// The law at (j, b, v): a slot of this step's memo. An entry serves when every running lane
  /// matches bit for bit (the same inputs give the same bits, as in the scalar memo).
  const LaneForceAt<B>& law_at(long j, const Vec3<B>& b, const Vec3<B>& v) {
    if (reuse_)
      for (int i = 0; i < kSlots; ++i) {
        const LaneForceAt<B>& s = memo_[i];
        if (s.step == j && all(!active || (all_equal(s.b, b) && all_equal(s.v, v)))) {
          pinned_ |= 1u << i;
          return s;
        }
      }
    int slot = next_;
    for (int n = 0; n < kSlots && ((pinned_ >> slot) & 1u); ++n) slot = (slot + 1) % kSlots;
    next_ = (slot + 1) % kSlots;
    pinned_ |= 1u << slot;
    LaneForceAt<B>& out = memo_[slot];
    out.step = j;
    out.b = b;
    out.v = v;
    out.pos = discrete_position_law(m_.discrete, m_.plant, errors(b, v, j), v, m_.dt);
    out.phi = out.pos.phi;
    out.status = out.pos.status;
    const mask_t<B> ok = ok_mask(out.status);
    if (any(ok)) {
      const DesiredAttitude<B> d = desired_attitude(out.phi, pb_.options.heading);
      for (int i = 0; i < lane_traits<B>::lanes; ++i)
        if (!lane_bit(out.status.failed, i) && lane_bit(d.status.failed, i)) {
          out.status.code[i] = d.status.code[i];
          out.status.msg[i] = d.status.msg[i];
        }
      out.status.failed = out.status.failed || d.status.failed;
      out.Rd = d.Rd;
    }
    return out;
  }

  static bool lane_bit(const mask_t<B>& m, int i) { return (m.bits() >> i) & 1u; }
  static mask_t<B> all_equal(const Vec3<B>& a, const Vec3<B>& b) {
    return a(0) == b(0) && a(1) == b(1) && a(2) == b(2);
  }

  const ClosedLoopModel<B>& m_;
  const Problem& pb_;
  const std::vector<ReferenceSample>& ref_;
  bool reuse_;
  LaneForceAt<B> memo_[kSlots];
  int next_ = 0;
  unsigned pinned_ = 0;
  bool has_prev_ = false;
  Mat3<B> Rd_prev_ = Mat3<B>::Identity();
  AttitudeCarry<B> carry_;
};

/// Lane-wise choice of a state.
template <class B>
RigidBodyState<B> where_state(const mask_t<B>& m, const RigidBodyState<B>& a, const RigidBodyState<B>& b) {
  if (all(m)) return a;
  return {where(m, a.b, b.b), where(m, a.v, b.v), where(m, a.R, b.R), where(m, a.Omega, b.Omega)};
}

/// state_within_bounds() per lane.
template <class B>
mask_t<B> lanes_within_bounds(const Problem& pb, const RigidBodyState<B>& x, const Vec3d& bd) {
  const Vec3<B> b_err = x.b - bd.template cast<B>();
  const double pmax = pb.options.max_position_error, wmax = pb.options.max_angular_velocity;
  return finite_mask(x.b) && finite_mask(x.v) && finite_mask(x.R) && finite_mask(x.Omega) &&
         !(b_err.squaredNorm() > B(pmax * pmax)) && !(x.Omega.squaredNorm() > B(wmax * wmax));
}

/// Each lane's disturbances (force, torque), all set; `force_any` / `torque_any`: some lane's
/// is not kind none (else the channel is zero on every lane, without a call per lane).
template <class B>
struct LaneDisturbances {
  std::array<const Disturbances*, lane_traits<B>::lanes> lane{};
  bool force_any = true, torque_any = true;
};

/// The disturbance (force or torque) at (t, k) per lane (no table: the problem's own).
template <class B>
Vec3<B> lane_disturbance(const Problem& pb, const LaneDisturbances<B>* lanes, bool force, double t, long k) {
  if (!lanes) return (force ? pb.disturbance.force : pb.disturbance.torque).at(t, k).template cast<B>();
  if (!(force ? lanes->force_any : lanes->torque_any)) return Vec3<B>::Zero();
  Vec3<B> out;
  for (int l = 0; l < lane_traits<B>::lanes; ++l) {
    const Disturbances& d = *lanes->lane[static_cast<size_t>(l)];
    const Vec3d v = (force ? d.force : d.torque).at(t, k);
    for (int i = 0; i < 3; ++i) out(i).set_lane(l, v(i));
  }
  return out;
}

/// W rollouts from x0 (one per lane) with the model's per-lane plant, vehicle and gains and,
/// when `disturbances` is given, each lane's own disturbances; rows in ws (lane i of every
/// entry). Lane i ends as out.end[i] says.
template <class B>
void lane_rollout(const ClosedLoopModel<B>& model, const RigidBodyState<B>& x0, RolloutWorkspace<B>& ws,
                  bool reuse, LaneOutcome<B>& out, const LaneDisturbances<B>* disturbances = nullptr) {
  using M = mask_t<B>;
  constexpr int W = lane_traits<B>::lanes;
  const Problem& pb = model.pb();
  ws.require_fits(pb);
  out = LaneOutcome<B>{};
  const long N = model.steps;
  if (ws.reference_non_finite >= 0) {
    out.stop(M(true), StatusCode::non_finite, "", "", 0, 0, 0);
    for (LaneEnd& e : out.end) e.reference_step = ws.reference_non_finite;
    return;
  }
  LaneController<B> loop(model, ws.ref, reuse);
  RigidBodyState<B> x = x0;
  begin_row(ws.rows[0], 0, 0.0, x, ws.ref[0]);
  out.stop(!lanes_within_bounds(pb, x, ws.ref[0].b), StatusCode::diverged, "initial state: ", kLeftBounds, 0, 0, 1);
  if (none(out.active)) return;
  for (long k = 0; k <= N; ++k) {
    StepRecord<B>& row = ws.rows[k];
    begin_row(row, k, k * pb.scenario.dt, x, ws.ref[k]);
    Vec3<B> force;
    Mat3<B> F, R1;
    law_status_t<B> st;
    std::array<const char*, W> prefix{};
    loop.active = out.active;
    loop.control(k, x, row, force, F, R1, st, prefix);
    if (any(st.failed && out.active)) {
      const std::uint32_t bits = (st.failed && out.active).bits();
      for (int i = 0; i < W; ++i)
        if ((bits >> i) & 1u) out.end[i] = LaneEnd{true, st.code[i], prefix[i], st.msg[i], "", k, k, k + 1, -1};
      out.active = out.active && !st.failed;
      if (none(out.active)) return;
    }
    row.f_applied = row.f;
    row.tau_applied = row.tau;
    row.clipped = false;
    out.stop(!(finite_mask(row.tau) && finite_mask(force)), StatusCode::diverged, "", "control input is not finite", k,
             k, k + 1);
    // StepRecord::first_non_finite per lane, in its order
    {
      using std::isfinite;
      const B* vals[] = {&row.f, &row.V_pos, &row.V_l, &row.V_psi, &row.V_morse, &row.V_ct, &row.att_err};
      const char* names[] = {"the thrust f", "V_pos (35)", "V_l (46)", "the psi part of V_att (66)",
                             "the Morse part of V_att (66)", "V_ct, the continuous scheme's translational V",
                             "the attitude error angle (96)"};
      for (int q = 0; q < 7; ++q)
        out.stop(!isfinite(*vals[q]), StatusCode::non_finite, "", names[q], k, k, k + 1, " is not finite (overflow)");
    }
    if (none(out.active)) return;
    if (k == N) break;
    const double t = row.t;
    const Vec3<B> fd = lane_disturbance<B>(pb, disturbances, true, t, k);
    const Vec3<B> td = lane_disturbance<B>(pb, disturbances, false, t, k);
    const RigidBodyState<B> x_next = lgvi_step(model.vehicle, model.J_inv, model.dt, x, F, R1, force, row.tau_applied, fd, td);
    // lanes leaving the bounds keep x_{k+1} (row k+1 holds it, as in the scalar rollout)
    const M advance = out.active;
    out.stop(!lanes_within_bounds(pb, x_next, ws.ref[k + 1].b), StatusCode::diverged, "", kLeftBounds, k + 1, k + 1,
             k + 2);
    x = where_state(advance, x_next, x);
    if (none(out.active)) {
      begin_row(ws.rows[k + 1], k + 1, (k + 1) * pb.scenario.dt, x, ws.ref[k + 1]);
      return;
    }
  }
  const std::uint32_t bits = out.active.bits();
  for (int i = 0; i < W; ++i)
    if ((bits >> i) & 1u) out.end[i] = LaneEnd{false, StatusCode::ok, "", "", "", -1, N + 1, N + 1, -1};
}

}  // namespace ftstune::batch
