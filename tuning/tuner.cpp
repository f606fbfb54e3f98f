#include "tuning/tuner.hpp"
#include "src/errors.hpp"
#include "src/schema.hpp"  // shorten

#include <ceres/ceres.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "src/interrupt.hpp"
#include "src/random.hpp"
#include "tuning/params.hpp"
#include "tuning/population.hpp"
#include "tuning/requirements.hpp"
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

/// The starting points of a search: the problem's own values, then multistart − 1 points drawn
/// uniformly in the box of the optimiser's variables from (seed, start) alone.
std::vector<std::vector<double>> start_points(const std::vector<double>& u0, const Bounds& b, int multistart,
                                              std::uint64_t seed) {
  std::vector<std::vector<double>> out = {u0};
  for (int i = 1; i < multistart; ++i) {
    CounterRng rng(seed, 0x5354415254ULL, static_cast<std::uint64_t>(i));  // "START"
    std::vector<double> u(u0.size());
    for (size_t j = 0; j < u.size(); ++j) u[j] = b.lower[j] + (b.upper[j] - b.lower[j]) * rng.uniform();
    out.push_back(u);
  }
  return out;
}

/// Every point a constrained search evaluated, with its cost and its largest constraint value,
/// so that the best feasible one (NLopt does not track feasibility) is known; the last point
/// is cached, since NLopt asks for the objective and the constraints of a point separately.
class ConstrainedLedger {
 public:
  /// eval(u, cost, g): the cost and the m constraint values g (≤ 0 holds) at u.
  using Eval = std::function<void(const std::vector<double>& u, double& cost, double* g)>;
  ConstrainedLedger(int m, Eval eval) : m_(m), eval_(std::move(eval)) {}
  int constraints() const { return m_; }
  double cost(const std::vector<double>& u) { return at(u).cost; }
  void constraints(const std::vector<double>& u, double* g) {
    const Point& p = at(u);
    std::copy(p.g.begin(), p.g.end(), g);
  }
  /// The lowest cost among the feasible points (max g <= 0), else the least violating one.
  std::vector<double> best() const {
    const Point* pick = nullptr;
    for (const Point& p : seen_) {
      const bool feasible = p.violation <= 0, pick_feasible = pick && pick->violation <= 0;
      if (!pick || (feasible && !pick_feasible) || (feasible && p.cost < pick->cost) ||
          (!feasible && !pick_feasible && p.violation < pick->violation))
        pick = &p;
    }
    return pick ? pick->u : std::vector<double>{};
  }

 private:
  struct Point {
    std::vector<double> u;
    double cost = 0, violation = 0;
    std::vector<double> g;
  };
  const Point& at(const std::vector<double>& u) {
    if (!seen_.empty() && seen_.back().u == u) return seen_.back();
    Point p;
    p.u = u;
    p.g.assign(static_cast<size_t>(m_), 0.0);
    eval_(u, p.cost, p.g.data());
    p.violation = m_ > 0 ? *std::max_element(p.g.begin(), p.g.end()) : 0.0;
    seen_.push_back(std::move(p));
    return seen_.back();
  }
  int m_ = 0;
  Eval eval_;
  std::vector<Point> seen_;
};

/// Folds the result of one start into the combined one (evaluations, time, history); `better`
/// says whether this start's point replaces the best so far.
void merge_start(OptimizeResult& all, const OptimizeResult& r, bool better, int start, int starts) {
  const long offset = all.evaluations;
  all.evaluations += r.evaluations;
  all.seconds += r.seconds;
  for (HistoryEntry h : r.history) {
    h.evaluation += offset;
    all.history.push_back(std::move(h));
  }
  if (better) {
    all.x = r.x;
    all.cost = r.cost;
    all.status = r.status;
    all.termination = starts > 1 ? r.termination + " (start " + std::to_string(start + 1) + " of " +
                                       std::to_string(starts) + ")"
                                 : r.termination;
  }
}

/// A multistart search (NLopt with the ledger's constraints when it has any, or Ceres) from
/// the starts; the combined result, and the point it picked (the best feasible one when
/// constrained).
struct SearchOutcome {
  OptimizeResult opt;
  std::vector<double> u;
};
SearchOutcome multistart_search(const Problem& pb, const TuneSpec& spec, const TuneSettings& settings,
                                const std::vector<std::vector<double>>& starts, const Bounds& b,
                                ConstrainedLedger& ledger, const std::function<double(const std::vector<double>&)>& f) {
  const std::string& o = settings.optimizer;
  const bool nlopt = o.rfind("nlopt:", 0) == 0;
  InequalityConstraints constraints;
  constraints.m = ledger.constraints();
  constraints.eval = [&](const std::vector<double>& u, double* g) { ledger.constraints(u, g); };
  SearchOutcome out;
  for (size_t i = 0; i < starts.size(); ++i) {
    OptimizeSettings os = settings.opt;
    os.seed = settings.opt.seed + i;
    const OptimizeResult r = nlopt ? nlopt_minimize(o.substr(6), f, starts[i], b.lower, b.upper, os,
                                                    constraints.m > 0 ? &constraints : nullptr)
                                   : ceres_minimize(pb, spec, o == "ceres:numeric", starts[i], b, os);
    const bool better = i == 0 || (r.usable() && (!out.opt.usable() || r.cost < out.opt.cost));
    merge_start(out.opt, r, better, static_cast<int>(i), static_cast<int>(starts.size()));
  }
  out.u = constraints.m > 0 ? ledger.best() : out.opt.usable() ? out.opt.x : starts[0];
  if (out.u.size() != starts[0].size()) out.u = starts[0];  // no point was evaluated (the optimiser failed at once)
  return out;
}

}  // namespace

std::string optimizer_rule(const std::string& o, const std::string& local) {
  const std::string shown = shorten(o, 40);
  if (o.rfind("nlopt:", 0) == 0) {
    if (std::string r = nlopt_algorithm_rule(o.substr(6)); !r.empty()) return "the optimizer " + shown + ": " + r;
  } else if (!(o == "ceres" || o == "ceres:autodiff" || o == "ceres:numeric")) {
    return "the optimizer must be nlopt:NAME, ceres or ceres:numeric (got " + shown + ")";
  }
  if (!local.empty())
    if (std::string r = nlopt_algorithm_rule(local); !r.empty()) return "the local optimizer (--local): " + r;
  return "";
}

namespace {

void check_optimizer(const TuneSettings& settings, bool constrained) {
  const std::string& o = settings.optimizer;
  const bool ceres = o == "ceres" || o == "ceres:autodiff" || o == "ceres:numeric";
  if (const std::string rule = optimizer_rule(o, settings.opt.local); !rule.empty()) throw UsageError(rule);
  if (constrained && ceres)
    throw UsageError(
        "Ceres minimises a sum of squares and takes no constraints ([[tune.requirement]], --pareto): use "
        "nlopt:LN_COBYLA, nlopt:GN_ISRES or nlopt:AUGLAG (with --local, e.g. LN_SBPLX)");
  if (settings.multistart < 1) throw UsageError("multistart must be >= 1");
}

void check_population(const Problem& pb, const TuneSpec& spec, const TuneSettings& settings) {
  for (const Requirement& r : spec.requirements) {
    if (r.figure != RequirementFigure::failure_probability_upper) continue;
    if (!settings.population)
      throw UsageError(
          "a failure_probability_upper requirement needs the population it is over: a [campaign] section");
    check_population_lanes(pb, *settings.population);  // e.g. a bad FTSTUNE_SIMD_ISA: before any evaluation
  }
}

/// The population figure (failure_probability_upper) at the gains u: the candidate problem is
/// built only when a requirement asks for it (not on every evaluation of the others).
PopulationFigure population_at(const Problem& pb, const TuneSpec& spec, const std::vector<double>& u,
                               const TuneSettings& settings) {
  if (!settings.population) return {};
  return [&pb, &spec, &u, &settings](const Requirement& r) {
    return failure_probability_upper(with_parameters(pb, spec, u), *settings.population, r.samples, settings.threads);
  };
}

/// The requirements re-simulated at the problem's own gains.
std::vector<RequirementCheck> recheck(const Problem& tuned, const TuneSpec& spec, const TuneSettings& settings) {
  std::vector<RunSummary> runs;
  CostEvaluator check(tuned, TuneSpec{spec.scheme, {}, spec.weights, spec.scenarios, spec.worst_case, {}}, 1);
  check.evaluate({}, nullptr, &runs);
  PopulationFigure figure;
  if (settings.population)
    figure = [&](const Requirement& r) {
      return failure_probability_upper(tuned, *settings.population, r.samples, settings.threads);
    };
  return check_requirements(spec, tuning_scenarios(tuned, spec), runs, figure);
}

}  // namespace

TuneResult run_tune(const Problem& pb, const TuneSpec& spec, const TuneSettings& settings) {
  const bool constrained = !spec.requirements.empty();
  check_optimizer(settings, constrained);
  check_population(pb, spec, settings);
  TuneResult out;
  CostEvaluator ev(pb, spec, settings.threads);
  out.u0 = initial_variables(pb, spec);
  out.before = ev.evaluate(out.u0, &out.before_scenarios);
  const Bounds b = bounds_of(spec);
  ConstrainedLedger ledger(constraint_count(spec, ev.scenarios().size()),
                           [&](const std::vector<double>& u, double& cost, double* g) {
                             std::vector<RunSummary> runs;
                             cost = ev.evaluate(u, nullptr, &runs).total;
                             requirement_constraints(spec, runs, g, population_at(pb, spec, u, settings));
                           });
  // the best point evaluated so far, for an interrupted search (never a point whose evaluation
  // the signal cut short: its cost is not a number)
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<double> best_u = out.u0;
  double best_cost = out.before.total;
  long evaluations = 0;
  const std::function<double(const std::vector<double>&)> f = [&](const std::vector<double>& u) {
    const double c = constrained ? ledger.cost(u) : ev.evaluate(u).total;
    ++evaluations;
    if (!interrupted() && std::isfinite(c) && c < best_cost && !constrained) best_cost = c, best_u = u;
    return c;
  };
  try {
    const SearchOutcome found = multistart_search(
        pb, spec, settings, start_points(out.u0, b, settings.multistart, settings.opt.seed), b, ledger, f);
    out.opt = found.opt;
    out.u = found.u;
  } catch (const Interrupted&) {
    if (!settings.keep_best_on_interrupt) throw;
    out.interrupted = interrupt_signal().exchange(0);  // the best point is re-simulated below
    out.u = best_u;  // with requirements: the start (the ledger's pick needs a finished search)
    out.opt.evaluations = evaluations;
    out.opt.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    out.opt.termination = "INTERRUPTED";
    out.opt.status = Status(StatusCode::ok, "interrupted by signal " + std::to_string(out.interrupted) +
                                                ": the best point evaluated so far");
  }
  out.after = ev.evaluate(out.u, &out.after_scenarios);
  // never return something worse than the start (a global search may end on a worse point);
  // with requirements the pick is the best feasible point, which may cost more than the start
  if (!constrained && !(out.after.total <= out.before.total)) {
    out.u = out.u0;
    out.after = out.before;
    out.after_scenarios = out.before_scenarios;
  }
  out.tuned = with_parameters(pb, spec, out.u);
  out.tuned_spec = rescaled_spec(spec, out.u);
  if (constrained) out.requirements = recheck(out.tuned, spec, settings);
  return out;
}

ParetoResult pareto_front(const Problem& pb, const TuneSpec& spec, const TuneSettings& settings, int goal_a, int goal_b,
                          int points) {
  check_optimizer(settings, true);
  check_population(pb, spec, settings);
  if (goal_a == goal_b || goal_a < 0 || goal_b < 0 || goal_a >= kPenalty || goal_b >= kPenalty)
    throw UsageError("--pareto needs two different cost terms");
  if (points < 2) throw UsageError("--points must be >= 2");
  // one evaluator gives both raw terms: every weight 0 but the two goals' (1)
  TuneSpec two = spec;
  two.worst_case = false;
  CostWeights& w = two.weights;
  w.position = w.attitude = w.effort = w.settling = w.terminal = w.actuator = w.lyapunov = 0;
  double* weight[] = {&w.position, &w.attitude, &w.effort, &w.settling, &w.terminal, &w.actuator, &w.lyapunov};
  *weight[goal_a] = *weight[goal_b] = 1;
  CostEvaluator ev(pb, two, settings.threads);
  const Bounds b = bounds_of(spec);
  const std::vector<double> u0 = initial_variables(pb, spec);
  const int m = constraint_count(spec, ev.scenarios().size());
  ParetoResult out;
  out.goal_a = goal_a;
  out.goal_b = goal_b;
  // minimise `goal` under the requirements and, if `epsilon` is finite, goal_b <= epsilon
  auto solve = [&](int goal, double epsilon, double scale) {
    const bool bounded = std::isfinite(epsilon);
    ConstrainedLedger ledger(m + (bounded ? 1 : 0), [&](const std::vector<double>& u, double& cost, double* g) {
      std::vector<RunSummary> runs;
      const CostBreakdown c = ev.evaluate(u, nullptr, &runs);
      cost = c.status == StatusCode::ok ? c.terms[goal] : c.total;  // a failed run costs the penalty
      requirement_constraints(spec, runs, g, population_at(pb, spec, u, settings));
      if (bounded) g[m] = c.status == StatusCode::ok ? (c.terms[goal_b] - epsilon) / scale : 1e3;
    });
    const std::function<double(const std::vector<double>&)> f = [&](const std::vector<double>& u) { return ledger.cost(u); };
    const SearchOutcome found =
        multistart_search(pb, spec, settings, start_points(u0, b, settings.multistart, settings.opt.seed), b, ledger, f);
    ParetoPoint p;
    p.u = found.u;
    p.epsilon = epsilon;
    std::vector<CostBreakdown> per;
    const CostBreakdown c = ev.evaluate(p.u, &per);
    p.a = c.terms[goal_a];
    p.b = c.terms[goal_b];
    p.problem = with_parameters(pb, spec, p.u);
    p.tuned_spec = rescaled_spec(spec, p.u);
    p.requirements = recheck(p.problem, spec, settings);
    p.feasible = c.status == StatusCode::ok && (!bounded || p.b <= epsilon * (1 + 1e-9));
    for (const auto& r : p.requirements) p.feasible = p.feasible && r.holds;
    p.evaluations = found.opt.evaluations;
    return p;
  };
  const ParetoPoint best_a = solve(goal_a, HUGE_VAL, 1), best_b = solve(goal_b, HUGE_VAL, 1);
  const double b_hi = best_a.b, b_lo = best_b.b;
  const double scale = std::max(std::fabs(b_hi - b_lo), 1e-12 * std::max(1.0, std::fabs(b_hi)));
  std::vector<ParetoPoint> all = {best_a};
  for (int i = 1; i + 1 < points; ++i) {
    throw_if_interrupted("the Pareto sweep");
    const double eps = b_hi - (b_hi - b_lo) * i / (points - 1);  // from A's optimum towards B's
    all.push_back(solve(goal_a, eps, scale));
  }
  all.push_back(best_b);
  // keep the feasible points no other feasible point dominates (A and B both no larger, one smaller)
  for (size_t i = 0; i < all.size(); ++i) {
    if (!all[i].feasible) continue;
    bool dominated = false;
    for (size_t j = 0; j < all.size() && !dominated; ++j)
      dominated = j != i && all[j].feasible && all[j].a <= all[i].a && all[j].b <= all[i].b &&
                  (all[j].a < all[i].a || all[j].b < all[i].b);
    for (const ParetoPoint& q : out.points) dominated = dominated || (q.a == all[i].a && q.b == all[i].b);
    if (!dominated) out.points.push_back(all[i]);
  }
  out.candidates = static_cast<int>(all.size());
  std::sort(out.points.begin(), out.points.end(), [](const ParetoPoint& x, const ParetoPoint& y) { return x.a < y.a; });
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
