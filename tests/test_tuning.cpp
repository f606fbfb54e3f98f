// Tuning: a known optimum found by NLopt and by Ceres, the autodiff gradient of the
// least-squares cost against central differences, finite penalties for diverging
// candidates, seeds, thread counts, and the written problem reproducing its cost.
#include <ceres/ceres.h>

#include <catch2/catch.hpp>

#include "batch/batch_rollout.hpp"
#include <cmath>

#include "tuning/cost.hpp"
#include "src/optimize.hpp"
#include "tuning/params.hpp"
#include "src/problem_io.hpp"
#include "tuning/tune_spec.hpp"
#include "tuning/tuner.hpp"

using namespace ftstune;

namespace {
const std::string kTune = std::string(FTSTUNE_SOURCE_DIR) + "/problems/paper-helix-tune.toml";
const std::string kRobust = std::string(FTSTUNE_SOURCE_DIR) + "/problems/paper-helix-tune-robust.toml";

// Fully actuated translational loop at the origin: l_1 = L_0 l_0 with L_0 = (a_0 − κ)/(a_0 + κ),
// and l_0 does not depend on κ, so |l_1| has its unique minimum 0 at κ* = a_0 = (l_0ᵀl_0)^q.
Problem kappa_problem() {
  Problem pb;
  pb.scenario.reference.kind = TrajectoryKind::hover;
  pb.scenario.reference.point = Vec3d::Zero();
  pb.scenario.b0 = Vec3d(0.6, -0.3, 0.2);
  pb.scenario.v0 = Vec3d(0.1, 0.2, -0.1);
  pb.scenario.tf = 2 * pb.scenario.dt;
  pb.options.coupling = Coupling::fully_actuated;
  return pb;
}

struct KappaResidual {
  Problem pb;
  template <class T>
  bool operator()(const T* kappa, T* r) const {
    DiscreteGainsT<T> g = pb.discrete.cast<T>();
    g.kappa = kappa[0];
    RolloutWorkspace<T> ws;
    ws.prepare(pb);
    if (rollout<T>(closed_loop_model<T>(pb, Scheme::discrete, pb.plant.cast<T>(), g, pb.continuous.cast<T>()),
                   initial_state<T>(pb), ws)
            .status != StatusCode::ok)
      return false;
    for (int i = 0; i < 3; ++i) r[i] = ws.rows[1].l(i);
    return true;
  }
};
}  // namespace

TEST_CASE("a known optimum: NLopt and Ceres both find kappa* = (l_0^T l_0)^q", "[tuning]") {
  const Problem pb = kappa_problem();
  RolloutWorkspace<double> ws;
  ws.prepare(pb);
  REQUIRE(rollout(pb, Scheme::discrete, ws).status == StatusCode::ok);
  const double kappa_star = std::pow(ws.rows[0].l.squaredNorm(), pb.discrete.q());
  const KappaResidual f{pb};
  const std::function<double(const std::vector<double>&)> obj = [&](const std::vector<double>& u) {
    double r[3];
    const double kappa = std::exp(u[0]);
    if (!f(&kappa, r)) return 1e6;
    return r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
  };
  OptimizeSettings s;
  s.max_evals = 500;
  s.xtol_rel = 1e-12;
  s.ftol_rel = 0;
  for (const char* alg : {"LN_BOBYQA", "LN_SBPLX"}) {
    const OptimizeResult r = nlopt_minimize(alg, obj, {std::log(0.01)}, {std::log(1e-4)}, {std::log(1.0)}, s);
    INFO(alg << ": kappa " << std::exp(r.x[0]) << " vs " << kappa_star << ", " << r.termination);
    CHECK(r.usable());
    CHECK(std::exp(r.x[0]) == Approx(kappa_star).epsilon(1e-6));
  }
  double kappa = 0.01;
  ceres::Problem problem;
  problem.AddResidualBlock(new ceres::AutoDiffCostFunction<KappaResidual, 3, 1>(new KappaResidual{pb}), nullptr, &kappa);
  problem.SetParameterLowerBound(&kappa, 0, 1e-6);
  ceres::Solver::Options options;
  options.parameter_tolerance = 1e-14;
  options.function_tolerance = 1e-20;
  options.gradient_tolerance = 1e-20;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  INFO(summary.BriefReport());
  CHECK(summary.IsSolutionUsable());
  CHECK(kappa == Approx(kappa_star).epsilon(1e-6));
}

TEST_CASE("autodiff gradient of the least-squares cost = central differences, including tiny errors", "[tuning][jet]") {
  const TuningProblem tp = load_tuning_problem(kTune);
  const Problem& pb = tp.problem;
  const TuneSpec& spec = tp.tune;
  const std::vector<double> u0 = initial_variables(pb, spec);
  // the paper's gains; a tracking point (kl = 0.9: errors ~1e-9 at T); and a mixed one
  std::vector<std::vector<double>> points = {u0, u0, u0};
  points[1][0] = std::log(0.9);
  points[2] = {std::log(0.3), std::log(0.5), std::log(0.02), std::log(0.006)};  // (kappa = 0.05 diverges)
  for (const auto& u : points) {
    double cost = 0;
    std::vector<double> g;
    INFO("point u = " << u[0] << ", " << u[1] << ", " << u[2] << ", " << u[3]);
    REQUIRE(least_squares_cost_gradient(pb, spec, u, cost, g));
    double gmax = 0;
    for (double x : g) {
      CHECK(std::isfinite(x));
      gmax = std::max(gmax, std::fabs(x));
    }
    for (size_t i = 0; i < u.size(); ++i) {
      const double h = 1e-5;
      std::vector<double> up = u, um = u;
      up[i] += h;
      um[i] -= h;
      double cp = 0, cm = 0;
      REQUIRE(least_squares_cost(pb, spec, up, cp));
      REQUIRE(least_squares_cost(pb, spec, um, cm));
      const double fd = (cp - cm) / (2 * h);
      INFO("u = " << u[0] << "..., component " << i << ": autodiff " << g[i] << ", central " << fd);
      CHECK(std::fabs(g[i] - fd) <= 1e-6 * std::max(std::fabs(fd), gmax));
    }
  }
}

TEST_CASE("a diverging candidate gets the finite penalty and the optimiser never sees NaN", "[tuning]") {
  TuningProblem tp = load_tuning_problem(kTune, {"scenario.dt=0.1", "scenario.tf=50", "options.max_position_error=100"});
  const Problem& pb = tp.problem;
  tp.tune.scheme = Scheme::continuous;
  tp.tune.parameters = {{"continuous.kt", 0.1, 100.0, true}};
  CostEvaluator ev(pb, tp.tune, 1);
  const CostBreakdown c = ev.evaluate({std::log(40.0)});
  CHECK(c.status != StatusCode::ok);
  CHECK(std::isfinite(c.total));
  CHECK(c.total >= tp.tune.weights.divergence_penalty);
  CHECK(c.terms[kPenalty] == c.total);
  double cost = 0;
  CHECK_FALSE(least_squares_cost(pb, tp.tune, {std::log(40.0)}, cost));  // Ceres sees an infeasible point
  // graded: failing later costs less
  const CostBreakdown c2 = ev.evaluate({std::log(8.0)});
  REQUIRE(c2.status != StatusCode::ok);  // kt = 8 also diverges at this dt, later than kt = 40
  CHECK(c2.total <= c.total);
}

TEST_CASE("same seed same result and the thread count does not change costs", "[tuning]") {
  const TuningProblem tp = load_tuning_problem(kTune);
  TuneSettings ts;
  ts.optimizer = "nlopt:GN_CRS2_LM";
  ts.opt.max_evals = 150;
  ts.opt.seed = 7;
  const TuneResult a = run_tune(tp.problem, tp.tune, ts), b = run_tune(tp.problem, tp.tune, ts);
  REQUIRE(a.opt.history.size() == b.opt.history.size());
  CHECK(a.u == b.u);
  CHECK(a.after.total == b.after.total);
  bool same_history = true;
  for (size_t i = 0; i < a.opt.history.size(); ++i) same_history = same_history && a.opt.history[i].x == b.opt.history[i].x;
  CHECK(same_history);
  ts.opt.seed = 8;
  const TuneResult c = run_tune(tp.problem, tp.tune, ts);
  CHECK(c.opt.history[1].x != a.opt.history[1].x);

  const TuningProblem robust = load_tuning_problem(kRobust);
  CostEvaluator one(robust.problem, robust.tune, 1), two(robust.problem, robust.tune, 2);
  const std::vector<double> u = initial_variables(robust.problem, robust.tune);
  std::vector<CostBreakdown> s1, s2;
  const CostBreakdown c1 = one.evaluate(u, &s1), c2 = two.evaluate(u, &s2);
  CHECK(s1.size() == 3);
  CHECK(c1.total == c2.total);
  for (size_t i = 0; i < s1.size(); ++i) CHECK(s1[i].total == s2[i].total);
}

TEST_CASE("the written problem file loads and reproduces the reported cost", "[tuning]") {
  const TuningProblem tp = load_tuning_problem(kTune);
  TuneSettings ts;
  ts.optimizer = "nlopt:LN_SBPLX";
  ts.opt.max_evals = 200;
  const TuneResult r = run_tune(tp.problem, tp.tune, ts);
  CHECK(r.after.total < r.before.total);
  const TuningProblem back =
      parse_tuning_problem(problem_to_toml(r.tuned) + tune_to_toml(r.tuned_spec, r.tuned), "tuned.toml");
  CostEvaluator ev(back.problem, back.tune, 1);
  const CostBreakdown c = ev.evaluate(initial_variables(back.problem, back.tune));
  CHECK(c.total == Approx(r.after.total).epsilon(1e-9));
}

TEST_CASE("tuning rules: unknown names and bounds that break a law's rule are refused", "[tuning][problem]") {
  auto err = [](const std::string& set) {
    try {
      load_tuning_problem(kTune, {set});
    } catch (const ProblemError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  CHECK(err("tune.parameters=[{name=\"discrete.zeta\", lower=0.1, upper=1}]").find("unknown tunable parameter") != std::string::npos);
  CHECK(err("tune.parameters=[{name=\"discrete.kl\", lower=0.001, upper=2}]").find("(0, 1]") != std::string::npos);
  CHECK(err("tune.parameters=[{name=\"discrete.p\", lower=1.0, upper=1.5}]").find("inside (1, 2)") != std::string::npos);
  CHECK(err("tune.parameters=[{name=\"continuous.L\", lower=0.01, upper=5}]").find("positive semidefinite") != std::string::npos);
  CHECK(err("tune.parameters=[{name=\"discrete.kl\", lower=0.5, upper=1}]").find("outside") != std::string::npos);
  CHECK(err("tune.parameters=[{name=\"discrete.beta\", lower=0, upper=1, scale=\"log\"}]").find("log scale") != std::string::npos);
  CHECK(err("tune.cost.position=-1").find("tune.cost.position") != std::string::npos);
  CHECK(err("tune.aggregate=median").find("tune.aggregate") != std::string::npos);
}

TEST_CASE("scenarios of one grid flown side by side in SIMD lanes cost what they cost one by one", "[tuning]") {
  TuningProblem tp = load_tuning_problem(kRobust);
  tp.problem.scenario.tf = 1.0;
  tp.problem.disturbance.torque.kind = DisturbanceKind::random;  // per-scenario seeds below
  tp.problem.disturbance.torque.bound = 0.01;
  tp.tune.scenarios.clear();
  for (int i = 0; i < 11; ++i) {  // 10 on one grid (two groups at W = 8), one alone on another, one diverging
    ScenarioOverride s;
    s.dt = i == 10 ? 0.02 : 0.01;
    s.tf = 1.0;
    s.b0 = Vec3d(1.0 + 0.05 * i, 0.02 * i, -0.03 * i);
    s.seed = static_cast<std::uint64_t>(i + 1);
    if (i % 3 == 1) s.vehicle_m = 4.0 * (1.0 + 0.02 * i);
    if (i == 4) s.b0 = Vec3d(3e4, 0, 0);  // outside options.max_position_error: the penalty
    tp.tune.scenarios.push_back(s);
  }
  tp.tune.worst_case = false;
  CostEvaluator lanes(tp.problem, tp.tune, 2), scalar(tp.problem, tp.tune, 1, false);
  const int W = ftstune::batch::lane_width();
  REQUIRE(W >= 2);
  CHECK(lanes.lane_groups() == (10 + W - 1) / W);  // the 10 scenarios of the 0.01 grid
  CHECK(scalar.lane_groups() == 0);
  const std::vector<double> u = initial_variables(tp.problem, tp.tune);
  std::vector<CostBreakdown> a, b;
  std::vector<RunSummary> sa, sb;
  const CostBreakdown ca = lanes.evaluate(u, &a, &sa), cb = scalar.evaluate(u, &b, &sb);
  REQUIRE(a.size() == 11);
  long differing = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    differing += a[i].total != b[i].total || a[i].status != b[i].status || a[i].terms != b[i].terms;
    differing += sa[i].final_position_error != sb[i].final_position_error || sa[i].total.dV_max != sb[i].total.dV_max ||
                 sa[i].total.significant != sb[i].total.significant || sa[i].result.step != sb[i].result.step;
  }
  CHECK(differing == 0);
  CHECK(ca.total == cb.total);
  CHECK(a[4].status != StatusCode::ok);
  CHECK(a[0].total != a[1].total);  // the scenarios really differ
}
