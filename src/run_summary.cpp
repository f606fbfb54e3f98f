#include "src/run_summary.hpp"

#include <cmath>

namespace ftstune {

RunSummary summarize(const Problem& pb, Scheme scheme, const RolloutResult& res,
                     const RolloutWorkspace<double>& ws, double settle_tol) {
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
  }
  const auto& r = ws.rows;
  s.total = increments(n, [&](long k) { return r[k].V(); });
  s.pos = increments(n, [&](long k) { return r[k].V_pos; });
  s.att = increments(n, [&](long k) { return r[k].V_att(); });
  s.l = increments(n, [&](long k) { return r[k].V_l; });
  if (scheme == Scheme::discrete)
    s.own = increments(n, [&](long k) { return r[k].V_l + r[k].V_att(); });
  else
    s.own = increments(n, [&](long k) { return r[k].V_ct + r[k].V_att(); });
  if (res.ok()) {
    const long first = position_settled_from(ws, n, settle_tol);
    if (first >= 0) s.settling_time = ws.rows[first].t;
  }
  return s;
}

}  // namespace ftstune
