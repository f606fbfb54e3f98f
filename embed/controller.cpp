// The controller one step at a time (include/ftstune/controller.hpp): the closed loop's own
// law evaluation (src/closed_loop.hpp, ClosedLoop::control) with the caller's measured state,
// so a step is the rollout's step bit for bit; the plant, sensors and actuators are the caller's.
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>

#include "cli/format.hpp"
#include "cli/problem_file.hpp"
#include "embed/controller_internal.hpp"
#include "ftstune_version.hpp"
#include "src/closed_loop.hpp"
#include "src/errors.hpp"
#include "src/schema.hpp"

namespace ftstune::embed {

namespace {
constexpr double kRotationTolerance = 1e-6;  // max |RᵀR − I| and |det R − 1| of a measured R

std::string number(double x) { return g17(x); }  // the loader reads it back to the same double
std::string matrix(const std::array<double, 9>& M) {
  std::string s = "[";
  for (int i = 0; i < 3; ++i) {
    s += i ? ", [" : "[";
    for (int j = 0; j < 3; ++j) s += (j ? ", " : "") + number(M[static_cast<size_t>(3 * i + j)]);
    s += "]";
  }
  return s + "]";
}
}  // namespace

struct Controller::Impl {
  ftstune::Problem pb;
  ftstune::Scheme scheme;
  ClosedLoopModel<double> model;
  bool has_reference = false;
  std::vector<ReferenceSample> ref;     // the problem's, t_j for j = 0 .. N + 4
  long ref_non_finite = -1;             // the first j whose sample is not finite
  std::vector<ReferenceSample> window;  // the caller's, 5 samples (step k at index 0)
  ControllerMemory<double> mem, saved;
  bool window_mode = false;             // the memory was last used with a caller's window
  StepRecord<double> row;
  Diagnostics diag;
  long last = -1;                       // the last step that succeeded (−1: none)
  char err[768] = "";

  Impl(ftstune::Problem problem, ftstune::Scheme s, bool reference) : pb(std::move(problem)), scheme(s) {
    model = closed_loop_model(pb, scheme);
    model.record_V_ct = true;
    has_reference = reference;
    if (reference) {
      ref_non_finite = sample_reference(pb.scenario.reference, pb.scenario.dt, pb.steps() + 5, ref);
    }
    window.resize(5);
    start();
  }
  Impl(const Impl&) = delete;

  static Controller make(std::unique_ptr<Impl> impl) { return Controller(std::move(impl)); }

  void start() {
    mem = ControllerMemory<double>{};
    last = -1;
  }

  StepStatus fail(StepStatus s, const char* fmt, ...) __attribute__((format(printf, 3, 4))) {
    va_list ap;
    va_start(ap, fmt);
    std::vsnprintf(err, sizeof err, fmt, ap);
    va_end(ap);
    return s;
  }

  StepStatus check_state(const State& x, RigidBodyState<double>& s) {
    const auto finite = [&](const double* v, int n, const char* name) -> bool {
      for (int i = 0; i < n; ++i)
        if (!std::isfinite(v[i])) {
          fail(StepStatus::state, "state.%s[%d] is not finite (%g)", name, i, v[i]);
          return false;
        }
      return true;
    };
    if (!finite(x.b.data(), 3, "b") || !finite(x.v.data(), 3, "v") || !finite(x.R.data(), 9, "R") ||
        !finite(x.Omega.data(), 3, "Omega"))
      return StepStatus::state;
    s.b = Vec3d(x.b[0], x.b[1], x.b[2]);
    s.v = Vec3d(x.v[0], x.v[1], x.v[2]);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) s.R(i, j) = x.R[static_cast<size_t>(3 * i + j)];
    s.Omega = Vec3d(x.Omega[0], x.Omega[1], x.Omega[2]);
    const double orth = (s.R.transpose() * s.R - Mat3d::Identity()).cwiseAbs().maxCoeff();
    const double det = s.R.determinant();
    if (!(orth <= kRotationTolerance) || !(std::abs(det - 1) <= kRotationTolerance))
      return fail(StepStatus::state,
                  "state.R is not a rotation matrix (max |R^T R - I| = %.17g, det R = %.17g; the rule: |R^T R - I| <= %g "
                  "and |det R - 1| <= %g; R is row-major, body to inertial)",
                  orth, det, kRotationTolerance, kRotationTolerance);
    return StepStatus::ok;
  }

  StepStatus check_order(long k) {
    if (k == 0) return StepStatus::ok;
    if (k < 0) return fail(StepStatus::order, "step k = %ld: steps are numbered from 0", k);
    if (k != last + 1) {
      if (last < 0)
        return fail(StepStatus::order, "step k = %ld out of order: no step has run yet (the first is k = 0)", k);
      return fail(StepStatus::order,
                  "step k = %ld out of order: the last step that succeeded is %ld, so the next is %ld (k = 0 restarts; "
                  "the controller keeps the rollout's prediction memory, steps come in order)",
                  k, last, last + 1);
    }
    return StepStatus::ok;
  }

  StepStatus load_window(const ReferenceWindow& w) {
    for (int i = 0; i < 5; ++i) {
      ReferenceSample& r = window[static_cast<size_t>(i)];
      r = ReferenceSample{};
      r.b = Vec3d(w.b[i][0], w.b[i][1], w.b[i][2]);
      if (!r.b.allFinite()) return fail(StepStatus::reference, "reference.b[%d] (b_d at t_k+%d) is not finite", i, i);
      if (i < 3) {
        r.v = Vec3d(w.v[i][0], w.v[i][1], w.v[i][2]);
        r.a = Vec3d(w.a[i][0], w.a[i][1], w.a[i][2]);
        if (!r.v.allFinite()) return fail(StepStatus::reference, "reference.v[%d] (v_d at t_k+%d) is not finite", i, i);
        if (!r.a.allFinite()) return fail(StepStatus::reference, "reference.a[%d] (a_d at t_k+%d) is not finite", i, i);
        if (w.has_heading) {
          r.has_heading = true;
          r.heading = Vec3d(w.heading[i][0], w.heading[i][1], w.heading[i][2]);
          if (!r.heading.allFinite() || (r.heading.array() == 0).all())
            return fail(StepStatus::reference, "reference.heading[%d] (b1c at t_k+%d) must be a finite non-zero vector", i,
                        i);
        }
      }
    }
    return StepStatus::ok;
  }

  StepStatus step(long k, const State& xm, const ReferenceWindow* w, Command& out) {
    err[0] = '\0';
    if (const StepStatus s = check_order(k); s != StepStatus::ok) return s;
    RigidBodyState<double> x;
    if (const StepStatus s = check_state(xm, x); s != StepStatus::ok) return s;
    long j = k;  // the reference index of step k
    if (w) {
      if (const StepStatus s = load_window(*w); s != StepStatus::ok) return s;
      j = 0;
    } else {
      if (!has_reference)
        return fail(StepStatus::horizon,
                    "this controller was built from gains and has no reference of its own: step with a reference window");
      if (k > pb.steps())
        return fail(StepStatus::horizon,
                    "step k = %ld is past the problem's horizon N = %ld (tf / dt): set scenario.tf longer, or give the "
                    "reference (a reference window)",
                    k, pb.steps());
      if (ref_non_finite >= 0 && ref_non_finite <= k + 4)
        return fail(StepStatus::reference, "the problem's reference is not finite at t = %.17g s (step %ld)",
                    ref_non_finite * pb.scenario.dt, ref_non_finite);
    }
    saved = mem;
    const bool saved_window_mode = window_mode;
    if (k == 0) mem = ControllerMemory<double>{};
    // a memo entry is keyed by its step in `ref`: entries made on a caller's window (step k at
    // index 0) never serve the problem's reference, nor the next window (another b_d)
    if (w || window_mode)
      for (ForceAt<double>& e : mem.memo) e.step = -1;
    window_mode = w != nullptr;
    mem.reuse = !w;
    const ClosedLoop<double> loop(model, w ? window : ref);
    StepFailure<double> failure;
    Vec3d force;
    Mat3d F, R1;
    loop.control(j, x, mem, row, force, F, R1, failure);
    // a failed step leaves everything as it was before it (the memory and which reference
    // its memo entries were made on): the caller may retry k
    const auto restore = [&] {
      mem = saved;
      window_mode = saved_window_mode;
    };
    if (failure.failed()) {
      restore();
      // the laws flag an output that overflowed as singular with "... is not finite" (the
      // rollout's status): to the caller that is an overflow, not an undefined law
      const bool overflow = failure.status.code == StatusCode::non_finite ||
                            failure.status.message().find(" is not finite") != std::string::npos;
      return fail(overflow ? StepStatus::not_finite : StepStatus::law, "step %ld: %s%s", k,
                  failure.at[0] ? failure.at[0] : "",
                  failure.status.message().empty() ? to_string(failure.status) : failure.status.message().c_str());
    }
    if (!(row.tau.allFinite() && force.allFinite())) {
      restore();
      return fail(StepStatus::not_finite, "step %ld: the control input is not finite (overflow)", k);
    }
    if (const char* bad = row.first_non_finite()) {
      restore();
      return fail(StepStatus::not_finite, "step %ld: %s is not finite (overflow)", k, bad);
    }
    out.f = row.f;
    for (int i = 0; i < 3; ++i) out.tau[static_cast<size_t>(i)] = row.tau(i);
    record(k, (w ? window : ref)[static_cast<size_t>(j)]);
    last = k;
    return StepStatus::ok;
  }

  void record(long k, const ReferenceSample& r) {
    diag.k = k;
    for (int i = 0; i < 3; ++i) {
      const size_t u = static_cast<size_t>(i);
      diag.bd[u] = r.b(i);
      diag.vd[u] = r.v(i);
      diag.phi[u] = row.phi(i);
      diag.Omegad[u] = row.Omegad(i);
      diag.omega[u] = row.omega(i);
      diag.psi[u] = row.psi(i);
      for (int c = 0; c < 3; ++c) diag.Rd[static_cast<size_t>(3 * i + c)] = row.Rd(i, c);
    }
    diag.V_pos = row.V_pos;
    diag.V_l = row.V_l;
    diag.V_psi = row.V_psi;
    diag.V_morse = row.V_morse;
    diag.V_ct = row.V_ct;
    diag.Phi = row.Phi;
    diag.att_err = row.att_err;
  }
};

namespace {
ftstune::Scheme internal(Scheme s) { return s == Scheme::discrete ? ftstune::Scheme::discrete : ftstune::Scheme::continuous; }

/// The problem of a controller built from gains: the loader's checks (messages naming plant.m,
/// discrete.kl, ...) on a hover problem with those values.
ftstune::Problem gains_problem(const Vehicle& v, const DiscreteGains& g, double dt) {
  const std::string text = "[plant]\nm = " + number(v.m) + "\ng = " + number(v.g) + "\nJ = " + matrix(v.J) +
                           "\n[scenario]\ntrajectory = \"hover\"\ndt = " + number(dt) + "\ntf = " + number(dt) +
                           "\n[discrete]\np = " + number(g.p) + "\nP = " + matrix(g.P) + "\nbeta = " + number(g.beta) +
                           "\nkappa = " + number(g.kappa) + "\nkl = " + number(g.kl) + "\nGamma = " + number(g.Gamma) +
                           "\nK = [" + number(g.K[0]) + ", " + number(g.K[1]) + ", " + number(g.K[2]) +
                           "]\nkp = " + number(g.kp) + "\n";
  return read_problem_file(ProblemDocument::parse(text, "Controller(vehicle, gains, dt)", {})).problem;
}
}  // namespace

Controller::Controller(const std::string& problem_path, const std::vector<std::string>& overrides, Scheme scheme) {
  try {
    impl_ = std::make_unique<Impl>(load_problem_file(problem_path, overrides).problem, internal(scheme), true);
  } catch (const InputError& e) {
    throw Error(e.what());
  } catch (const FileError& e) {
    throw Error(e.what());
  }
}

Controller::Controller(const Vehicle& vehicle, const DiscreteGains& gains, double dt) {
  try {
    impl_ = std::make_unique<Impl>(gains_problem(vehicle, gains, dt), ftstune::Scheme::discrete, false);
  } catch (const InputError& e) {
    throw Error(e.what());
  }
}

Controller::Controller(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Controller::~Controller() = default;
Controller::Controller(Controller&&) noexcept = default;
Controller& Controller::operator=(Controller&&) noexcept = default;

// A moved-from controller (impl_ null) refuses every step and reports nothing.
namespace {
constexpr const char* kMovedFrom = "this controller was moved from: it holds no problem";
}
StepStatus Controller::step(long k, const State& x, Command& out) {
  return impl_ ? impl_->step(k, x, nullptr, out) : StepStatus::argument;
}
StepStatus Controller::step(long k, const State& x, const ReferenceWindow& ref, Command& out) {
  return impl_ ? impl_->step(k, x, &ref, out) : StepStatus::argument;
}
const Diagnostics& Controller::diagnostics() const {
  static const Diagnostics none;
  return impl_ ? impl_->diag : none;
}
const char* Controller::error() const { return impl_ ? impl_->err : kMovedFrom; }
long Controller::steps() const { return impl_ && impl_->has_reference ? impl_->pb.steps() : 0; }
double Controller::dt() const { return impl_ ? impl_->pb.scenario.dt : 0.0; }
void Controller::reset() {
  if (impl_) impl_->start();
}

Controller controller_for(const ftstune::Problem& pb, Scheme scheme) {
  return Controller::Impl::make(std::make_unique<Controller::Impl>(pb, internal(scheme), true));
}

const char* version() { return FTSTUNE_VERSION; }

}  // namespace ftstune::embed
