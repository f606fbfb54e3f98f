#pragma once
// Closed-loop rollout on the discrete plant (15): a model (problem, scheme, plant, gains),
// an initial state and a prepared workspace in; the workspace's rows (every step's state,
// reference, errors, inputs and Lyapunov values) and a status out. The loop allocates
// nothing.

#include "src/closed_loop.hpp"
#include "src/numeric.hpp"
#include "src/plant.hpp"
#include "src/problem.hpp"
#include "src/step_record.hpp"

namespace ftstune {

/// Initial state from the problem's scenario, cast to T.
template <class T>
RigidBodyState<T> initial_state(const Problem& pb) {
  return {pb.scenario.b0.cast<T>(), pb.scenario.v0.cast<T>(), pb.scenario.R0.cast<T>(),
          pb.scenario.Omega0.cast<T>()};
}

/// False when the state is not finite or has left the problem's bounds
/// (options.max_position_error from the reference bd, options.max_angular_velocity).
template <class T>
bool state_within_bounds(const Problem& pb, const RigidBodyState<T>& x, const Vec3d& bd) {
  const Vec3<T> b_err = x.b - bd.template cast<T>();
  const double pmax = pb.options.max_position_error, wmax = pb.options.max_angular_velocity;
  return all_finite(x.b) && all_finite(x.v) && all_finite(x.R) && all_finite(x.Omega) &&
         !(b_err.squaredNorm() > T(pmax * pmax)) && !(x.Omega.squaredNorm() > T(wmax * wmax));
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

/// Runs the closed loop from x0 for model.steps steps; throws std::logic_error unless `ws`
/// was prepared for the model's problem. Rows 0..result.rows−1 of ws.rows are valid; row k
/// holds the state at step k and the inputs applied over [t_k, t_{k+1}) (the last row: what
/// the law commands at t_N). On a failure at step k (k < steps + 1), row k still holds the
/// state and reference at step k (begin_row), so the errors at the failure are known. `reuse_predictions` (default) lets a step reuse the law
/// evaluations its predecessor made for it when the state matches bit for bit; false
/// recomputes all (same result).
template <class T>
RolloutResult rollout(const ClosedLoopModel<T>& model, const RigidBodyState<T>& x0, RolloutWorkspace<T>& ws,
                      bool reuse_predictions = true) {
  const Problem& pb = model.pb();
  ws.require_fits(pb);
  RolloutResult res;
  const long N = model.steps;
  if (ws.reference_non_finite >= 0)
    return RolloutResult::failed(StatusCode::non_finite,
                                 "the reference b_d(t) or its derivatives overflow at step " +
                                     std::to_string(ws.reference_non_finite) + " (trajectory parameters too large)",
                                 0, 0, false);
  const ClosedLoop<T> loop(model, ws.ref);
  ControllerMemory<T> mem;
  mem.reuse = reuse_predictions;
  mem.carry.enabled = reuse_predictions;
  RigidBodyState<T> x = x0;  // the true state
  if (!state_within_bounds(pb, x, ws.ref[0].b)) {
    begin_row(ws.rows[0], 0, 0.0, x, ws.ref[0]);
    return RolloutResult::failed(StatusCode::diverged, std::string("initial state: ") + kLeftBounds, 0, 0);
  }
  // the vehicle's actuators and the sensors: off by default, and then the loop below applies
  // the law's own force and torque to the true state it read, bit for bit as without them
  const bool sensing = pb.sensor.enabled(), actuating = pb.vehicle.actuators.any();
  const bool fully_actuated = pb.options.coupling == Coupling::fully_actuated;
  Command<T> trim;
  trim.f = model.vehicle.m * model.vehicle.g;  // the vehicle hovered before t = 0
  trim.phi = Vec3<T>(T(0), T(0), trim.f);
  ActuatorChain<T> actuators(pb.vehicle.actuators, trim, pb.scenario.dt, ws.delay_line);
  for (long k = 0; k <= N; ++k) {
    StepRecord<T>& row = ws.rows[k];
    begin_row(row, k, k * pb.scenario.dt, x, ws.ref[k]);
    Vec3<T> force;  // what the law believes the plant receives: f R e3 (or φ)
    Mat3<T> F;      // exp(Δt Ω_k^) of the state the law read
    Mat3<T> R1;     // R_k F, R_{k+1} of (15)
    if (sensing) {
      const RigidBodyState<T> xm = pb.sensor.measure<T>(x, k);
      if (Status st = loop.control(k, xm, mem, row, force, F, R1); !st.ok()) return {std::move(st), k, k, k + 1};
      loop.rescore(k, x, row);  // V on the true state
      F = so3_exp(model.dt * x.Omega);
      R1 = x.R * F;
    } else if (Status st = loop.control(k, x, mem, row, force, F, R1); !st.ok()) {
      return {std::move(st), k, k, k + 1};
    }
    row.f_applied = row.f;
    row.tau_applied = row.tau;
    row.clipped = false;
    if (!all_finite(row.tau) || !all_finite(force))
      return RolloutResult::failed(StatusCode::diverged, "control input is not finite", k, k);
    if (const char* what = row.first_non_finite())
      return RolloutResult::failed(StatusCode::non_finite, std::string(what) + " is not finite (overflow)", k, k);
    if (k == N) break;
    if (actuating || sensing) {
      const Command<T> cmd{row.f, row.tau, row.phi};
      const AppliedInput<T> in = actuating ? actuators.apply(k, cmd, fully_actuated) : AppliedInput<T>{cmd, cmd, cmd, false};
      row.f_applied = in.mean.f;
      row.tau_applied = in.mean.tau;
      row.clipped = in.clipped;
      force = fully_actuated ? in.mean.phi : Vec3<T>(in.mean.f * x.R.col(2));  // along the true thrust axis
    }
    const double t = row.t;
    const Vec3<T> fd = pb.disturbance.force.at(t, k).cast<T>();
    const Vec3<T> td = pb.disturbance.torque.at(t, k).cast<T>();
    x = lgvi_step(model.vehicle, model.J_inv, model.dt, x, F, R1, force, row.tau_applied, fd, td);
    if (!state_within_bounds(pb, x, ws.ref[k + 1].b)) {
      begin_row(ws.rows[k + 1], k + 1, (k + 1) * pb.scenario.dt, x, ws.ref[k + 1]);
      return RolloutResult::failed(StatusCode::diverged, kLeftBounds, k + 1, k + 1);
    }
  }
  res.rows = res.state_rows = N + 1;
  return res;
}

/// Convenience: the problem's own gains and initial state, in double.
inline RolloutResult rollout(const Problem& pb, Scheme scheme, RolloutWorkspace<double>& ws,
                             bool reuse_predictions = true) {
  return rollout<double>(closed_loop_model(pb, scheme), initial_state<double>(pb), ws, reuse_predictions);
}

extern template RolloutResult rollout<double>(const ClosedLoopModel<double>&, const RigidBodyState<double>&,
                                              RolloutWorkspace<double>&, bool);

}  // namespace ftstune
