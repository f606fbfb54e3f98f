// Tuning against hard requirements: a constrained optimum found at the root of
// its active constraint (located independently by bisection on direct rollouts), every
// returned feasible result re-simulated against every requirement, infeasible requirements
// reported as such, optimisers that cannot take constraints refused, and Pareto points
// mutually non-dominated and replaying from their problem files.
#include <catch2/catch.hpp>
#include <cmath>

#include "src/problem_io.hpp"
#include "src/rollout.hpp"
#include "src/run_summary.hpp"
#include "tuning/cost.hpp"
#include "tuning/params.hpp"
#include "tuning/requirements.hpp"
#include "tuning/tune_spec.hpp"
#include "tuning/tuner.hpp"

using namespace ftstune;

namespace {
const std::string kTune = std::string(FTSTUNE_SOURCE_DIR) + "/problems/paper-helix-tune.toml";

// One gain (k_l, log scale), cost = ∫|b̃|² (falls as k_l grows), and the hard requirement
// max_torque <= bound (rises with k_l): the constrained optimum is the k_l where the peak
// torque meets the bound.
TuningProblem one_gain(double torque_bound) {
  TuningProblem tp = load_tuning_problem(kTune, {"discrete.kl=0.1"});
  TuneSpec& s = tp.tune;
  s.parameters = {{"discrete.kl", 0.02, 1.0, true}};
  s.weights = CostWeights{};
  s.weights.position = 1;
  Requirement r;
  r.figure = RequirementFigure::max_torque;
  r.relation = Relation::at_most;
  r.bound = torque_bound;
  s.requirements = {r};
  return tp;
}

/// The closed loop's summary at k_l, by a direct rollout (not through the tuner).
RunSummary run_at(const Problem& pb, double kl) {
  Problem p = pb;
  p.discrete.kl = kl;
  RolloutWorkspace<double> ws;
  ws.prepare(p);
  const RolloutResult res = rollout(p, Scheme::discrete, ws);
  return summarize(p, Scheme::discrete, res, ws, CostWeights{}.settle_tol);
}

TuneSettings cobyla(int evals = 400) {
  TuneSettings ts;
  ts.optimizer = "nlopt:LN_COBYLA";
  ts.opt.max_evals = evals;
  ts.opt.xtol_rel = 1e-10;
  ts.opt.ftol_rel = 1e-12;
  return ts;
}
}  // namespace

TEST_CASE("a known constrained optimum: k_l at the root of max_torque(k_l) = bound", "[tuning][requirements]") {
  const TuningProblem base = one_gain(0);
  // the figures are monotone over the box (checked on a grid), so the optimum is the root
  const double lo = 0.02, hi = 1.0;
  double prev_torque = -1, prev_cost = HUGE_VAL;
  for (int i = 0; i <= 40; ++i) {
    const double kl = lo * std::pow(hi / lo, i / 40.0);
    const RunSummary s = run_at(base.problem, kl);
    REQUIRE(s.result.ok());
    CHECK(s.max_torque > prev_torque);
    prev_torque = s.max_torque;
    TuningProblem tp = one_gain(0);
    CostEvaluator ev(tp.problem, tp.tune, 1);
    const double c = ev.evaluate({std::log(kl)}).total;
    CHECK(c <= prev_cost);
    prev_cost = c;
  }
  const double f_lo = run_at(base.problem, lo).max_torque, f_hi = run_at(base.problem, hi).max_torque;
  REQUIRE(f_hi > f_lo + 0.5);
  const double bound = 0.5 * (f_lo + f_hi);
  double a = lo, b = hi;  // bisection on the rollout alone
  for (int i = 0; i < 60; ++i) {
    const double m = std::sqrt(a * b);
    (run_at(base.problem, m).max_torque <= bound ? a : b) = m;
  }
  const double kl_star = a;

  const TuningProblem tp = one_gain(bound);
  const TuneResult r = run_tune(tp.problem, tp.tune, cobyla());
  REQUIRE(r.requirements.size() == 1);
  CHECK(r.feasible());
  CHECK(r.requirements[0].binds);
  CHECK(r.tuned.discrete.kl == Approx(kl_star).epsilon(1e-3));
  CHECK(run_at(base.problem, r.tuned.discrete.kl).max_torque <= bound);
}

TEST_CASE("every requirement holds on re-simulating a feasible result, and binds where active",
          "[tuning][requirements]") {
  TuningProblem tp = load_tuning_problem(kTune);
  TuneSpec& s = tp.tune;
  s.weights = CostWeights{};
  s.weights.effort = 1;
  auto req = [](RequirementFigure f, Relation rel, double bound) {
    Requirement r;
    r.figure = f;
    r.relation = rel;
    r.bound = bound;
    return r;
  };
  s.requirements = {req(RequirementFigure::settling_time, Relation::at_most, 1.5),
                    req(RequirementFigure::max_torque, Relation::at_most, 10),
                    req(RequirementFigure::min_thrust, Relation::at_least, 0)};
  TuneSettings ts;  // the default for requirements: AUGLAG around SBPLX
  ts.optimizer = "nlopt:AUGLAG";
  ts.opt.local = "LN_SBPLX";
  ts.opt.max_evals = 2000;
  const TuneResult r = run_tune(tp.problem, s, ts);
  REQUIRE(r.requirements.size() == 3);
  REQUIRE(r.feasible());
  // an independent re-simulation of the tuned problem
  RolloutWorkspace<double> ws;
  ws.prepare(r.tuned);
  const RolloutResult res = rollout(r.tuned, Scheme::discrete, ws);
  const RunSummary sum = summarize(r.tuned, Scheme::discrete, res, ws, s.weights.settle_tol);
  REQUIRE(sum.settling_time);
  CHECK(*sum.settling_time <= 1.5);
  CHECK(sum.max_torque <= 10);
  CHECK(sum.min_thrust >= 0);
  CHECK(r.requirements[0].value == Approx(*sum.settling_time));
  CHECK(r.requirements[1].value == Approx(sum.max_torque));
  // "binds": within 1 % of the bound (|bound|, or 1 at a bound of 0)
  for (const RequirementCheck& c : r.requirements)
    CHECK(c.binds == (std::fabs(c.value - c.bound) <= 0.01 * (c.bound != 0 ? std::fabs(c.bound) : 1.0)));
  CHECK(r.after.terms[kEffort] < r.before.terms[kEffort]);
}

TEST_CASE("infeasible requirements: the least violating point, reported as not met", "[tuning][requirements]") {
  TuningProblem tp = load_tuning_problem(kTune);
  Requirement r;
  r.figure = RequirementFigure::settling_time;
  r.bound = 0.05;  // 5 steps from 1 m away: impossible within the thrust the box allows
  Requirement t;
  t.figure = RequirementFigure::max_thrust;
  t.bound = 78.48;
  tp.tune.requirements = {r, t};
  const TuneResult res = run_tune(tp.problem, tp.tune, cobyla(60));
  CHECK_FALSE(res.feasible());
  CHECK_FALSE(res.requirements[0].holds);
  CHECK(res.requirements[0].name.find("settling_time <= 0.05") != std::string::npos);
}

TEST_CASE("optimisers that cannot take requirements are refused by name", "[tuning][requirements]") {
  TuningProblem tp = one_gain(50);
  TuneSettings ts = cobyla(5);
  ts.optimizer = "ceres";
  CHECK_THROWS_WITH(run_tune(tp.problem, tp.tune, ts), Catch::Contains("takes no constraints"));
  ts.optimizer = "nlopt:LN_BOBYQA";
  CHECK_THROWS_WITH(run_tune(tp.problem, tp.tune, ts), Catch::Contains("LN_COBYLA"));
  ts.optimizer = "nlopt:LN_SBPLX";
  CHECK_THROWS_WITH(run_tune(tp.problem, tp.tune, ts), Catch::Contains("cannot take inequality constraints"));
  ts.optimizer = "nlopt:AUGLAG";  // around a local algorithm: accepted
  ts.opt.local = "LN_SBPLX";
  CHECK_NOTHROW(run_tune(tp.problem, tp.tune, ts));
}

TEST_CASE("multistart is seeded: the same seed gives the same result, and it is no worse than one start",
          "[tuning][requirements]") {
  TuningProblem tp = one_gain(50);
  TuneSettings ts = cobyla(40);
  const TuneResult one = run_tune(tp.problem, tp.tune, ts);
  ts.multistart = 3;
  const TuneResult a = run_tune(tp.problem, tp.tune, ts), b = run_tune(tp.problem, tp.tune, ts);
  CHECK(a.u == b.u);
  CHECK(a.opt.evaluations > one.opt.evaluations);
  REQUIRE(a.feasible());
  REQUIRE(one.feasible());
  CHECK(a.after.total <= one.after.total);
}

TEST_CASE("Pareto points are feasible, mutually non-dominated and replay from their problem files",
          "[tuning][requirements]") {
  TuningProblem tp = load_tuning_problem(kTune);
  TuneSpec& s = tp.tune;
  s.parameters = {{"discrete.kl", 0.02, 1.0, true}, {"discrete.Gamma", 0.01, 1.0, true}};
  Requirement t;
  t.figure = RequirementFigure::max_torque;
  t.bound = 10;
  s.requirements = {t};
  const ParetoResult r = pareto_front(tp.problem, s, cobyla(80), kEffort, kPosition, 5);
  CHECK(r.candidates == 5);
  REQUIRE(r.points.size() >= 2);
  for (size_t i = 0; i < r.points.size(); ++i) {
    const ParetoPoint& p = r.points[i];
    CHECK(p.feasible);
    for (const auto& c : p.requirements) CHECK(c.holds);
    for (size_t j = 0; j < r.points.size(); ++j)
      if (j != i) {
        const ParetoPoint& q = r.points[j];
        CHECK_FALSE((q.a <= p.a && q.b <= p.b && (q.a < p.a || q.b < p.b)));
      }
    if (i > 0) CHECK(p.a >= r.points[i - 1].a);  // sorted by A, so B falls
    if (i > 0) CHECK(p.b <= r.points[i - 1].b);
    // the point's problem file replays its two goals
    const TuningProblem back =
        parse_tuning_problem(problem_to_toml(p.problem) + tune_to_toml(p.tuned_spec, p.problem), "point.toml");
    TuneSpec raw = back.tune;
    raw.parameters.clear();
    raw.weights.position = raw.weights.effort = 1;
    raw.weights.attitude = raw.weights.settling = raw.weights.terminal = raw.weights.actuator = raw.weights.lyapunov = 0;
    CostEvaluator ev(back.problem, raw, 1);
    const CostBreakdown c = ev.evaluate({});
    CHECK(c.terms[kEffort] == Approx(p.a).epsilon(1e-12));
    CHECK(c.terms[kPosition] == Approx(p.b).epsilon(1e-12));
  }
}

TEST_CASE("[[tune.requirement]] is read, checked and written back", "[tuning][requirements][problem]") {
  const std::string extra =
      "\n[[tune.requirement]]\nfigure = \"dV_max\"\nfunction = \"V_att\"\nrelation = \"<=\"\nbound = 1e-10\nover = "
      "\"worst\"\n";
  TuningProblem tp = load_tuning_problem(kTune);
  const std::string text = problem_to_toml(tp.problem) + tune_to_toml(tp.tune, tp.problem) + extra;
  const TuningProblem a = parse_tuning_problem(text, "a.toml");
  REQUIRE(a.tune.requirements.size() == 1);
  CHECK(a.tune.requirements[0].function == LyapunovFunction::V_att);
  CHECK(a.tune.requirements[0].over == ScenarioAggregate::worst);
  const TuningProblem b = parse_tuning_problem(problem_to_toml(a.problem) + tune_to_toml(a.tune, a.problem), "b.toml");
  REQUIRE(b.tune.requirements.size() == 1);
  CHECK(b.tune.requirements[0].bound == 1e-10);
  const std::string bad = problem_to_toml(tp.problem) + tune_to_toml(tp.tune, tp.problem) +
                          "\n[[tune.requirement]]\nfigure = \"max_thrust\"\nrelation = \"==\"\nbound = 3\n";
  CHECK_THROWS_WITH(parse_tuning_problem(bad, "c.toml"), Catch::Contains("tune.requirement[0].relation"));
  const std::string count = problem_to_toml(tp.problem) + tune_to_toml(tp.tune, tp.problem) +
                            "\n[[tune.requirement]]\nfigure = \"significant_increments\"\nbound = 0.5\n";
  CHECK_THROWS_WITH(parse_tuning_problem(count, "d.toml"), Catch::Contains("whole number"));
}
