// The NLopt driver: one RAII owner per nlopt_opt, every nlopt_set_* code checked.
#include <nlopt.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <stdexcept>

#include "src/interrupt.hpp"
#include "src/errors.hpp"
#include "src/schema.hpp"  // shorten
#include "src/optimize.hpp"

namespace ftstune {
namespace {

struct Data {
  nlopt_opt opt;
  const std::function<double(const std::vector<double>&)>* f;
  OptimizeResult* r;
  const OptimizeSettings* s;
  std::chrono::steady_clock::time_point t0;
  std::vector<double> x;
  bool have_best = false;
};

double objective(unsigned n, const double* x, double* grad, void* data) {
  auto* d = static_cast<Data*>(data);
  if (grad)
    for (unsigned i = 0; i < n; ++i) grad[i] = 0;
  if (interrupted()) {  // some algorithms call on (CRS's initial population) after a forced stop: at once
    nlopt_force_stop(d->opt);
    return 1e300;
  }
  double cost;
  try {
    d->x.assign(x, x + n);
    cost = (*d->f)(d->x);
  } catch (...) {
    cost = HUGE_VAL;
  }
  if (!std::isfinite(cost)) cost = 1e300;  // never hand NLopt a NaN
  if (interrupted()) nlopt_force_stop(d->opt);  // raised as Interrupted once NLopt returns
  OptimizeResult& r = *d->r;
  ++r.evaluations;
  r.history.push_back({r.evaluations, cost, d->x});
  if (!d->have_best || cost < r.cost) {
    const bool report = !d->have_best || cost < r.cost - 1e-6 * std::fabs(r.cost);  // a visible improvement
    d->have_best = true;
    r.cost = cost;
    r.x = d->x;
    if (d->s->progress && report)
      d->s->progress(r.evaluations, cost,
                     std::chrono::duration<double>(std::chrono::steady_clock::now() - d->t0).count());
  }
  return cost;
}

void constraint_callback(unsigned m, double* g, unsigned n, const double* x, double* grad, void* data) {
  auto* c = static_cast<const InequalityConstraints*>(data);
  if (grad)
    for (unsigned i = 0; i < m * n; ++i) grad[i] = 0;
  try {
    c->eval(std::vector<double>(x, x + n), g);
    for (unsigned i = 0; i < m; ++i)
      if (!std::isfinite(g[i])) g[i] = 1e300;  // an unknown figure counts as violated
  } catch (...) {
    for (unsigned i = 0; i < m; ++i) g[i] = 1e300;
  }
}

nlopt_algorithm algorithm_named(const std::string& name) {
  const nlopt_algorithm a = nlopt_algorithm_from_string(name.c_str());
  if (static_cast<int>(a) < 0)
    throw UsageError("unknown NLopt algorithm \"" + shorten(name, 40) +
                                "\" (e.g. LN_BOBYQA, LN_SBPLX, LN_NELDERMEAD, LN_COBYLA, GN_DIRECT_L, GN_CRS2_LM, "
                                "GN_ISRES, GN_ESCH, G_MLSL_LDS)");
  if (name.rfind("LD_", 0) == 0 || name.rfind("GD_", 0) == 0)
    throw UsageError("NLopt algorithm " + shorten(name, 40) +
                                " needs gradients: use a derivative-free one, or --optimizer ceres");
  return a;
}

using Opt = std::unique_ptr<nlopt_opt_s, decltype(&nlopt_destroy)>;

Opt create(const std::string& name, unsigned n) {
  Opt o(nlopt_create(algorithm_named(name), n), &nlopt_destroy);
  if (!o) throw std::runtime_error("nlopt_create failed for " + name);
  return o;
}

void check(nlopt_result r, const char* what) {
  if (r < 0) throw UsageError(std::string("NLopt rejected ") + what + " (" + nlopt_result_to_string(r) + ")");
}

}  // namespace

std::string nlopt_algorithm_rule(const std::string& name) {
  try {
    (void)algorithm_named(name);
  } catch (const UsageError& e) {
    return e.what();
  }
  return "";
}

OptimizeResult nlopt_minimize(const std::string& algorithm, const std::function<double(const std::vector<double>&)>& f,
                              const std::vector<double>& x0, const std::vector<double>& lower,
                              const std::vector<double>& upper, const OptimizeSettings& s,
                              const InequalityConstraints* constraints) {
  OptimizeResult r;
  const unsigned n = static_cast<unsigned>(x0.size());
  Opt opt = create(algorithm, n);
  Opt local(nullptr, &nlopt_destroy);
  if (algorithm.rfind("G_MLSL", 0) == 0 || algorithm.rfind("AUGLAG", 0) == 0) local = create(s.local, n);
  nlopt_srand(static_cast<unsigned long>(s.seed));
  Data d{opt.get(), &f, &r, &s, std::chrono::steady_clock::now(), {}, false};
  check(nlopt_set_min_objective(opt.get(), &objective, &d), "the objective");
  check(nlopt_set_lower_bounds(opt.get(), lower.data()), "the lower bounds");
  check(nlopt_set_upper_bounds(opt.get(), upper.data()), "the upper bounds");
  check(nlopt_set_maxeval(opt.get(), static_cast<int>(s.max_evals)), "the evaluation budget");
  check(nlopt_set_maxtime(opt.get(), s.time_limit), "the time limit");
  check(nlopt_set_xtol_rel(opt.get(), s.xtol_rel), "xtol_rel");
  check(nlopt_set_ftol_rel(opt.get(), s.ftol_rel), "ftol_rel");
  if (constraints && constraints->m > 0) {
    const std::vector<double> tol(static_cast<size_t>(constraints->m), constraints->tol);
    if (nlopt_add_inequality_mconstraint(opt.get(), static_cast<unsigned>(constraints->m), &constraint_callback,
                                         const_cast<InequalityConstraints*>(constraints), tol.data()) < 0)
      throw UsageError("NLopt algorithm " + algorithm +
                                  " cannot take inequality constraints ([[tune.requirement]]): use LN_COBYLA, "
                                  "GN_ISRES, or AUGLAG (with a local algorithm, e.g. --local LN_SBPLX)");
  }
  if (local) {
    check(nlopt_set_xtol_rel(local.get(), s.xtol_rel), "the local xtol_rel");
    check(nlopt_set_ftol_rel(local.get(), s.ftol_rel), "the local ftol_rel");
    check(nlopt_set_local_optimizer(opt.get(), local.get()), "the local optimizer");
  }
  std::vector<double> x = x0;
  for (unsigned i = 0; i < n; ++i) x[i] = std::min(std::max(x[i], lower[i]), upper[i]);
  double minf = 0;
  const nlopt_result res = nlopt_optimize(opt.get(), x.data(), &minf);
  throw_if_interrupted("an NLopt search");
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - d.t0).count();
  const char* name = nlopt_result_to_string(res);
  r.termination = std::string("NLOPT_") + (name ? name : "?");
  const bool usable = d.have_best && (res > 0 || res == NLOPT_ROUNDOFF_LIMITED || res == NLOPT_FORCED_STOP);
  r.status = Status(usable ? StatusCode::ok : StatusCode::solver_failed,
                    res > 0                         ? "converged or stopped by a limit"
                    : res == NLOPT_ROUNDOFF_LIMITED ? "roundoff-limited: the best point found is returned"
                                                    : "NLopt failed");
  return r;
}

}  // namespace ftstune
