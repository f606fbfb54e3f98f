#include "tuning/tuner.hpp"

#include <ceres/ceres.h>

#include <algorithm>
#include <chrono>
#include <stdexcept>

#include "src/interrupt.hpp"
#include "tuning/params.hpp"
#include "tuning/residuals.hpp"

namespace ftstune {
namespace {

constexpr int kStride = 4;

struct Bounds {
  std::vector<double> lower, upper;
};
Bounds bounds_of(const TuneSpec& spec) {
  Bounds b;
  for (const TuneParameter& p : spec.parameters) {
    b.lower.push_back(parameter_variable(p, p.lower));
    b.upper.push_back(parameter_variable(p, p.upper));
  }
  return b;
}

/// Reports Ceres' iterations as progress lines.
class Progress : public ceres::IterationCallback {
 public:
  Progress(const OptimizeSettings& s, std::chrono::steady_clock::time_point t0) : s_(s), t0_(t0) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& it) override {
    if (interrupted()) return ceres::SOLVER_ABORT;  // raised as Interrupted once Ceres returns
    if (s_.progress && it.cost < best_) {
      best_ = it.cost;
      s_.progress(it.iteration, it.cost,
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count());
    }
    return ceres::SOLVER_CONTINUE;
  }

 private:
  const OptimizeSettings& s_;
  std::chrono::steady_clock::time_point t0_;
  double best_ = HUGE_VAL;
};

ceres::CostFunction* make_cost(const Problem& pb, const TuneSpec& spec, bool numeric) {
  auto* f = new TrajectoryResiduals(pb, spec);
  const int n = f->num_parameters(), m = f->num_residuals();
  if (numeric) {
    auto* c = new ceres::DynamicNumericDiffCostFunction<TrajectoryResiduals, ceres::CENTRAL>(f);
    c->AddParameterBlock(n);
    c->SetNumResiduals(m);
    return c;
  }
  auto* c = new ceres::DynamicAutoDiffCostFunction<TrajectoryResiduals, kStride>(f);
  c->AddParameterBlock(n);
  c->SetNumResiduals(m);
  return c;
}

OptimizeResult ceres_minimize(const Problem& pb, const TuneSpec& spec, bool numeric, const std::vector<double>& u0,
                              const Bounds& b, const OptimizeSettings& s) {
  OptimizeResult r;
  std::vector<double> x = u0;
  ceres::Problem problem;
  problem.AddResidualBlock(make_cost(pb, spec, numeric), nullptr, x.data());
  for (size_t i = 0; i < x.size(); ++i) {
    problem.SetParameterLowerBound(x.data(), static_cast<int>(i), b.lower[i]);
    problem.SetParameterUpperBound(x.data(), static_cast<int>(i), b.upper[i]);
  }
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = static_cast<int>(s.max_evals);
  options.max_solver_time_in_seconds = s.time_limit;
  options.function_tolerance = s.ftol_rel;
  options.parameter_tolerance = s.xtol_rel;
  options.num_threads = 1;
  options.logging_type = ceres::SILENT;
  const auto t0 = std::chrono::steady_clock::now();
  Progress progress(s, t0);
  options.callbacks.push_back(&progress);
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  throw_if_interrupted("the Ceres tuning");
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.x = x;
  r.cost = summary.final_cost;
  r.evaluations = summary.num_residual_evaluations + summary.num_jacobian_evaluations;
  r.termination = std::string("CERES_") + ceres::TerminationTypeToString(summary.termination_type);
  r.status = {summary.IsSolutionUsable() ? StatusCode::ok : StatusCode::solver_failed, summary.message};
  for (const auto& it : summary.iterations) r.history.push_back({it.iteration, it.cost, {}});
  return r;
}

/// K_scale multiplies the problem's K: the tuned problem's K already holds the factor, so
/// its bounds are rescaled to keep the tuned file loadable (its value 1 inside them).
TuneSpec rescaled_spec(const TuneSpec& spec, const std::vector<double>& u) {
  TuneSpec out = spec;
  for (size_t i = 0; i < out.parameters.size(); ++i) {
    TuneParameter& p = out.parameters[i];
    const auto t = tunable_named(p.name);
    if (t == Tunable::discrete_K_scale || t == Tunable::continuous_K_scale) {
      const double s = parameter_value(p, u[i]);
      p.lower /= s;
      p.upper /= s;
    }
  }
  return out;
}

}  // namespace

TuneResult run_tune(const Problem& pb, const TuneSpec& spec, const TuneSettings& settings) {
  TuneResult out;
  CostEvaluator ev(pb, spec, settings.threads);
  out.u0 = initial_variables(pb, spec);
  out.before = ev.evaluate(out.u0, &out.before_scenarios);
  const Bounds b = bounds_of(spec);
  const std::string& o = settings.optimizer;
  if (o.rfind("nlopt:", 0) == 0) {
    const std::function<double(const std::vector<double>&)> f = [&](const std::vector<double>& u) {
      return ev.evaluate(u).total;
    };
    out.opt = nlopt_minimize(o.substr(6), f, out.u0, b.lower, b.upper, settings.opt);
  } else if (o == "ceres" || o == "ceres:autodiff" || o == "ceres:numeric") {
    out.opt = ceres_minimize(pb, spec, o == "ceres:numeric", out.u0, b, settings.opt);
  } else {
    throw std::invalid_argument("the optimizer must be nlopt:NAME, ceres or ceres:numeric (got " + o + ")");
  }
  out.u = out.opt.usable() ? out.opt.x : out.u0;
  out.after = ev.evaluate(out.u, &out.after_scenarios);
  // never return something worse than the start (a global search may end on a worse point)
  if (!(out.after.total <= out.before.total)) {
    out.u = out.u0;
    out.after = out.before;
    out.after_scenarios = out.before_scenarios;
  }
  out.tuned = with_parameters(pb, spec, out.u);
  out.tuned_spec = rescaled_spec(spec, out.u);
  return out;
}

TuneSpec default_discrete_tuning(const Problem& pb) {
  TuneSpec t;
  t.scheme = Scheme::discrete;
  const DiscreteGains& d = pb.discrete;
  t.parameters = {{"discrete.kl", std::min(0.005, d.kl), 1.0, true},
                  {"discrete.Gamma", std::min(1e-3, d.Gamma), std::max(10.0, d.Gamma), true},
                  {"discrete.beta", std::min(1e-3, d.beta), std::max(1.0, d.beta), true},
                  {"discrete.kappa", std::min(1e-3, d.kappa), std::max(1.0, d.kappa), true}};
  t.weights.position = 1.0;
  t.weights.attitude = 0.1;
  t.weights.terminal = 100.0;
  t.weights.actuator = 1000.0;
  t.weights.torque_max = 9.5;
  return t;
}

bool least_squares_cost(const Problem& pb, const TuneSpec& spec, const std::vector<double>& u, double& cost) {
  const TrajectoryResiduals f(pb, spec);
  std::vector<double> r(static_cast<size_t>(f.num_residuals()));
  const double* p[] = {u.data()};
  if (!f(p, r.data())) return false;
  cost = 0;
  for (double x : r) cost += 0.5 * x * x;
  return true;
}

bool least_squares_cost_gradient(const Problem& pb, const TuneSpec& spec, const std::vector<double>& u, double& cost,
                                 std::vector<double>& gradient) {
  std::unique_ptr<ceres::CostFunction> c(make_cost(pb, spec, false));
  const int m = c->num_residuals(), n = static_cast<int>(u.size());
  std::vector<double> r(static_cast<size_t>(m)), J(static_cast<size_t>(m) * n);
  const double* p[] = {u.data()};
  double* jac[] = {J.data()};
  if (!c->Evaluate(p, r.data(), jac)) return false;
  cost = 0;
  gradient.assign(static_cast<size_t>(n), 0.0);
  for (int i = 0; i < m; ++i) {
    cost += 0.5 * r[i] * r[i];
    for (int j = 0; j < n; ++j) gradient[j] += J[static_cast<size_t>(i) * n + j] * r[i];
  }
  return true;
}

}  // namespace ftstune
