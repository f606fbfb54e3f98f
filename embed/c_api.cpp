// The C ABI (include/ftstune/controller.h) over the C++ controller: no exception crosses it.
#include <cstdio>
#include <cstring>
#include <new>
#include <string>
#include <vector>

#include "include/ftstune/controller.h"
#include "include/ftstune/controller.hpp"

using ftstune::embed::Command;
using ftstune::embed::Controller;
using ftstune::embed::State;
using ftstune::embed::StepStatus;

struct ftstune_controller {
  Controller controller;
  char err[256] = "";  // the C layer's own messages (a NULL argument)
  const char* message = "";
};

namespace {
void write(char* err, size_t err_len, const char* text) {
  if (err && err_len > 0) std::snprintf(err, err_len, "%s", text);
}

State state_of(const double s[18]) {
  State x;
  for (int i = 0; i < 3; ++i) {
    x.b[static_cast<size_t>(i)] = s[i];
    x.v[static_cast<size_t>(i)] = s[3 + i];
    x.Omega[static_cast<size_t>(i)] = s[15 + i];
  }
  for (int i = 0; i < 9; ++i) x.R[static_cast<size_t>(i)] = s[6 + i];
  return x;
}

int null_argument(ftstune_controller* c, const char* what) {
  if (c) {
    std::snprintf(c->err, sizeof c->err, "%s is NULL", what);
    c->message = c->err;
  }
  return FTSTUNE_ERROR_ARGUMENT;
}

int finish(ftstune_controller* c, StepStatus s, const Command& cmd, double* f, double tau[3]) {
  if (s != StepStatus::ok) {
    c->message = c->controller.error();
    return static_cast<int>(s);
  }
  *f = cmd.f;
  for (int i = 0; i < 3; ++i) tau[i] = cmd.tau[static_cast<size_t>(i)];
  c->message = "";
  return FTSTUNE_OK;
}
}  // namespace

extern "C" {

ftstune_controller* ftstune_controller_open_with(const char* problem_path, const char* const* overrides,
                                                 size_t n_overrides, int scheme, char* err, size_t err_len) {
  if (!problem_path) {
    write(err, err_len, "problem_path is NULL");
    return nullptr;
  }
  if (n_overrides > 0 && !overrides) {
    write(err, err_len, "overrides is NULL while n_overrides > 0");
    return nullptr;
  }
  if (scheme != FTSTUNE_SCHEME_DISCRETE && scheme != FTSTUNE_SCHEME_CONTINUOUS) {
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "scheme: must be FTSTUNE_SCHEME_DISCRETE (0) or FTSTUNE_SCHEME_CONTINUOUS (1) (got %d)", scheme);
    write(err, err_len, buf);
    return nullptr;
  }
  try {
    std::vector<std::string> sets;
    for (size_t i = 0; i < n_overrides; ++i) {
      if (!overrides[i]) {
        write(err, err_len, ("overrides[" + std::to_string(i) + "] is NULL").c_str());
        return nullptr;
      }
      sets.emplace_back(overrides[i]);
    }
    const auto s = scheme == FTSTUNE_SCHEME_DISCRETE ? ftstune::embed::Scheme::discrete : ftstune::embed::Scheme::continuous;
    ftstune_controller* c = new ftstune_controller{Controller(problem_path, sets, s)};
    write(err, err_len, "");
    return c;
  } catch (const std::bad_alloc&) {
    write(err, err_len, "out of memory");
  } catch (const std::exception& e) {
    write(err, err_len, e.what());
  }
  return nullptr;
}

ftstune_controller* ftstune_controller_open(const char* problem_path, char* err, size_t err_len) {
  return ftstune_controller_open_with(problem_path, nullptr, 0, FTSTUNE_SCHEME_DISCRETE, err, err_len);
}

int ftstune_controller_step(ftstune_controller* c, long k, const double state[18], double* f, double tau[3]) {
  if (!c) return FTSTUNE_ERROR_ARGUMENT;
  if (!state) return null_argument(c, "state");
  if (!f) return null_argument(c, "f");
  if (!tau) return null_argument(c, "tau");
  Command cmd;
  return finish(c, c->controller.step(k, state_of(state), cmd), cmd, f, tau);
}

int ftstune_controller_step_reference(ftstune_controller* c, long k, const double state[18],
                                      const ftstune_reference* ref, double* f, double tau[3]) {
  if (!c) return FTSTUNE_ERROR_ARGUMENT;
  if (!state) return null_argument(c, "state");
  if (!ref) return null_argument(c, "ref");
  if (!f) return null_argument(c, "f");
  if (!tau) return null_argument(c, "tau");
  ftstune::embed::ReferenceWindow w;
  for (size_t i = 0; i < 5; ++i)
    for (size_t d = 0; d < 3; ++d) {
      w.b[i][d] = ref->b[i][d];
      if (i < 3) {
        w.v[i][d] = ref->v[i][d];
        w.a[i][d] = ref->a[i][d];
        w.heading[i][d] = ref->heading[i][d];
      }
    }
  w.has_heading = ref->has_heading != 0;
  Command cmd;
  return finish(c, c->controller.step(k, state_of(state), w, cmd), cmd, f, tau);
}

int ftstune_controller_diagnostics(const ftstune_controller* c, ftstune_diagnostics* out) {
  if (!c || !out) return FTSTUNE_ERROR_ARGUMENT;
  const ftstune::embed::Diagnostics& d = c->controller.diagnostics();
  if (d.k < 0) return FTSTUNE_ERROR_ARGUMENT;
  out->k = d.k;
  std::memcpy(out->bd, d.bd.data(), sizeof out->bd);
  std::memcpy(out->vd, d.vd.data(), sizeof out->vd);
  std::memcpy(out->phi, d.phi.data(), sizeof out->phi);
  std::memcpy(out->Rd, d.Rd.data(), sizeof out->Rd);
  std::memcpy(out->Omegad, d.Omegad.data(), sizeof out->Omegad);
  std::memcpy(out->omega, d.omega.data(), sizeof out->omega);
  std::memcpy(out->psi, d.psi.data(), sizeof out->psi);
  out->V_pos = d.V_pos;
  out->V_l = d.V_l;
  out->V_psi = d.V_psi;
  out->V_morse = d.V_morse;
  out->V_ct = d.V_ct;
  out->Phi = d.Phi;
  out->att_err = d.att_err;
  return FTSTUNE_OK;
}

long ftstune_controller_steps(const ftstune_controller* c) { return c ? c->controller.steps() : 0; }
double ftstune_controller_dt(const ftstune_controller* c) { return c ? c->controller.dt() : 0.0; }

const char* ftstune_controller_error(const ftstune_controller* c) {
  if (!c) return "the controller is NULL";
  return c->message;
}

void ftstune_controller_close(ftstune_controller* c) { delete c; }

const char* ftstune_version(void) { return ftstune::embed::version(); }

}  // extern "C"
