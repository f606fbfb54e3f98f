// CVODE integration of the continuous rigid-body plant (see cvode_plant.hpp).
// The SUNDIALS objects are owned by one RAII class; every return code is checked; no
// exception crosses the C right-hand side (it returns −1 and records the message).

#include "src/cvode_plant.hpp"
#include "src/errors.hpp"
#include "src/taylor2.hpp"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace ftstune {

Mat3d quaternion_to_rotation(const Eigen::Vector4d& q) {
  return Eigen::Quaterniond(q(0), q(1), q(2), q(3)).toRotationMatrix();
}
Eigen::Vector4d rotation_to_quaternion(const Mat3d& R) {
  const Eigen::Quaterniond q(R);
  return Eigen::Vector4d(q.w(), q.x(), q.y(), q.z());
}

namespace {

constexpr int kN = 13;  // b(3) v(3) q(4) Ω(3)

// ---- RAII wrapper ---------------------------------------------------------------------

class Cvode {
 public:
  Cvode(const CvodeSettings& s, CVRhsFn rhs, void* user) {
    ok_ = check(SUNContext_Create(nullptr, &ctx_), "SUNContext_Create");
    if (!ok_) return;
    y_ = N_VNew_Serial(kN, ctx_);
    A_ = SUNDenseMatrix(kN, kN, ctx_);
    if (!y_ || !A_) {
      fail("could not allocate the CVODE vector or matrix");
      return;
    }
    LS_ = SUNLinSol_Dense(y_, A_, ctx_);
    mem_ = CVodeCreate(s.method == CvodeMethod::bdf ? CV_BDF : CV_ADAMS, ctx_);
    if (!LS_ || !mem_) {
      fail("could not create the CVODE solver");
      return;
    }
    CVodeSetErrHandlerFn(mem_, &Cvode::on_error, this);
    for (int i = 0; i < kN; ++i) NV_Ith_S(y_, i) = 0.0;
    ok_ = check(CVodeInit(mem_, rhs, 0.0, y_), "CVodeInit") &&
          check(CVodeSStolerances(mem_, s.rtol, s.atol), "CVodeSStolerances") &&
          check(CVodeSetUserData(mem_, user), "CVodeSetUserData") &&
          check(CVodeSetLinearSolver(mem_, LS_, A_), "CVodeSetLinearSolver") &&
          check(CVodeSetMaxNumSteps(mem_, s.max_steps), "CVodeSetMaxNumSteps");
  }
  ~Cvode() {
    if (mem_) CVodeFree(&mem_);
    if (LS_) SUNLinSolFree(LS_);
    if (A_) SUNMatDestroy(A_);
    if (y_) N_VDestroy(y_);
    if (ctx_) SUNContext_Free(&ctx_);
  }
  Cvode(const Cvode&) = delete;
  Cvode& operator=(const Cvode&) = delete;

  bool ok() const { return ok_; }
  const std::string& message() const { return message_; }

  bool set_root(CVRootFn g) { return check(CVodeRootInit(mem_, 1, g), "CVodeRootInit"); }

  /// Restart at t0 from y0 (the input changes here: CVodeReInit, never integrate across).
  bool restart(double t0, const double* y0) {
    for (int i = 0; i < kN; ++i) NV_Ith_S(y_, i) = y0[i];
    return check(CVodeReInit(mem_, t0, y_), "CVodeReInit");
  }

  /// Integrates to tout (stop time set there). Returns CV_SUCCESS, CV_ROOT_RETURN, or a
  /// failure (message() says what). y receives the state, t the time reached.
  int advance(double tout, double* y, double& t) {
    if (!check(CVodeSetStopTime(mem_, tout), "CVodeSetStopTime")) return -1;
    const int flag = CVode(mem_, tout, y_, &t, CV_NORMAL);
    for (int i = 0; i < kN; ++i) y[i] = NV_Ith_S(y_, i);
    if (flag < 0) {
      ok_ = false;
      char* name = CVodeGetReturnFlagName(flag);  // malloc'd by SUNDIALS: ours to free
      message_ = std::string("CVode failed at t = ") + std::to_string(t) + ": " + (name ? name : "?") +
                 (message_.empty() ? "" : " (" + message_ + ")");
      std::free(name);
    }
    if (flag == CV_TSTOP_RETURN) return CV_SUCCESS;
    return flag;
  }

  void accumulate(CvodeStats& s) const {
    long n = 0;
    if (CVodeGetNumSteps(mem_, &n) == CV_SUCCESS) s.steps += n;
    if (CVodeGetNumRhsEvals(mem_, &n) == CV_SUCCESS) s.rhs_evals += n;
    if (CVodeGetNumErrTestFails(mem_, &n) == CV_SUCCESS) s.error_test_failures += n;
    if (CVodeGetNumNonlinSolvConvFails(mem_, &n) == CV_SUCCESS) s.nonlinear_failures += n;
  }

 private:
  static void on_error(int, const char* module, const char* function, char* msg, void* self) {
    auto* c = static_cast<Cvode*>(self);
    c->message_ = std::string(module ? module : "") + "/" + (function ? function : "") + ": " + (msg ? msg : "");
  }
  bool check(int flag, const char* what) {
    if (flag >= 0) return true;
    ok_ = false;
    if (message_.empty()) message_ = std::string(what) + " failed with flag " + std::to_string(flag);
    return false;
  }
  void fail(const char* what) {
    ok_ = false;
    message_ = what;
  }

  SUNContext ctx_ = nullptr;
  N_Vector y_ = nullptr;
  SUNMatrix A_ = nullptr;
  SUNLinearSolver LS_ = nullptr;
  void* mem_ = nullptr;
  bool ok_ = false;
  std::string message_;
};

// ---- state packing --------------------------------------------------------------------

void pack(const RigidBodyState<double>& x, double* y) {
  Eigen::Map<Vec3d> b(y), v(y + 3), Omega(y + 10);
  Eigen::Map<Eigen::Vector4d> q(y + 6);
  b = x.b;
  v = x.v;
  q = rotation_to_quaternion(x.R);
  Omega = x.Omega;
}

/// Unpacks and renormalises the quaternion; returns ||q| − 1|.
double unpack(double* y, RigidBodyState<double>& x) {
  Eigen::Map<Eigen::Vector4d> q(y + 6);
  const double drift = std::fabs(q.norm() - 1.0);
  q.normalize();
  x.b = Eigen::Map<const Vec3d>(y);
  x.v = Eigen::Map<const Vec3d>(y + 3);
  x.R = quaternion_to_rotation(q);
  x.Omega = Eigen::Map<const Vec3d>(y + 10);
  return drift;
}

/// Rigid-body right-hand side (10)-(13) with the applied force (inertial) and torque (body).
void rigid_body_rhs(const Plant& plant, const double* y, const Vec3d& force, const Vec3d& torque,
                    double* ydot) {
  const Eigen::Map<const Vec3d> v(y + 3), Omega(y + 10);
  Eigen::Vector4d q = Eigen::Map<const Eigen::Vector4d>(y + 6);
  q.normalize();
  Eigen::Map<Vec3d> b_dot(ydot), v_dot(ydot + 3), Omega_dot(ydot + 10);
  b_dot = v;
  v_dot = plant.g * Vec3d::UnitZ() - force / plant.m;
  // q̇ = ½ q ⊗ (0, Ω)
  const double w = q(0), x = q(1), yq = q(2), z = q(3);
  ydot[6] = 0.5 * (-x * Omega(0) - yq * Omega(1) - z * Omega(2));
  ydot[7] = 0.5 * (w * Omega(0) + yq * Omega(2) - z * Omega(1));
  ydot[8] = 0.5 * (w * Omega(1) + z * Omega(0) - x * Omega(2));
  ydot[9] = 0.5 * (w * Omega(2) + x * Omega(1) - yq * Omega(0));
  Omega_dot = plant.J.ldlt().solve(Vec3d((plant.J * Omega).cross(Omega) + torque));
}

/// Derivative of a disturbance in time (sinusoidal only; the others are piecewise constant).
Vec3d disturbance_rate(const Disturbance& d, double t) {
  if (d.kind == DisturbanceKind::sinusoidal) return d.vector * d.omega * std::cos(d.omega * t + d.phase);
  return Vec3d::Zero();
}

// ---- continuous-time law inside the right-hand side ----------------------------------

/// x(s) = x0 + x1 s + x2 s²/2 componentwise.
Vec3<Taylor2> taylor2(const Vec3d& x0, const Vec3d& x1, const Vec3d& x2) {
  return Vec3<Taylor2>(Taylor2(x0(0), x1(0), x2(0)), Taylor2(x0(1), x1(1), x2(1)), Taylor2(x0(2), x1(2), x2(2)));
}

struct ContinuousEval {
  Status status;  // singular where the law is
  Vec3d phi, applied, tau, Omegad, Omegad_dot;
  Mat3d Rd;
  ContinuousPositionOut<double> pos;
  ContinuousAttitudeOut<double> att;
  double V = 0;  // ½b̃ᵀb̃ + σᵀσ/(2κ_t) + ½ΨᵀJΨ + k_p<I − Q, K>
  double Vdot = 0;  // the law's analytic V̇ (exact for the fully actuated plant, no disturbance)
};

/// The continuous FTS law at (t, x): φ_c (91), the desired attitude it generates with
/// its exact Ω_d and Ω̇_d (hyper-dual arithmetic through φ_c(t) along the closed loop),
/// and τ_c (90).
ContinuousEval continuous_law(const Problem& pb, double t, const RigidBodyState<double>& x, long k) {
  ContinuousEval e;
  e.status = Status::failure(StatusCode::singular, "");  // until every part is defined
  const Plant& plant = pb.plant;
  const ContinuousGains& cg = pb.continuous;
  const ReferenceSample r = pb.scenario.reference.at(t);
  const Vec3d b_err = x.b - r.b, v_err = x.v - r.v;
  e.pos = continuous_position_law(cg, plant, b_err, v_err, r.a);
  if (!e.pos.status.ok()) {
    e.status = e.pos.status;
    return e;
  }
  e.phi = e.pos.phi;
  const Vec3d e3 = Vec3d::UnitZ();
  const bool under = pb.options.coupling == Coupling::underactuated;
  const double f = thrust_magnitude(e.phi, x.R, pb.options.thrust);
  e.applied = under ? Vec3d(f * x.R.col(2)) : e.phi;
  const Vec3d fd = pb.disturbance.force.at(t, k);
  const Vec3d v_err_dot = plant.g * e3 - (e.applied + fd) / plant.m - r.a;
  // first pass: φ̇ (second derivatives of the inputs are not known yet; set to 0)
  const PlantT<Taylor2> p2 = plant.cast<Taylor2>();
  const ContinuousGainsT<Taylor2> g2 = cg.cast<Taylor2>();
  const Vec3d zero = Vec3d::Zero();
  const auto o1 = continuous_position_law(g2, p2, taylor2(b_err, v_err, zero), taylor2(v_err, v_err_dot, zero),
                                          taylor2(r.a, r.j, zero));
  Vec3d phi_dot;
  for (int i = 0; i < 3; ++i) phi_dot(i) = o1.phi(i).d;
  Vec3d applied_dot = phi_dot;
  if (under) {
    const Vec3d Re3_dot = x.R * x.Omega.cross(e3);
    const double f_dot = pb.options.thrust == ThrustMode::norm ? e.phi.dot(phi_dot) / e.phi.norm()
                                                                : phi_dot.dot(x.R.col(2)) + e.phi.dot(Re3_dot);
    applied_dot = f_dot * x.R.col(2) + f * Re3_dot;
  }
  const Vec3d v_err_ddot = -(applied_dot + disturbance_rate(pb.disturbance.force, t)) / plant.m - r.j;
  // second pass: φ, φ̇, φ̈ → R_d, Ṙ_d, R̈_d
  const auto o2 = continuous_position_law(g2, p2, taylor2(b_err, v_err, v_err_dot),
                                          taylor2(v_err, v_err_dot, v_err_ddot), taylor2(r.a, r.j, r.s));
  const DesiredAttitude<Taylor2> d2 = desired_attitude(o2.phi, pb.options.heading);
  if (!d2.status.ok()) {
    e.status = d2.status;
    return e;
  }
  Mat3d Rd_dot, Rd_ddot;
  for (int i = 0; i < 9; ++i) {
    e.Rd(i) = d2.Rd(i).v;
    Rd_dot(i) = d2.Rd(i).d;
    Rd_ddot(i) = d2.Rd(i).dd;
  }
  e.Omegad = vee(e.Rd.transpose() * Rd_dot);        // Ω_d^ = R_dᵀṘ_d
  e.Omegad_dot = vee(e.Rd.transpose() * Rd_ddot);   // skew part of Ṙ_dᵀṘ_d + R_dᵀR̈_d
  const Mat3d Q = e.Rd.transpose() * x.R;
  e.att = continuous_attitude_law(cg, plant.J, Q, x.Omega, e.Omegad, e.Omegad_dot, pb.options.continuous_torque);
  if (!e.att.status.ok()) {
    e.status = e.att.status;
    return e;
  }
  e.tau = e.att.tau;
  e.V = e.pos.V_ct + e.att.V_psi + e.att.V_morse;
  e.Vdot = e.pos.Vdot + e.att.Vdot;
  e.status = Status{};
  return e;
}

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
    Vec3d force, torque;
    if (d->mode == CvodeMode::sampled) held_input(*d, t, yy, force, torque);
    if (d->mode == CvodeMode::continuous) {
      double tmp[kN];
      for (int i = 0; i < kN; ++i) tmp[i] = yy[i];
      RigidBodyState<double> x;
      unpack(tmp, x);
      const ContinuousEval e = continuous_law(pb, t, x, d->k);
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
    double tmp[kN];
    const double* yy = N_VGetArrayPointer(y);
    for (int i = 0; i < kN; ++i) tmp[i] = yy[i];
    RigidBodyState<double> x;
    unpack(tmp, x);
    const ContinuousEval e = continuous_law(*d->pb, t, x, d->k);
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
    double tmp[kN];
    const double* yy = N_VGetArrayPointer(y);
    for (int i = 0; i < kN; ++i) tmp[i] = yy[i];
    RigidBodyState<double> x;
    unpack(tmp, x);
    d->input(t, x, d->input_ctx, force, torque);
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
