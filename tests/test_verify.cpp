// Verification: increments per component (no significant rise of 𝒱_l in the fully
// actuated loop; Morse-part rises where the cross term k_pΔt ψᵀs_K is large), the
// rounding threshold, the bound of eq (82), falsification against random sampling, and
// thread-count independence.
#include <catch2/catch.hpp>
#include <cmath>

#include "verify/analysis.hpp"
#include "verify/falsify.hpp"
#include "src/rollout.hpp"
#include "src/disturbance.hpp"
#include "verify/tolerance.hpp"
#include "src/problem_io.hpp"
#include "src/run_summary.hpp"
#include "tests/test_util.hpp"

using namespace ftstune;

namespace {
const ComponentAnalysis& component(const RunVerification& v, const std::string& name) {
  for (const auto& c : v.components)
    if (c.name == name) return c;
  FAIL("no component " << name);
  return v.components[0];
}
Problem hover_origin() {
  Problem pb;
  pb.scenario.reference.kind = TrajectoryKind::hover;
  pb.scenario.reference.point = Vec3d::Zero();
  pb.scenario.b0 = Vec3d(1.0, -0.5, 0.3);
  pb.scenario.v0 = Vec3d(0.2, 0.1, -0.4);
  pb.options.coupling = Coupling::fully_actuated;
  pb.discrete.kl = 0.5;
  return pb;
}
}  // namespace

TEST_CASE("fully actuated translational loop: no significant positive increment of V_l", "[verify]") {
  for (double p : {1.2, 1.5, 1.8}) {
    Problem pb = hover_origin();
    pb.discrete.p = p;
    RolloutWorkspace<double> ws;
    ws.prepare(pb);
    const RolloutResult res = rollout(pb, Scheme::discrete, ws);
    REQUIRE(res.status == StatusCode::ok);
    const RunVerification v = analyze_run(pb, Scheme::discrete, "lgvi", res, ws);
    const ComponentAnalysis& l = component(v, "V_l");
    INFO("p = " << p << ": positive " << l.inc.positive << ", significant " << l.inc.significant);
    CHECK(l.inc.significant == 0);
    CHECK(l.rate.available);
    CHECK(l.rate.alpha > 0.3);  // 𝒱_{k+1} − 𝒱_k = −λ_k 𝒱_k^{1/p}: a power law with α near 1/p at large 𝒱
  }
}

TEST_CASE("a large cross term k_p dt psi^T s_K makes the Morse part of V_att rise", "[verify]") {
  Problem pb = hover_origin();
  pb.scenario.b0 = Vec3d::Zero();
  pb.scenario.v0 = Vec3d::Zero();
  pb.scenario.reference.kind = TrajectoryKind::hover;
  pb.scenario.R0 = so3_exp(Vec3d(1.2, -0.8, 0.5));
  pb.scenario.Omega0 = Vec3d(2.0, -1.5, 1.0);  // large ψ
  pb.discrete.kp = 50.0;                        // large k_p
  pb.scenario.dt = 0.05;
  pb.scenario.tf = 5.0;
  RolloutWorkspace<double> ws;
  ws.prepare(pb);
  const RolloutResult res = rollout(pb, Scheme::discrete, ws);
  REQUIRE(res.status == StatusCode::ok);
  const RunVerification v = analyze_run(pb, Scheme::discrete, "lgvi", res, ws);
  const ComponentAnalysis& m = component(v, "V_morse");
  INFO("Morse part: positive " << m.inc.positive << ", significant " << m.inc.significant << ", dV_max " << m.inc.dV_max);
  CHECK(m.inc.significant > 0);
  CHECK(m.inc.dV_max > 1e-6);
}

TEST_CASE("rounding threshold: rounding-level increments are not significant, 1e-8 V is", "[verify]") {
  std::vector<double> V;
  test::Rng rng{3};
  for (int k = 0; k < 200; ++k) {
    const double noise = (rng.uniform01() - 0.5) * 8 * kEps;
    V.push_back(3.7 * (1 + noise));  // a constant V up to a few ε of rounding
  }
  const IncrementStats a = increments_of(V);
  CHECK(a.positive > 50);
  CHECK(a.significant == 0);
  V[120] = V[119] * (1 + 1e-8);  // an injected increment of 1e-8 V
  const IncrementStats b = increments_of(V);
  CHECK(b.significant == 1);
  CHECK(b.argmax_step == 119);
  // relative to V at its own step: the same 1e-8 V is significant on a tiny V too
  std::vector<double> tiny = {1e-20, 1e-20 * (1 + 1e-8), 0.5e-20};
  CHECK(increments_of(tiny).significant == 1);
}

TEST_CASE("eq (82): the bound equals the hand-computed value and bad arguments are refused", "[verify]") {
  // kl = 0.5, dt = 0.01, p = 1.2: (0.5^(5/3) + 0.1^(5/3)) = 0.314980262 + 0.0215443469 = 0.336524609
  const ToleranceBound b = tolerance_bound(0.5, 0.01, 1.2, 0.1, 0.5);
  CHECK(b.bound_impulse == Approx(0.5 * 0.01 * 0.336524609 / 0.5).epsilon(1e-8));
  CHECK(b.bound_torque == Approx(0.5 * 0.336524609 / 0.5).epsilon(1e-8));
  CHECK_THROWS_WITH(tolerance_bound(0.5, 0.01, 1.2, 0.1, 1.0), Catch::Contains("psi_max"));
  CHECK_THROWS_WITH(tolerance_bound(0.5, 0.01, 1.2, 0.1, 1.5), Catch::Contains("psi_max"));
  CHECK_THROWS_WITH(tolerance_bound(0.5, 0.01, 1.2, 0.0, 0.5), Catch::Contains("s_max"));
  CHECK_THROWS_WITH(tolerance_bound(0.5, 0.01, 1.2, -1.0, 0.5), Catch::Contains("s_max"));
  // N's sublevel set reaches the other critical points when s_max is large
  CHECK(check_neighbourhood(Vec3d(1.5, 1.25, 1.0), 0.1, 100).well_defined());
  CHECK_FALSE(check_neighbourhood(Vec3d(1.5, 1.25, 1.0), 10.0, 100).well_defined());
}

TEST_CASE("falsification finds a planted bad initial condition near diag(1,-1,-1) better than random sampling", "[verify][falsify]") {
  // attitude loop alone: hover at rest, fully actuated, so R_d = I and Q = R; the planted
  // worst case is the unstable equilibrium Q = diag(1,-1,-1) = exp(π e1^) of Remark 5.1
  Problem pb;
  pb.scenario.reference.kind = TrajectoryKind::hover;
  pb.scenario.reference.point = Vec3d::Zero();
  pb.scenario.b0 = pb.scenario.v0 = Vec3d::Zero();
  pb.options.coupling = Coupling::fully_actuated;
  pb.discrete.kl = 0.5;
  pb.scenario.tf = 2.0;
  FalsifySettings s;
  s.objective = FalsifyObjective::final_error;
  s.budget = 120;
  s.box.rotation_center = Vec3d(M_PI - 0.15, 0.0, 0.0);
  s.box.rotation_max = 0.15;
  s.box.omega_max = s.box.position_max = s.box.velocity_max = 1e-12;
  double search = 0, random = 0, d_search = 0, d_random = 0;
  int wins = 0;
  const Mat3d planted = Vec3d(1, -1, -1).asDiagonal();
  auto distance = [&](const std::vector<double>& x) {
    return so3_log(Mat3d(planted.transpose() * so3_exp(Vec3d(x[0], x[1], x[2])))).norm();
  };
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    s.seed = seed;
    const FalsifyResult r = falsify(pb, s);
    search += r.search.objective / 5;
    random += r.random.objective / 5;
    wins += r.search.objective > r.random.objective;
    d_search += distance(r.search.x) / 5;
    d_random += distance(r.random.x) / 5;
    CHECK(r.search_evaluations == r.random_evaluations);
  }
  INFO("mean worst final attitude error: search " << search << ", random " << random << " (max pi), wins " << wins
                                                     << "; mean distance to the planted point: search " << d_search
                                                     << " rad, random " << d_random << " rad");
  CHECK(search > random);
  CHECK(d_search < d_random);
}

TEST_CASE("the worst case written by falsify replays exactly", "[verify][falsify]") {
  Problem pb;
  pb.discrete.kl = 0.5;
  pb.scenario.tf = 1.0;
  FalsifySettings s;
  s.objective = FalsifyObjective::dV_max;
  s.budget = 40;
  const FalsifyResult r = falsify(pb, s);
  // what falsify --out writes, read back as simulate reads it
  const Problem back = parse_problem(problem_to_toml(r.search.problem), "worst.toml");
  CHECK(back.scenario.R0 == r.search.problem.scenario.R0);
  CHECK(back.scenario.Omega0 == r.search.problem.scenario.Omega0);
  CHECK(back.scenario.b0 == r.search.problem.scenario.b0);
  CHECK(back.scenario.v0 == r.search.problem.scenario.v0);
  std::string status;
  CHECK(falsify_objective(back, s, &status) == r.search.objective);
  CHECK(status == "ok");
}

TEST_CASE("tolerance measurements do not depend on the number of threads", "[verify][tolerance]") {
  Problem pb;
  pb.discrete.kl = 0.5;
  pb.scenario.tf = 3.0;
  ToleranceSettings s;
  s.random_runs = 3;
  s.frequencies = {1.0};
  s.iterations = 10;
  s.s_max = 0.1;
  s.psi_max = 0.5;
  s.threads = 1;
  const ToleranceResult a = measure_tolerance(pb, s);
  s.threads = 2;
  const ToleranceResult b = measure_tolerance(pb, s);
  REQUIRE(a.classes.size() == 3);
  for (size_t i = 0; i < a.classes.size(); ++i) {
    CHECK(a.classes[i].empirical_torque == b.classes[i].empirical_torque);
    CHECK(a.classes[i].worst == b.classes[i].worst);
  }
  CHECK(a.undisturbed_enters);
  CHECK(a.classes[0].empirical_torque > 0);
}
