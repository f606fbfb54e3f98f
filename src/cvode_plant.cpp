// The closed loops on the CVODE plant (see cvode_plant.hpp): the sampled loop (the closed
// loop's own step, src/step_kernel.hpp, with CVODE as its plant), the continuous mode (the
// law inside the right-hand side, src/cvode_continuous.hpp) and the open loop of the tests.
// The solver itself: src/cvode_solver.hpp.

#include "src/cvode_plant.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "src/cvode_continuous.hpp"
#include "src/cvode_solver.hpp"
#include "src/errors.hpp"

namespace ftstune {

using namespace cvode_detail;

namespace {

// ---- the closed loops -----------------------------------------------------------------

struct LoopData {
  const Problem* pb = nullptr;
  const Plant* vehicle = nullptr;  // the rigid body integrated
  CvodeMode mode = CvodeMode::sampled;
  long k = 0;              // current sample interval
  // sampled mode: what is held over [t_k, t_k+1) (the command after the actuators' delay and
  // saturation) and, with a lag, the actuator state at t_k
  AppliedInput<double> held;
  double t_k = 0;
  Mat3d R_k = Mat3d::Identity();  // the attitude at t_k (cvode.hold = "force")
  std::string error;
  // open loop
  OpenLoopInput input = nullptr;
  const void* input_ctx = nullptr;
  const Plant* plant = nullptr;
};

/// The force (inertial) and torque (body) over a sample interval at time t: the held command
/// through the lag (exact: a(t) = c + (a_k − c) e^{−(t − t_k)/τ_m}); the underactuated force
/// along the integrated thrust axis R(t) e3 (cvode.hold = "thrust"), or along R_k e3
/// ("force", the LGVI model's assumption); the fully actuated diagnostic's vector φ.
void held_input(const LoopData& d, double t, const double* y, Vec3d& force, Vec3d& torque) {
  const Problem& pb = *d.pb;
  Command<double> a = d.held.hold;
  const double tau_m = pb.vehicle.actuators.motor_tau;
  if (tau_m > 0) {
    const double e = std::exp(-(t - d.t_k) / tau_m);
    a.f = d.held.hold.f + (d.held.start.f - d.held.hold.f) * e;
    a.tau = d.held.hold.tau + (d.held.start.tau - d.held.hold.tau) * e;
    a.phi = d.held.hold.phi + (d.held.start.phi - d.held.hold.phi) * e;
  }
  torque = a.tau;
  if (pb.options.coupling == Coupling::fully_actuated) {
    force = a.phi;
  } else if (pb.cvode.hold == CvodeHold::force) {
    force = a.f * d.R_k.col(2);
  } else {
    Eigen::Vector4d q = Eigen::Map<const Eigen::Vector4d>(y + 6);
    q.normalize();
    const double w = q(0), x = q(1), yq = q(2), z = q(3);
    force = a.f * Vec3d(2 * (x * z + w * yq), 2 * (yq * z - w * x), 1 - 2 * (x * x + yq * yq));  // R(q) e3
  }
}

int loop_rhs(realtype t, N_Vector y, N_Vector ydot, void* user) {
  auto* d = static_cast<LoopData*>(user);
  try {
    const double* yy = N_VGetArrayPointer(y);
    double* yd = N_VGetArrayPointer(ydot);
    const Problem& pb = *d->pb;
    Vec3d force = Vec3d::Zero(), torque = Vec3d::Zero();  // one of the two modes sets them
    if (d->mode == CvodeMode::sampled) held_input(*d, t, yy, force, torque);
    if (d->mode == CvodeMode::continuous) {
      const ContinuousEval e = continuous_law(pb, t, state_of(yy), d->k);
      if (!e.status.ok()) {
        d->error = e.status.message();
        return -1;
      }
      force = e.applied;
      torque = e.tau;
    }
    force += pb.disturbance.force.at(t, d->k);
    torque += pb.disturbance.torque.at(t, d->k);
    rigid_body_rhs(*d->vehicle, yy, force, torque, yd);
    for (int i = 0; i < kN; ++i)
      if (!std::isfinite(yd[i])) {
        d->error = "right-hand side is not finite";
        return -1;
      }
    return 0;
  } catch (...) {
    d->error = "exception in the right-hand side";
    return -1;
  }
}

int stop_root(realtype t, N_Vector y, realtype* g, void* user) {
  auto* d = static_cast<LoopData*>(user);
  try {
    const ContinuousEval e = continuous_law(*d->pb, t, state_of(N_VGetArrayPointer(y)), d->k);
    // stop once either part has converged: past that the law's |b̃|^{−2q}-type terms make
    // the right-hand side non-Lipschitz and CVODE's steps collapse
    g[0] = e.status.ok() ? std::min(e.pos.V_ct, e.att.V_psi + e.att.V_morse) - d->pb->cvode.v_stop : 1.0;
    return 0;
  } catch (...) {
    return -1;
  }
}

int open_rhs(realtype t, N_Vector y, N_Vector ydot, void* user) {
  auto* d = static_cast<LoopData*>(user);
  try {
    Vec3d force, torque;
    const double* yy = N_VGetArrayPointer(y);
    d->input(t, state_of(yy), d->input_ctx, force, torque);
    rigid_body_rhs(*d->plant, yy, force, torque, N_VGetArrayPointer(ydot));
    return 0;
  } catch (...) {
    return -1;
  }
}

/// Fills the scoring columns of a row from the state (same functions as the discrete rollout).
void score_row(const Problem& pb, const RolloutWorkspace<double>& ws, long k, StepRecord<double>& row) {
  const PositionErrors<double> e =
      discrete_position_errors(row.b, row.v, ws.ref[k].b, ws.ref[k + 1].b, ws.ref[k + 2].b, pb.scenario.dt);
  record_position_scores(row, e, discrete_position_law(pb.discrete, pb.plant, e, row.v, pb.scenario.dt), pb.discrete.P);
}

}  // namespace

ContinuousLyapunov continuous_lyapunov(const Problem& pb, double t, const RigidBodyState<double>& x) {
  const ContinuousEval e = continuous_law(pb, t, x, std::lround(t / pb.scenario.dt));
  return {e.status, e.V, e.Vdot};
}

namespace {

/// The CVODE plant as the closed loop's plant step (fly, src/step_kernel.hpp): the input the
/// kernel holds over [t_k, t_k+1), integrated from a restart at t_k (the input is
/// discontinuous there); the state at t_{k+1} renormalised.
struct CvodeStep {
  Cvode& cv;
  LoopData& data;
  CvodeStats& stats;
  double dt;
  double y[kN];

  void at_state(long, const RigidBodyState<double>& x) {
    const double orth = orthogonality_error(x.R);
    stats.max_orthogonality_error = std::max(stats.max_orthogonality_error, orth);
    stats.final_orthogonality_error = orth;
  }
  bool step(long k, const RigidBodyState<double>& x, StepKernel<double>& kernel, RigidBodyState<double>& next) {
    const double t = k * dt;
    data.held = kernel.held_input(k);
    data.t_k = t;
    data.R_k = x.R;
    data.k = k;
    data.error.clear();
    if (!cv.restart(t, y)) {
      stats.message = cv.message();
      kernel.stop_solver(Status::failure(StatusCode::solver_failed, "CVODE restart failed: " + cv.message()), k, k + 1);
      return false;
    }
    ++stats.restarts;
    double t_reached = t;
    const int flag = cv.advance((k + 1) * dt, y, t_reached);
    cv.accumulate(stats);
    if (flag < 0) {
      stats.message = cv.message();
      if (!data.error.empty()) stats.message += " [" + data.error + "]";
      kernel.stop_solver(Status::failure(StatusCode::solver_failed, stats.message), k + 1, k + 1);
      return false;
    }
    stats.max_quaternion_drift = std::max(stats.max_quaternion_drift, unpack(y, next));
    pack(next, y);
    return true;
  }
};

/// The continuous mode: the continuous FTS law inside the right-hand side, sampled into ws.
RolloutResult rollout_continuous_mode(const Problem& pb, Cvode& cv, LoopData& data, RolloutWorkspace<double>& ws,
                                      CvodeStats& stats) {
  const long N = ws.steps;
  const double dt = pb.scenario.dt;
  RigidBodyState<double> x = initial_state<double>(pb);
  if (ws.reference_non_finite >= 0)
    return RolloutResult::failed(StatusCode::non_finite, reference_overflow_message(ws.reference_non_finite), 0, 0,
                                 false);
  if (!all(within_bounds(pb, x, ws.ref[0].b))) {
    begin_row(ws.rows[0], 0, 0.0, x, ws.ref[0]);
    return RolloutResult::failed(StatusCode::diverged, std::string("initial state: ") + kLeftBounds, 0, 0);
  }
  double y[kN];
  pack(x, y);
  for (long k = 0; k <= N; ++k) {
    StepRecord<double>& row = ws.rows[k];
    begin_row(row, k, k * dt, x, ws.ref[k]);
    const double orth = orthogonality_error(x.R);
    stats.max_orthogonality_error = std::max(stats.max_orthogonality_error, orth);
    stats.final_orthogonality_error = orth;
    const ContinuousEval e = continuous_law(pb, row.t, x, k);
    if (!e.status.ok()) return {e.status, k, k, k + 1};
    score_row(pb, ws, k, row);
    row.phi = e.phi;
    row.f = thrust_magnitude(e.phi, x.R, pb.options.thrust);
    record_attitude(row, e.att, e.Rd, e.Omegad, Mat3d(e.Rd.transpose() * x.R));
    row.V_ct = e.pos.V_ct;
    row.f_applied = row.f;
    row.tau_applied = row.tau;
    row.clipped = false;
    if (const char* what = row.first_non_finite())
      return RolloutResult::failed(StatusCode::non_finite, std::string(what) + " is not finite (overflow)", k, k);
    RolloutResult res;
    if (k == N || stats.converged_early) {
      res.rows = res.state_rows = k + 1;
      if (stats.converged_early)
        res.status = Status(StatusCode::ok,
                            "continuous mode: the translational or attitude V fell below cvode.v_stop; the rest of the "
                            "grid is not integrated");
      return res;
    }
    data.k = k;
    data.error.clear();
    if (!cv.restart(row.t, y)) {
      stats.message = cv.message();
      return RolloutResult::failed(StatusCode::solver_failed, "CVODE restart failed: " + cv.message(), k, k + 1, false);
    }
    ++stats.restarts;
    double t_reached = row.t;
    const int flag = cv.advance((k + 1) * dt, y, t_reached);
    cv.accumulate(stats);
    if (flag < 0) {
      stats.message = cv.message();
      if (!data.error.empty()) stats.message += " [" + data.error + "]";
      return RolloutResult::failed(StatusCode::solver_failed, stats.message, k + 1, k + 1, false);
    }
    if (flag == CV_ROOT_RETURN) {
      stats.converged_early = true;
      stats.stop_time = t_reached;
    }
    stats.max_quaternion_drift = std::max(stats.max_quaternion_drift, unpack(y, x));
    pack(x, y);
    if (!all(within_bounds(pb, x, ws.ref[k + 1].b))) {
      begin_row(ws.rows[k + 1], k + 1, (k + 1) * dt, x, ws.ref[k + 1]);
      return RolloutResult::failed(StatusCode::diverged, kLeftBounds, k + 1, k + 1);
    }
  }
  return RolloutResult{};  // not reached: the loop returns at k == N
}

}  // namespace

RolloutResult rollout_cvode(const Problem& pb, Scheme scheme, CvodeMode mode, RolloutWorkspace<double>& ws,
                            CvodeStats& stats) {
  stats = CvodeStats{};
  if (mode == CvodeMode::continuous && scheme != Scheme::continuous)
    throw UsageError(
        "continuous mode runs the continuous scheme only (the discrete law has no continuous-time form)");
  ws.require_fits(pb);
  if (mode == CvodeMode::continuous && (pb.sensor.enabled() || pb.vehicle.actuators.any()))
    throw UsageError(
        "continuous mode puts the law inside the ODE: it has no samples for [sensor] noise or the actuators' delay, "
        "saturation and lag; use --mode sampled");
  const Plant vehicle = pb.vehicle_plant();
  LoopData data;
  data.pb = &pb;
  data.vehicle = &vehicle;
  data.mode = mode;
  Cvode cv(pb.cvode, &loop_rhs, &data);
  if (cv.ok() && mode == CvodeMode::continuous && pb.cvode.v_stop > 0) cv.set_root(&stop_root);
  if (!cv.ok()) {
    stats.message = cv.message();
    return RolloutResult::failed(StatusCode::solver_failed, "CVODE could not be set up: " + cv.message(), 0, 0, false);
  }
  if (mode == CvodeMode::continuous) return rollout_continuous_mode(pb, cv, data, ws, stats);
  // sampled: the closed loop's own step (src/step_kernel.hpp) with CVODE as its plant
  const ClosedLoopModel<double> model = closed_loop_model(pb, scheme);
  const RigidBodyState<double> x0 = initial_state<double>(pb);
  RolloutEnds<double> ends;
  StepKernel<double> kernel(model, ws, true, ends);
  CvodeStep plant{cv, data, stats, pb.scenario.dt, {}};
  pack(x0, plant.y);
  fly(kernel, x0, plant);
  return ends.end[0].result();
}

Status integrate_open_loop(const Plant& plant, const CvodeSettings& settings, const RigidBodyState<double>& x0,
                         const std::vector<double>& times, OpenLoopInput input, const void* ctx,
                         std::vector<RigidBodyState<double>>& out, CvodeStats& stats) {
  stats = CvodeStats{};
  LoopData data;
  data.input = input;
  data.input_ctx = ctx;
  data.plant = &plant;
  Cvode cv(settings, &open_rhs, &data);
  auto failed = [&] {
    stats.message = cv.message();
    return Status::failure(StatusCode::solver_failed, "CVODE: " + cv.message());
  };
  if (!cv.ok()) return failed();
  double y[kN];
  pack(x0, y);
  if (!cv.restart(0.0, y)) return failed();
  out.clear();
  for (double t : times) {
    double t_reached = 0;
    const int flag = cv.advance(t, y, t_reached);
    if (flag < 0) {
      cv.accumulate(stats);
      return failed();
    }
    RigidBodyState<double> x;
    double tmp[kN];
    for (int i = 0; i < kN; ++i) tmp[i] = y[i];
    stats.max_quaternion_drift = std::max(stats.max_quaternion_drift, unpack(tmp, x));
    const double orth = orthogonality_error(x.R);
    stats.max_orthogonality_error = std::max(stats.max_orthogonality_error, orth);
    stats.final_orthogonality_error = orth;
    out.push_back(x);
  }
  cv.accumulate(stats);
  return {};
}

}  // namespace ftstune
