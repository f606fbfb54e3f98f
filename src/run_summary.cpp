#include "src/run_summary.hpp"

#include <cmath>

namespace ftstune {

std::vector<StateRounding> state_rounding(const ClosedLoopModel<double>& m, const RolloutWorkspace<double>& ws,
                                          long rows, StateSource source) {
  std::vector<StateRounding> out(static_cast<size_t>(std::max<long>(rows, 0)));
  const Problem& pb = m.pb();
  const double dt = m.dt, g = m.plant.g, mass = m.plant.m, u = kUnitRoundoff;
  const FloorConstants fc = floor_constants(m.discrete.P, m.plant.J);
  const Vec3d e3(0, 0, 1);
  for (long k = 1; k < rows; ++k) {
    const StepRecord<double>& r0 = ws.rows[k - 1];
    const StepRecord<double>& r1 = ws.rows[k];
    StateRounding& rho = out[k];
    // the plant's update from row k−1 to row k
    // (the inputs the vehicle applied: its actuators may clip, lag or delay the command, src/vehicle.hpp)
    const Vec3d force = (pb.options.coupling == Coupling::underactuated ? Vec3d(r0.f_applied * r0.R.col(2)) : r0.phi) +
                        pb.disturbance.force.at(r0.t, k - 1);
    const Vec3d torque = r0.tau_applied + pb.disturbance.torque.at(r0.t, k - 1);
    rho = source == StateSource::lgvi
              ? lgvi_update_rounding(dt, g, mass, fc, r0.v, r0.Omega, force, torque, r1.b, r1.v, r1.Omega)
              : representation_rounding(r1.b, r1.v, r1.Omega);
    // the law's share: its force and torque at k−1 against their exact values
    if (m.scheme == Scheme::discrete) {
      const PositionErrors<double> e =
          discrete_position_errors(r0.b, r0.v, ws.ref[k - 1].b, ws.ref[k].b, ws.ref[k + 1].b, dt);
      const Vec3d v_err_next = r0.v + dt * g * e3 - e.vd_next - dt * r0.phi / mass;  // (47) solved for ṽ_{k+1}
      rho.v += discrete_position_law_rounding(dt, g, mass, r0.v, e.vd_next, v_err_next, r0.l, e.b_err_next, r0.phi);
      // k_l z_K(Q_k) = ψ_k − ω_k and Ω_d,k of row k are the law's Q_{k+1} terms at k−1 (predictive)
      rho.Omega += discrete_attitude_law_rounding(r0.Phi * r0.psi, r1.psi - r1.omega, r1.Omegad, r1.Omega, r0.Omega,
                                                  dt * r0.tau, fc);
    } else {
      rho.v += 8 * u * dt * (abs_sum(r0.phi) / mass + g);
      rho.Omega += u * fc.J_inv * (8 * dt * abs_sum(r0.tau) + 6 * fc.J * abs_sum(r0.Omega));
    }
  }
  return out;
}

std::vector<LyapunovFloor> noise_floors(const ClosedLoopModel<double>& m, const RolloutWorkspace<double>& ws,
                                        long rows, StateSource source) {
  const std::vector<StateRounding> rho = state_rounding(m, ws, rows, source);
  std::vector<LyapunovFloor> out(rho.size());
  const FloorConstants fc = floor_constants(m.discrete.P, m.plant.J);
  const DiscreteGains& g = m.discrete;
  const ContinuousGains& cg = m.continuous;
  const bool discrete = m.scheme == Scheme::discrete;
  const double k_att = discrete ? g.kl : cg.kr, q_att = discrete ? g.q() : cg.q();
  const Vec3d& K = discrete ? g.K : cg.K;
  const double kp = discrete ? g.kp : cg.kp;
  for (long k = 0; k < rows; ++k) {
    const StepRecord<double>& r = ws.rows[k];
    LyapunovFloor& f = out[k];
    // the discrete position scores, as record_position_scores had them (same errors, same x, d)
    const PositionErrors<double> e =
        discrete_position_errors(r.b, r.v, ws.ref[k].b, ws.ref[k + 1].b, ws.ref[k + 2].b, m.dt);
    const double x = e.b_err.dot(g.P * e.b_err);
    const PositionFloorInput in{e.b_err, e.v_err, e.b_err_next, r.v, r.l, x, pow_q(x, g.q()), g.beta, g.q(), m.dt};
    discrete_position_floors(in, rho[k], fc, f);
    // V_ct against the analytic reference: only the continuous scheme's own V uses its floor
    if (!discrete) {
      const Vec3d ba = r.b - ws.ref[k].b, va = r.v - ws.ref[k].v;
      const double xa = ba.squaredNorm(), xq = pow_q(xa, cg.q());
      Vec3d sigma = va;
      if (xa > 0) sigma += cg.kt * ba / xq;
      f.ct = continuous_translational_floor(ba, va, sigma, xq, cg.q(), cg.kt, r.V_ct, rho[k]);
    }
    // the attitude parts, with Q = R_dᵀR as the law formed it
    const Mat3d Q = r.Rd.transpose() * r.R;
    f.psi = psi_floor(r.psi, r.omega, s_K(Q, K), k_att, q_att, K.maxCoeff(), r.Omegad, r.V_psi, rho[k], fc);
    f.morse = morse_floor(Q, K, kp, r.V_morse / kp);
  }
  return out;
}

RunSummary summarize(const Problem& pb, Scheme scheme, const RolloutResult& res,
                     const RolloutWorkspace<double>& ws, double settle_tol, StateSource source) {
  RunSummary s;
  s.scheme = scheme;
  s.coupling = pb.options.coupling;
  s.dt = pb.scenario.dt;
  s.tf = pb.scenario.tf;
  s.steps = ws.steps;
  s.result = res;
  s.settle_tol = settle_tol;
  const long n = res.rows;
  // The errors at the end: at the failure's step when the run failed (its row holds the
  // state there, not the law's outputs), else at T. The attitude error needs R_d, which the
  // failing step may not have: it is the last complete row's (NaN when there is none).
  const long last_state = std::max(n, res.state_rows) - 1;
  if (last_state >= 0) s.final_position_error = (ws.rows[last_state].b - ws.rows[last_state].bd).norm();
  s.final_attitude_error = n > 0 ? ws.rows[n - 1].att_err : NAN;
  if (n == 0) return s;
  // Applied inputs: rows 0..n−2 when the run is complete (the last row's input is only
  // commanded), every valid row otherwise.
  const long applied = res.ok() ? n - 1 : n;
  s.min_thrust = applied > 0 ? ws.rows[0].f : 0.0;
  s.min_applied_thrust = applied > 0 ? ws.rows[0].f_applied : 0.0;
  for (long k = 0; k < applied; ++k) {
    const StepRecord<double>& r = ws.rows[k];
    s.max_thrust = std::max(s.max_thrust, r.f);
    s.min_thrust = std::min(s.min_thrust, r.f);
    s.max_torque = std::max(s.max_torque, r.tau.norm());
    s.max_applied_thrust = std::max(s.max_applied_thrust, r.f_applied);
    s.min_applied_thrust = std::min(s.min_applied_thrust, r.f_applied);
    s.max_applied_torque_component = std::max(s.max_applied_torque_component, r.tau_applied.cwiseAbs().maxCoeff());
    s.clipped_steps += r.clipped ? 1 : 0;
    s.rms_thrust += r.f * r.f;
    s.rms_torque += r.tau.squaredNorm();
  }
  if (applied > 0) {
    s.rms_thrust = std::sqrt(s.rms_thrust / applied);
    s.rms_torque = std::sqrt(s.rms_torque / applied);
  }
  const Vec3d e0 = ws.rows[0].b - ws.rows[0].bd;
  for (long k = 0; k < n; ++k) {
    const StepRecord<double>& r = ws.rows[k];
    const double e = (r.b - r.bd).norm();
    if (e0.norm() > 0) s.overshoot = std::max(s.overshoot, -(r.b - r.bd).dot(e0) / e0.squaredNorm());
    s.max_position_error = std::max(s.max_position_error, e);
    s.rms_position_error += e * e;
    // the angle from R e1 to b1c's part normal to R e3 (zero when R = R_d, tilted or not)
    const Vec3d b3 = r.R.col(2), h = heading_at(ws.ref[k], pb.options.heading),
                hp = h - h.dot(b3) * b3, e1 = r.R.col(0);
    const double he = std::abs(std::atan2(e1.cross(hp).dot(b3), e1.dot(hp)));
    s.heading_error_max = std::max(s.heading_error_max, he);
    s.heading_error_rms += he * he;
    s.heading_error_final = he;
  }
  s.rms_position_error = std::sqrt(s.rms_position_error / n);
  s.heading_error_rms = std::sqrt(s.heading_error_rms / n);
  const auto& r = ws.rows;
  const std::vector<LyapunovFloor> fl = noise_floors(closed_loop_model(pb, scheme), ws, n, source);
  s.total = increments(n, [&](long k) { return r[k].V(); }, [&](long k) { return floor_V(r[k], fl[k]); });
  s.pos = increments(n, [&](long k) { return r[k].V_pos; }, [&](long k) { return fl[k].pos; });
  s.att = increments(n, [&](long k) { return r[k].V_att(); }, [&](long k) { return floor_V_att(r[k], fl[k]); });
  s.l = increments(n, [&](long k) { return r[k].V_l; }, [&](long k) { return fl[k].l; });
  s.own = increments(n, [&](long k) { return r[k].V_own(scheme); },
                     [&](long k) { return floor_V_own(r[k], fl[k], scheme); });
  if (res.ok()) {
    const long first = position_settled_from(ws, n, settle_tol);
    if (first >= 0) s.settling_time = ws.rows[first].t;
  }
  return s;
}

}  // namespace ftstune
