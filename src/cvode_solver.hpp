#pragma once
// The SUNDIALS side of the CVODE plant (src/cvode_plant.hpp), shared by its loops: the solver
// in one RAII class (every return code checked; no exception crosses the C right-hand side,
// which returns −1 and records the message), the state vector y = (b, v, q, Ω) and the
// rigid-body right-hand side (10)-(13). Internal to src/cvode_*.cpp.

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>

#include <string>

#include "src/cvode_plant.hpp"

namespace ftstune::cvode_detail {

inline constexpr int kN = 13;  // b(3) v(3) q(4) Ω(3)

class Cvode {
 public:
  Cvode(const CvodeSettings& s, CVRhsFn rhs, void* user);
  ~Cvode();
  Cvode(const Cvode&) = delete;
  Cvode& operator=(const Cvode&) = delete;

  bool ok() const { return ok_; }
  const std::string& message() const { return message_; }
  bool set_root(CVRootFn g);
  /// Restart at t0 from y0 (the input changes here: CVodeReInit, never integrate across).
  bool restart(double t0, const double* y0);
  /// Integrates to tout (stop time set there). Returns CV_SUCCESS, CV_ROOT_RETURN, or a
  /// failure (message() says what). y receives the state, t the time reached. Throws
  /// Interrupted (src/interrupt.hpp) when a SIGINT/SIGTERM arrived, before integrating.
  int advance(double tout, double* y, double& t);
  void accumulate(CvodeStats& s) const;

 private:
  static void on_error(int, const char* module, const char* function, char* msg, void* self);
  bool check(int flag, const char* what);
  void fail(const char* what);

  SUNContext ctx_ = nullptr;
  N_Vector y_ = nullptr;
  SUNMatrix A_ = nullptr;
  SUNLinearSolver LS_ = nullptr;
  void* mem_ = nullptr;
  bool ok_ = false;
  std::string message_;
};

/// x into y (R as a unit quaternion).
void pack(const RigidBodyState<double>& x, double* y);
/// y into x, renormalising the quaternion in y; returns ||q| − 1| before.
double unpack(double* y, RigidBodyState<double>& x);
/// x from a copy of y (y unchanged).
RigidBodyState<double> state_of(const double* y);
/// Rigid-body right-hand side (10)-(13) with the applied force (inertial) and torque (body).
void rigid_body_rhs(const Plant& plant, const double* y, const Vec3d& force, const Vec3d& torque, double* ydot);

}  // namespace ftstune::cvode_detail
