// Tuning: a known optimum found by NLopt and by Ceres, the autodiff gradient of the
// least-squares cost against central differences, finite penalties for diverging
// candidates, seeds, thread counts, and the written problem reproducing its cost.
#include <ceres/ceres.h>

#include <catch2/catch.hpp>
#include <cmath>

#include "cost.hpp"
#include "optimize.hpp"
#include "params.hpp"
#include "problem_io.hpp"
#include "tuner.hpp"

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
    if (rollout<T>(pb, Scheme::discrete, pb.plant.cast<T>(), g, pb.continuous.cast<T>(), initial_state<T>(pb), ws)
            .status != RolloutStatus::ok)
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
  REQUIRE(rollout(pb, Scheme::discrete, ws).status == RolloutStatus::ok);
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
    INFO(alg << ": kappa " << std::exp(r.x[0]) << " vs " << kappa_star << ", " << r.status);
    CHECK(r.usable);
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
  const Problem pb = load_problem(kTune);
  const std::vector<double> u0 = initial_variables(pb);
  // the paper's gains; a tracking point (kl = 0.9: errors ~1e-9 at T); and a mixed one
  std::vector<std::vector<double>> points = {u0, u0, u0};
  points[1][0] = std::log(0.9);
  points[2] = {std::log(0.3), std::log(0.5), std::log(0.02), std::log(0.006)};  // (kappa = 0.05 diverges)
  for (const auto& u : points) {
    double cost = 0;
    std::vector<double> g;
    INFO("point u = " << u[0] << ", " << u[1] << ", " << u[2] << ", " << u[3]);
    REQUIRE(least_squares_cost_gradient(pb, u, cost, g));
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
      REQUIRE(least_squares_cost(pb, up, cp));
      REQUIRE(least_squares_cost(pb, um, cm));
      const double fd = (cp - cm) / (2 * h);
      INFO("u = " << u[0] << "..., component " << i << ": autodiff " << g[i] << ", central " << fd);
      CHECK(std::fabs(g[i] - fd) <= 1e-6 * std::max(std::fabs(fd), gmax));
    }
  }
}

TEST_CASE("a diverging candidate gets the finite penalty and the optimiser never sees NaN", "[tuning]") {
  Problem pb = load_problem(kTune, {"scenario.dt=0.1", "scenario.tf=50", "options.max_position_error=100"});
  pb.tune.scheme = Scheme::continuous;
  pb.tune.parameters = {{"continuous.kt", 0.1, 100.0, true}};
  CostEvaluator ev(pb, 1);
  const CostBreakdown c = ev.evaluate({std::log(40.0)});
  CHECK(c.status != RolloutStatus::ok);
  CHECK(std::isfinite(c.total));
  CHECK(c.total >= pb.tune.weights.divergence_penalty);
  CHECK(c.terms[kPenalty] == c.total);
  double cost = 0;
  CHECK_FALSE(least_squares_cost(pb, {std::log(40.0)}, cost));  // Ceres sees an infeasible point
  // graded: failing later costs less
  const CostBreakdown c2 = ev.evaluate({std::log(8.0)});
  if (c2.status != RolloutStatus::ok) CHECK(c2.total <= c.total);
}

TEST_CASE("same seed same result and the thread count does not change costs", "[tuning]") {
  const Problem pb = load_problem(kTune);
  TuneSettings ts;
  ts.optimizer = "nlopt:GN_CRS2_LM";
  ts.opt.max_evals = 150;
  ts.opt.seed = 7;
  const TuneResult a = run_tune(pb, ts), b = run_tune(pb, ts);
  REQUIRE(a.opt.history.size() == b.opt.history.size());
  CHECK(a.u == b.u);
  CHECK(a.after.total == b.after.total);
  bool same_history = true;
  for (size_t i = 0; i < a.opt.history.size(); ++i) same_history = same_history && a.opt.history[i].x == b.opt.history[i].x;
  CHECK(same_history);
  ts.opt.seed = 8;
  const TuneResult c = run_tune(pb, ts);
  CHECK(c.opt.history[1].x != a.opt.history[1].x);

  const Problem robust = load_problem(kRobust);
  CostEvaluator one(robust, 1), two(robust, 2);
  const std::vector<double> u = initial_variables(robust);
  std::vector<CostBreakdown> s1, s2;
  const CostBreakdown c1 = one.evaluate(u, &s1), c2 = two.evaluate(u, &s2);
  CHECK(s1.size() == 3);
  CHECK(c1.total == c2.total);
  for (size_t i = 0; i < s1.size(); ++i) CHECK(s1[i].total == s2[i].total);
}

TEST_CASE("the written problem file loads and reproduces the reported cost", "[tuning]") {
  const Problem pb = load_problem(kTune);
  TuneSettings ts;
  ts.optimizer = "nlopt:LN_SBPLX";
  ts.opt.max_evals = 200;
  const TuneResult r = run_tune(pb, ts);
  CHECK(r.after.total < r.before.total);
  const Problem back = parse_problem(problem_to_toml(r.tuned), "tuned.toml");
  CostEvaluator ev(back, 1);
  const CostBreakdown c = ev.evaluate(initial_variables(back));
  CHECK(c.total == Approx(r.after.total).epsilon(1e-9));
}

TEST_CASE("tuning rules: unknown names and bounds that break a law's rule are refused", "[tuning][problem]") {
  auto err = [](const std::string& set) {
    try {
      load_problem(kTune, {set});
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
