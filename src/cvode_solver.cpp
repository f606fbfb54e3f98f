// The SUNDIALS side of the CVODE plant (src/cvode_solver.hpp).

#include "src/cvode_solver.hpp"

#include "src/interrupt.hpp"

#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <cmath>
#include <cstdlib>

namespace ftstune {

Mat3d quaternion_to_rotation(const Eigen::Vector4d& q) {
  return Eigen::Quaterniond(q(0), q(1), q(2), q(3)).toRotationMatrix();
}
Eigen::Vector4d rotation_to_quaternion(const Mat3d& R) {
  const Eigen::Quaterniond q(R);
  return Eigen::Vector4d(q.w(), q.x(), q.y(), q.z());
}

namespace cvode_detail {

Cvode::Cvode(const CvodeSettings& s, CVRhsFn rhs, void* user) {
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

Cvode::~Cvode() {
  if (mem_) CVodeFree(&mem_);
  if (LS_) SUNLinSolFree(LS_);
  if (A_) SUNMatDestroy(A_);
  if (y_) N_VDestroy(y_);
  if (ctx_) SUNContext_Free(&ctx_);
}

bool Cvode::set_root(CVRootFn g) { return check(CVodeRootInit(mem_, 1, g), "CVodeRootInit"); }

bool Cvode::restart(double t0, const double* y0) {
  for (int i = 0; i < kN; ++i) NV_Ith_S(y_, i) = y0[i];
  return check(CVodeReInit(mem_, t0, y_), "CVodeReInit");
}

int Cvode::advance(double tout, double* y, double& t) {
  throw_if_interrupted("a CVODE integration");  // SIGINT/SIGTERM: every CVODE run stops at its next sample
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

void Cvode::accumulate(CvodeStats& s) const {
  long n = 0;
  if (CVodeGetNumSteps(mem_, &n) == CV_SUCCESS) s.steps += n;
  if (CVodeGetNumRhsEvals(mem_, &n) == CV_SUCCESS) s.rhs_evals += n;
  if (CVodeGetNumErrTestFails(mem_, &n) == CV_SUCCESS) s.error_test_failures += n;
  if (CVodeGetNumNonlinSolvConvFails(mem_, &n) == CV_SUCCESS) s.nonlinear_failures += n;
}

void Cvode::on_error(int, const char* module, const char* function, char* msg, void* self) {
  auto* c = static_cast<Cvode*>(self);
  c->message_ = std::string(module ? module : "") + "/" + (function ? function : "") + ": " + (msg ? msg : "");
}

bool Cvode::check(int flag, const char* what) {
  if (flag >= 0) return true;
  ok_ = false;
  if (message_.empty()) message_ = std::string(what) + " failed with flag " + std::to_string(flag);
  return false;
}

void Cvode::fail(const char* what) {
  ok_ = false;
  message_ = what;
}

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

RigidBodyState<double> state_of(const double* y) {
  double tmp[kN];
  for (int i = 0; i < kN; ++i) tmp[i] = y[i];
  RigidBodyState<double> x;
  unpack(tmp, x);
  return x;
}

}  // namespace cvode_detail
}  // namespace ftstune
