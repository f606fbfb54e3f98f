// Verification: increments per component (no significant rise of 𝒱_l in the fully
// actuated loop; Morse-part rises where the cross term k_pΔt ψᵀs_K is large), Lemma 3.1 with
// the theory's α, the paper's claims one by one, the bound of eq (82) and its steady-state
// prediction across Δt, N around I, the bisection's monotonicity check, Haar sampling over
// SO(3), falsification against random sampling, and thread-count independence.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>

#include "verify/analysis.hpp"
#include "verify/basin.hpp"
#include "verify/falsify.hpp"
#include "src/rollout.hpp"
#include "src/disturbance.hpp"
#include "verify/tolerance.hpp"
#include "exec/executor.hpp"
#include "src/problem_io.hpp"
#include "src/run_summary.hpp"
#include "tests/oracle_convert.hpp"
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

TEST_CASE("fully actuated translational loop: V_l meets Lemma 3.1 with alpha = 1/p, gamma_k = lambda_k of (53)",
          "[verify]") {
  for (double p : {1.2, 1.5, 1.8}) {
    Problem pb = hover_origin();
    pb.discrete.p = p;
    RolloutWorkspace<double> ws;
    ws.prepare(pb);
    const RolloutResult res = rollout(pb, Scheme::discrete, ws);
    REQUIRE(res.status == StatusCode::ok);
    const RunVerification v = analyze_run(pb, Scheme::discrete, "lgvi", res, ws);
    const ComponentAnalysis& l = component(v, "V_l");
    INFO("p = " << p << ": positive " << l.inc.positive << ", significant " << l.inc.significant << ", gamma_min "
                << l.lemma.gamma_min << " over " << l.lemma.steps_used << " steps");
    CHECK(l.inc.significant == 0);
    CHECK(l.lemma.alpha == 1 / p);
    CHECK(l.lemma.holds);
    CHECK(l.lemma.gamma_min > 0);
    CHECK(l.lemma.violations == 0);
    // γ_k = −ΔV_k / V_k^{1/p} is λ_k = 4κ 2^q V^{2q} / ((2V)^q + κ)² of (52)-(53) where V_l is well above rounding
    // (to within the noise floor of the increment, divided by V^α as γ_k is)
    const double q = pb.discrete.q(), kappa = pb.discrete.kappa;
    const std::vector<LyapunovFloor> fl = noise_floors(closed_loop_model(pb, Scheme::discrete), ws, res.rows);
    long compared = 0;
    for (long k = 0; k + 1 < res.rows; ++k) {
      const double V0 = ws.rows[k].V_l, V1 = ws.rows[k + 1].V_l;
      if (!(V0 > 1e-12)) continue;
      const double lambda = 4 * kappa * std::pow(2.0, q) * std::pow(V0, 2 * q) / std::pow(std::pow(2 * V0, q) + kappa, 2);
      const double gamma = -(V1 - V0) / std::pow(V0, 1 / p);
      CHECK(std::fabs(gamma - lambda) <= (fl[k].l + fl[k + 1].l) / std::pow(V0, 1 / p) + 1e-12 * lambda);
      CHECK(l.lemma.gamma_min <= lambda * (1 + 1e-9));
      ++compared;
    }
    CHECK(compared > 3);
  }
}

TEST_CASE("a large cross term k_p dt psi^T s_K makes the Morse part of V_att rise: Lemma 3.1 fails there", "[verify]") {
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
  CHECK_FALSE(m.lemma.holds);
  CHECK(m.lemma.gamma_min < 0);
  CHECK(m.lemma.violations == m.inc.significant);
  REQUIRE_FALSE(m.lemma.violation_steps.empty());
  const long k = m.lemma.violation_steps[0];
  CHECK(ws.rows[k + 1].V_morse > ws.rows[k].V_morse);
  // ψ_{k+1} = Φ_k ψ_k (68): the ψ part keeps the Lemma on the same run
  CHECK(component(v, "V_psi").lemma.holds);
}

TEST_CASE("increments count against per-step floors: rounding-level wiggles are not significant, 1e-8 V is",
          "[verify]") {
  std::vector<double> V, floor;
  test::Rng rng{3};
  for (int k = 0; k < 200; ++k) {
    const double noise = (rng.uniform01() - 0.5) * 8 * kEps;
    V.push_back(3.7 * (1 + noise));  // a constant V up to a few ε of rounding
    floor.push_back(4 * kEps * 3.7);  // its floor: 4 ε V per step
  }
  const IncrementStats a = increments_of(V, floor);
  CHECK(a.positive > 50);
  CHECK(a.significant == 0);
  CHECK(a.noise_floor_max == Approx(8 * kEps * 3.7));
  V[120] = V[119] * (1 + 1e-8);  // an injected increment of 1e-8 V
  const IncrementStats b = increments_of(V, floor);
  CHECK(b.significant == 1);
  CHECK(b.argmax_step == 119);
  CHECK(b.argmax_significant_step == 119);
  const LemmaCheck l = lemma_3_1(V, floor, 0.5, "test");
  CHECK_FALSE(l.holds);
  CHECK(l.violations == 1);
  CHECK(l.gamma_min < 0);
  CHECK(l.gamma_min_step == 119);
  CHECK(a.determined());
  CHECK(a.undetermined == 0);
  // a floor that overflowed (K = [1e308, ...] makes psi's floor inf) is never a threshold:
  // the increments it would judge are undetermined, and so is every verdict of the run
  // (before: no increment beat an infinite floor, a silent "not significant")
  floor[40] = HUGE_VAL;
  V[41] = V[40] * (1 + 1e-3);  // a real rise where the floor is infinite
  const IncrementStats c = increments_of(V, floor);
  CHECK_FALSE(c.determined());
  CHECK(c.undetermined == 2);  // k = 39 and k = 40 use floor[40]
  CHECK(c.first_undetermined_step == 39);
  CHECK_FALSE(c.rounding_level_of_run());
  CHECK(std::isfinite(c.noise_floor_max));
  V[41] = NAN;
  CHECK(increments_of(V, floor).undetermined == 3);  // k = 41 too: V_42 - V_41 is NaN
}

TEST_CASE("the paper's claims one by one on the paper problem: Theorem 5.3 fails while Table 1 holds", "[verify]") {
  // dt = 0.01, underactuated: V has no positive increment, but V_att rises, hidden by V_pos
  Problem pb;
  RolloutWorkspace<double> ws;
  ws.prepare(pb);
  const RolloutResult res = rollout(pb, Scheme::discrete, ws);
  REQUIRE(res.ok());
  // independent side: the largest rise of V_att = ½ψᵀJψ + k_p<I − Q, K> and its step, by the
  // test's own loop over the rows, with the Morse part as (66) prints it (long double Q)
  long k_rise = -1;
  double rise = 0;
  auto V_att = [&](long k) {
    const auto& r = ws.rows[k];
    const oracle::M3 Q = oracle::transpose(test::to_o(r.Rd)) * test::to_o(r.R);
    return r.psi.dot(pb.plant.J * r.psi) / 2 + double(pb.discrete.kp * oracle::morse(Q, test::to_o(pb.discrete.K)));
  };
  for (long k = 0; k + 1 < res.rows; ++k) {
    const double dV = V_att(k + 1) - V_att(k);
    if (dV > rise) rise = dV, k_rise = k;
  }
  INFO("largest rise of V_att: " << rise << " at k = " << k_rise);
  REQUIRE(rise > 1e-6);  // far above rounding: a real rise
  const RunVerification v = analyze_run(pb, Scheme::discrete, "lgvi", res, ws);
  REQUIRE(v.claims.size() == 3);
  CHECK(v.claims[0].claim == "Theorem 4.2");
  CHECK(v.claims[0].function == "V_l");
  CHECK(v.claims[1].claim == "Theorem 5.3");
  CHECK(v.claims[2].claim == "Table 1");
  REQUIRE(v.claims[1].holds.has_value());
  CHECK_FALSE(*v.claims[1].holds);
  CHECK_THAT(v.claims[1].evidence, Catch::Contains("at k = " + std::to_string(k_rise)));
  CHECK(*v.claims[2].holds);
  CHECK(v.components[0].inc.positive == 0);
  CHECK(component(v, "V_att").inc.argmax_step == k_rise);
  CHECK(component(v, "V_att").inc.dV_max == Approx(rise).epsilon(1e-6));
  // the fitted α of V is outside (0, 1): shown, flagged, not used
  CHECK(v.components[0].fitted.available);
  CHECK_FALSE(v.components[0].fitted.alpha_in_unit_interval());
  CHECK(v.components[0].lemma.holds);
  // fully actuated at dt = 0.1: Theorem 4.2 holds (its hypothesis, φ applied, is met)
  Problem fa = pb.on_grid({0.1, 50});
  fa.options.coupling = Coupling::fully_actuated;
  RolloutWorkspace<double> wf;
  wf.prepare(fa);
  const RolloutResult rf = rollout(fa, Scheme::discrete, wf);
  REQUIRE(rf.ok());
  const RunVerification vf = analyze_run(fa, Scheme::discrete, "lgvi", rf, wf);
  CHECK(*vf.claims[0].holds);
  CHECK_FALSE(*vf.claims[2].holds);  // V rises there (V_pos is not a Lyapunov function of (47))
  // the continuous scheme: the theorems concern the discrete laws; Table 1 says its dV_max is significant
  RolloutWorkspace<double> wc;
  wc.prepare(pb);
  const RolloutResult rc = rollout(pb, Scheme::continuous, wc);
  const RunVerification vc = analyze_run(pb, Scheme::continuous, "lgvi", rc, wc);
  CHECK_FALSE(vc.claims[0].holds.has_value());
  CHECK_FALSE(vc.claims[1].holds.has_value());
  CHECK(*vc.claims[2].holds);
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

TEST_CASE("falsify on 3 threads equals 1 thread, and its baseline is the sequential first maximum", "[verify][falsify]") {
  Problem pb;
  pb.discrete.kl = 0.5;
  pb.scenario.tf = 0.5;
  FalsifySettings s;
  s.objective = FalsifyObjective::final_error;
  s.budget = 37;  // 15 baseline tasks of 2 or 3 points
  s.seed = 5;
  const FalsifyResult a = falsify(pb, s);
  exec::ThreadExecutor three(3);
  const FalsifyResult b = falsify(pb, s, three);
  CHECK(a.search.x == b.search.x);
  CHECK(a.search_best_so_far == b.search_best_so_far);
  CHECK(a.optimizer_status == b.optimizer_status);
  CHECK(a.random.x == b.random.x);
  CHECK(a.random.objective == b.random.objective);
  // the baseline, sequentially: the splitmix64 chain over the box, the first of the maxima
  const double lo[12] = {-M_PI, -M_PI, -M_PI, -1, -1, -1, -1, -1, -1, -0.5, -0.5, -0.5};
  std::uint64_t state = Disturbance::splitmix64(s.seed ^ 0x5A5A5A5AULL);
  double best = -HUGE_VAL;
  std::vector<double> x(12), best_x;
  for (long e = 0; e < a.search_evaluations; ++e) {
    for (int i = 0; i < 12; ++i) {
      state = Disturbance::splitmix64(state);
      x[i] = lo[i] + (-2 * lo[i]) * (static_cast<double>(state >> 11) * 0x1.0p-53);
    }
    const double v = falsify_objective(falsify_problem(pb, s, x), s);
    if (v > best) best = v, best_x = x;
  }
  CHECK(a.random_evaluations == a.search_evaluations);
  CHECK(a.random.x == best_x);
  CHECK(a.random.objective == best);
}

TEST_CASE("tolerance measurements do not depend on the number of threads", "[verify][tolerance]") {
  Problem pb;
  pb.discrete.kl = 0.5;
  pb.scenario.tf = 3.0;
  ToleranceSettings s;
  s.random_runs = 3;
  s.frequencies = {1.0};
  s.iterations = 10;
  s.initial_conditions = 2;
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

TEST_CASE("eq (82) across dt: the steady-state prediction is the measured constant tolerance, the bound fails at 0.05",
          "[verify][tolerance]") {
  Problem pb;  // the paper problem with k_l = 1
  pb.discrete.kl = 1.0;
  pb.scenario.study = {{0.01, 5.0}, {0.05, 25.0}};
  ToleranceSettings s;
  s.random_runs = 1;
  s.frequencies = {1.0};
  s.iterations = 14;
  s.initial_conditions = 1;
  s.threads = 2;
  const ToleranceResult r = measure_tolerance_study(pb, s);
  REQUIRE(r.per_dt.size() == 2);
  const ToleranceGrid& g1 = r.per_dt[0];
  const ToleranceGrid& g5 = r.per_dt[1];
  // the prediction by hand, along e1: ψ* = k_l s_max^{2/p−1}, τ = J11 ψ* 2Γ/((J11 ψ*²)^q + Γ)/Δt
  const double psi = std::pow(0.1, 2 / 1.2 - 1), J11 = 0.0820, q = 1 - 1 / 1.2;
  const double tau1 = J11 * psi * 2 * 0.1 / (std::pow(J11 * psi * psi, q) + 0.1) / 0.01;
  CHECK(steady_state_torque(pb, 0.1, 0.5, Vec3d(1, 0, 0)) == Approx(tau1).epsilon(1e-12));
  CHECK(g1.steady_state_torque == Approx(tau1).epsilon(1e-12));  // e1 is the worst of the 26 directions
  CHECK(g5.steady_state_torque == Approx(tau1 / 5).epsilon(1e-12));  // the tolerated impulse does not depend on Δt
  for (const ToleranceGrid* g : {&g1, &g5}) {
    INFO("dt " << g->grid.dt << ": constant " << g->classes[0].empirical_torque << ", predicted "
               << g->steady_state_torque);
    CHECK(g->classes[0].empirical_torque == Approx(g->steady_state_torque).epsilon(2e-3));
    CHECK(g->readings.printed == Approx(0.6730).epsilon(1e-3));  // (82) is the same torque at every Δt
  }
  CHECK(g1.holds);
  CHECK(g1.ratio > 1);
  CHECK_FALSE(g5.holds);
  CHECK(g5.ratio < 0.25);
  // the readings of (82): (87)-(88) with 1/p is larger, the J-weighted one smaller
  CHECK(g1.readings.exponent_1p > g1.readings.printed);
  CHECK(g1.readings.J_weighted < g1.readings.printed);
}

TEST_CASE("N around I: the other critical points of the Morse function are in N (81) but not around I",
          "[verify][tolerance]") {
  const Vec3d K(1.5, 1.25, 1.0);
  const NeighbourhoodN n = neighbourhood_of_identity(K, 0.1, 0.5);
  CHECK(n.theta_max > 0.03);
  CHECK(n.theta_max < 0.1);
  for (const Mat3d& C : morse_critical_points()) {
    CHECK(s_K(C, K).norm() == 0);  // every one is in N (81) with ψ = 0
    CHECK(in_N_around_identity(C, Vec3d::Zero(), K, n) == C.isIdentity());
  }
  CHECK(in_N_around_identity(so3_exp(Vec3d(0.02, -0.01, 0.01)), Vec3d(0.1, 0, 0), K, n));
  CHECK_FALSE(in_N_around_identity(so3_exp(Vec3d(0.02, -0.01, 0.01)), Vec3d(0.6, 0, 0), K, n));
  // S's product conditions fail near I for axes in a coordinate plane: Q_12 Q_21 > 0 for n = (1, 1, 0)/√2
  const Mat3d Q = so3_exp(Vec3d(0.03 * Vec3d(1, 1, 0).normalized()));
  CHECK_FALSE(in_S(Q));
  CHECK(in_N_around_identity(Q, Vec3d::Zero(), K, n));
  NeighbourhoodN strict = n;
  strict.strict_S = true;
  CHECK_FALSE(in_N_around_identity(Q, Vec3d::Zero(), K, strict));
  // a run held at the unstable equilibrium diag(1,-1,-1) (fully actuated hover at rest: R_d = I) stays in N (81)
  // but never enters N around I
  Problem pb;
  pb.scenario.reference.kind = TrajectoryKind::hover;
  pb.scenario.reference.point = Vec3d::Zero();
  pb.scenario.b0 = pb.scenario.v0 = Vec3d::Zero();
  pb.options.coupling = Coupling::fully_actuated;
  pb.discrete.kl = 0.5;
  pb.scenario.tf = 1.0;
  pb.scenario.R0 = Vec3d(1, -1, -1).asDiagonal();
  CHECK_FALSE(enters_neighbourhood(pb, n, 0.8));
  pb.scenario.R0 = so3_exp(Vec3d(0.1, 0.05, -0.02));
  CHECK(enters_neighbourhood(pb, n, 0.8));
}

TEST_CASE("bisection re-checks magnitudes below the one found and reports a non-monotone pass", "[verify][tolerance]") {
  const std::vector<double> scan = {0.75, 0.5, 0.25, 0.1};
  const BisectionResult a = bisect_tolerance([](double d) { return d < 1.0; }, 0.3, 30, scan);
  CHECK(a.monotone);
  CHECK_FALSE(a.unbounded);
  CHECK(a.value == Approx(1.0).epsilon(1e-6));
  // fails also in a band [0.45, 0.55] below the threshold: the scan at 0.5 catches it
  const BisectionResult b = bisect_tolerance([](double d) { return d < 1.0 && !(d > 0.45 && d < 0.55); }, 0.3, 30, scan);
  CHECK_FALSE(b.monotone);
  CHECK(b.value == Approx(0.25).epsilon(1e-6));
  const BisectionResult c = bisect_tolerance([](double) { return true; }, 1.0, 30, scan);
  CHECK(c.unbounded);
  CHECK(c.value == Approx(std::pow(4.0, 11)));
}

TEST_CASE("tolerance cases: a sinusoid's window covers a period, Nyquist frequencies are skipped, ICs are seeded",
          "[verify][tolerance]") {
  Problem pb;
  pb.discrete.kl = 1.0;
  pb.scenario.dt = 0.1;
  pb.scenario.tf = 5.0;
  ToleranceSettings s;
  s.random_runs = 1;
  s.frequencies = {0.1, 5.0};  // 0.1 Hz: a 10 s period, longer than the run; 5 Hz: the Nyquist frequency at dt = 0.1
  s.iterations = 8;
  s.initial_conditions = 3;
  const ToleranceResult r = measure_tolerance(pb, s);
  REQUIRE(r.classes.size() == 3);
  CHECK(r.classes[2].cases == 3);
  CHECK(r.classes[2].skipped == 3);
  CHECK(tolerance_case_horizon(5.0, 0.1, 0.8, 0.1) == Approx(14.0));  // 4 s to enter, then one 10 s period
  CHECK(tolerance_case_horizon(5.0, 0.1, 0.8, 2.0) == Approx(5.0));   // the 1 s window already covers 0.5 s
  const std::vector<Problem> a = tolerance_initial_conditions(pb, s), b = tolerance_initial_conditions(pb, s);
  REQUIRE(a.size() == 3);
  CHECK(a[0].scenario.R0 == pb.scenario.R0);
  for (size_t i = 1; i < a.size(); ++i) {
    CHECK(a[i].scenario.R0 == b[i].scenario.R0);
    CHECK(a[i].scenario.Omega0 == b[i].scenario.Omega0);
    const double angle = so3_log(Mat3d(pb.scenario.R0.transpose() * a[i].scenario.R0)).norm();
    CHECK(angle > 0);
    CHECK(angle <= s.ic_rotation + 1e-12);
    CHECK((a[i].scenario.Omega0 - pb.scenario.Omega0).norm() <= s.ic_omega);
  }
}

TEST_CASE("initial attitudes over SO(3) are Haar-uniform, the basin counts do not depend on the threads",
          "[verify][basin]") {
  // the angle of a Haar-uniform rotation has CDF (θ − sin θ)/π: Kolmogorov-Smirnov against it
  const int n = 4000;
  std::vector<double> angle;
  for (int i = 0; i < n; ++i) {
    const Mat3d R = haar_rotation(7, i);
    REQUIRE(orthogonality_error(R) < 1e-14);
    REQUIRE(R.determinant() == Approx(1.0));
    angle.push_back(attitude_error_angle(R));
  }
  std::sort(angle.begin(), angle.end());
  double ks = 0;
  for (int i = 0; i < n; ++i) {
    const double F = (angle[i] - std::sin(angle[i])) / M_PI;
    ks = std::max({ks, std::fabs(F - static_cast<double>(i) / n), std::fabs(F - static_cast<double>(i + 1) / n)});
  }
  INFO("KS statistic " << ks << " (1% critical value " << 1.63 / std::sqrt(n) << ")");
  CHECK(ks < 1.63 / std::sqrt(n));
  // a biased sampler fails the same test: rotation vectors uniform in the ball of radius π
  double ks_biased = 0;
  test::Rng rng{5};
  std::vector<double> biased;
  for (int i = 0; i < n; ++i) {
    Vec3d w;
    do w = rng.vec(M_PI); while (w.norm() > M_PI);
    biased.push_back(w.norm());
  }
  std::sort(biased.begin(), biased.end());
  for (int i = 0; i < n; ++i)
    ks_biased = std::max(ks_biased, std::fabs((biased[i] - std::sin(biased[i])) / M_PI - static_cast<double>(i) / n));
  CHECK(ks_biased > 1.63 / std::sqrt(n));

  Problem pb = hover_origin();
  pb.scenario.b0 = pb.scenario.v0 = Vec3d::Zero();
  pb.discrete.kl = 1.0;
  pb.scenario.tf = 2.0;
  AttitudeSampling s;
  s.count = 16;
  s.threads = 1;
  const AttitudeBasin a = attitude_basin(pb, Scheme::discrete, s);
  s.threads = 2;
  const AttitudeBasin b = attitude_basin(pb, Scheme::discrete, s);
  CHECK(a.into_N == b.into_N);
  CHECK(a.reached == b.reached);
  CHECK(a.failed == b.failed);
  CHECK(a.reached[0] + a.reached[1] + a.reached[2] + a.reached[3] + a.none + a.failed == a.count);
  CHECK(a.into_N <= a.reached[0]);
  CHECK(a.reached[0] > a.count / 2);  // the fully actuated attitude loop with k_l = 1 reaches I from most attitudes
}
