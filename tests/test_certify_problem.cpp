// certify on problem files: the [certify] section, the independent MPFI evaluation against
// the Interval one, the fully actuated position loop (𝒱_l's exact identity), a box that must
// fail to certify, the independent re-check of a certificate (and of a tampered one), and the
// problem a counterexample starts from.

#include <catch2/catch.hpp>
#include <cmath>

#include "certify/attitude_step.hpp"
#include "certify/certify.hpp"
#include "certify/mp_interval.hpp"
#include "certify/position_step.hpp"
#include "cli/problem_file.hpp"
#include "src/rollout.hpp"
#include "test_util.hpp"

using namespace ftstune;
using namespace ftstune::certify;

namespace {

ProblemFile hover_file(const std::vector<std::string>& sets = {}) {
  return load_problem_file(test::problem_path("hover-attitude-certify.toml"), sets);
}

bool overlap(double a_lo, double a_hi, double b_lo, double b_hi) { return !(a_hi < b_lo || b_hi < a_lo); }

}  // namespace

TEST_CASE("[certify] is read from the problem file and checked", "[certify][problem]") {
  const ProblemFile pf = hover_file();
  REQUIRE(pf.certify);
  CHECK(pf.certify->function == Function::attitude);
  CHECK(pf.certify->v_min == 1e-6);
  CHECK(pf.problem.discrete.kl == 1.0);
  const auto c = resolve_coordinates(*pf.certify);
  REQUIRE(c.size() == 12);
  CHECK(c[0].in_region);
  CHECK(c[0].lower == -0.5);
  CHECK_FALSE(c[6].in_region);  // Omega_d: hover
  CHECK_FALSE(is_tracking(*pf.certify));
  CHECK_THROWS_WITH(hover_file({"certify.region.r_x=[0.5, -0.5]"}), Catch::Contains("r_x") && Catch::Contains("lower < upper"));
  CHECK_THROWS_WITH(hover_file({"certify.max_depth=121"}), Catch::Contains("max_depth"));
  CHECK_THROWS_WITH(hover_file({"certify.fixed.r_x=0.1"}), Catch::Contains("both"));
  CHECK_THROWS_WITH(hover_file({"certify.function=\"speed\""}), Catch::Contains("function"));
  const ProblemFile tracking = hover_file({"certify.region.Omegad_x=[-0.1, 0.1]"});
  CHECK(is_tracking(*tracking.certify));
}

TEST_CASE("MPFI (128 bits) and the double-endpoint intervals enclose the same exact one-step map", "[certify][problem]") {
  // Independent arithmetic: MpInterval does every operation in MPFI; Interval uses
  // error-free transformations and MPFR at 53 bits. Both must contain the exact value, so
  // their enclosures overlap, and at points both are tight around the double replay.
  const ProblemFile pf = hover_file({"discrete.kl=0.01"});
  AttitudeStepConfig cfg;
  cfg.gains = pf.problem.discrete;
  cfg.J = pf.problem.plant.J;
  cfg.dt = pf.problem.scenario.dt;
  const AttitudeStep<false> f(cfg);
  const MeanValueEvaluator<AttitudeStep<false>> ev(f);
  const PieceLayout L = f.layout();
  REQUIRE(L.g_pieces == 2);
  test::Rng rng{77};
  PrecisionScope prec(128);
  int boxes = 0;
  for (int i = 0; i < 200; ++i) {
    double c[6], lo[6], hi[6];
    for (int j = 0; j < 6; ++j) c[j] = rng.uniform(-0.5, 0.5);
    if (i % 3 == 0)
      for (int j = 0; j < 3; ++j) c[j] = 0;  // around r = 0
    const double rad = std::pow(10.0, -1 - 5 * rng.uniform01());
    for (int j = 0; j < 6; ++j) lo[j] = c[j] - rad, hi[j] = c[j] + rad;
    // the point c: MPFI vs Interval vs double
    MpInterval xm[6], gm[kMaxPieces], vm[kMaxPieces];
    for (int j = 0; j < 6; ++j) xm[j] = MpInterval(c[j]);
    {
      FlagScope flags;
      f(xm, gm, vm);
      REQUIRE(flags.clean());
    }
    const MpInterval g_mp = gm[0] + gm[1], V_mp = vm[0] + vm[1];
    const BoxEnclosure pi = ev.enclose_point(c);
    REQUIRE(pi.valid);
    INFO("point " << i << " Interval g " << pi.g << " MPFI g [" << g_mp.lo_down() << ", " << g_mp.hi_up() << "]");
    REQUIRE(overlap(pi.g.lo(), pi.g.hi(), g_mp.lo_down(), g_mp.hi_up()));
    REQUIRE(overlap(pi.V.lo(), pi.V.hi(), V_mp.lo_down(), V_mp.hi_up()));
    REQUIRE(g_mp.hi_up() - g_mp.lo_down() <= 4 * kEps * std::fabs(g_mp.hi_up()));  // 1-2 ulp after rounding out
    REQUIRE(g_mp.hi_up() - g_mp.lo_down() <= pi.g.width());
    const PointValue d = ev.evaluate_double(c);
    REQUIRE(std::fabs(d.g - g_mp.hi_up()) <= 1e-13);
    // the box: the MPFI natural enclosure contains the point's, and overlaps the Interval one
    MpInterval xb[6];
    for (int j = 0; j < 6; ++j) xb[j] = MpInterval(lo[j], hi[j]);
    FlagScope flags;
    f(xb, gm, vm);
    if (!flags.clean()) continue;
    ++boxes;
    const MpInterval gb = gm[0] + gm[1];
    const BoxEnclosure eb = ev.enclose(lo, hi);
    REQUIRE(gb.lo_down() <= g_mp.lo_down());
    REQUIRE(gb.hi_up() >= g_mp.hi_up());
    if (eb.valid) REQUIRE(overlap(eb.g.lo(), eb.g.hi(), gb.lo_down(), gb.hi_up()));
  }
  CHECK(boxes >= 150);
}

TEST_CASE("fully actuated position loop: V_l's decrease is certified on the whole box outside the excluded set",
          "[certify][problem]") {
  // 𝒱_{k+1} = L_k² 𝒱_k exactly (49-50): the decrease holds wherever l_k != 0. The region
  // keeps b_err_x >= 0.05 (b_err = 0 is the law's singularity (37)).
  const ProblemFile pf = hover_file();
  REQUIRE(pf.certify);
  CertifySpec spec;
  spec.function = Function::position;
  spec.v_min = 1e-6;
  spec.position_region[0] = std::array<double, 2>{0.05, 0.5};  // b_err_y, b_err_z: [-0.5, 0.5] by default
  for (int i = 3; i < 6; ++i) spec.position_region[i] = std::array<double, 2>{-0.3, 0.3};
  spec.max_seconds = 5;
  spec.samples = 20000;
  const CertifyResult R = certify_problem(pf.problem, spec, 2);
  INFO(R.summary.message);
  std::string region;
  for (size_t j = 0; j < R.summary.names.size(); ++j)
    region += R.summary.names[j] + " [" + std::to_string(R.summary.lower[j]) + ", " + std::to_string(R.summary.upper[j]) + "] ";
  INFO(region << " depth " << spec.max_depth << " vmin " << spec.v_min << " beta " << pf.problem.discrete.beta);
  CHECK(R.summary.status == CertifyStatus::complete);
  CHECK(R.summary.fractions.refuted == 0);
  CHECK(R.summary.fractions.undecided == 0);
  CHECK(R.summary.fractions.certified + R.summary.fractions.excluded == Approx(1.0).epsilon(1e-12));
  CHECK(R.summary.fractions.certified > 0.99);
  CHECK(R.summary.inconsistent_enclosures == 0);
  CHECK(R.samples.points == 20000);
  CHECK(R.samples.violations == 0);
  // The same through the core's law + plant + law at k+1 (literal) on a small box.
  spec.position_form = StepForm::both;
  spec.position_region[0] = std::array<double, 2>{0.2, 0.3};
  spec.position_region[1] = std::array<double, 2>{-0.1, 0.1};
  spec.position_region[2] = std::array<double, 2>{0.1, 0.2};
  spec.position_region[3] = std::array<double, 2>{-0.1, 0.1};
  spec.position_region[4] = std::array<double, 2>{-0.1, 0.1};
  spec.position_region[5] = std::array<double, 2>{-0.1, 0.1};
  spec.max_boxes = 4000;
  const CertifyResult B = certify_problem(pf.problem, spec, 2);
  CHECK(B.summary.inconsistent_enclosures == 0);
  CHECK(B.summary.fractions.refuted == 0);
  CHECK(B.summary.fractions.certified > 0.99);
  // and the independent MPFI re-check proves every certified box of it again
  CheckOptions o;
  o.threads = 2;
  const CheckResult ok = check_certificate(pf.problem, spec, certificate_of(B), o);
  CHECK(ok.ok);
  CHECK(ok.certified > 0);
  // Underactuated: not a translational loop alone.
  ProblemFile under = pf;
  under.problem.options.coupling = Coupling::underactuated;
  CHECK_THROWS_AS(certify_problem(under.problem, spec, 1), ProblemError);
}

TEST_CASE("a violating box is refuted, never certified, and the re-check catches a tampered certificate",
          "[certify][problem]") {
  // k_l = 0.01: at r = (-0.375, -0.25, -0.25), omega = (0, -0.25, -0.25) the one-step
  // decrease fails (a counterexample of the region, where sampling finds ~12 % of the
  // volume violating). A small box around that point must not certify.
  ProblemFile pf = hover_file({"discrete.kl=0.01", "certify.region.r_x=[-0.385, -0.365]",
                               "certify.region.r_y=[-0.26, -0.24]", "certify.region.r_z=[-0.26, -0.24]",
                               "certify.region.omega_x=[-0.01, 0.01]", "certify.region.omega_y=[-0.26, -0.24]",
                               "certify.region.omega_z=[-0.26, -0.24]"});
  CertifySpec spec = *pf.certify;
  spec.max_boxes = 3000;
  spec.samples = 10000;
  {
    double x[6] = {-0.375, -0.25, -0.25, 0, -0.25, -0.25};
    const auto ev = make_evaluator(pf.problem, spec);
    REQUIRE(ev->evaluate_double(x).g > 0);  // the premise: a real violation
  }
  const CertifyResult R = certify_problem(pf.problem, spec, 2);
  REQUIRE(R.summary.fractions.refuted > 0);
  REQUIRE_FALSE(R.summary.counterexamples.empty());
  CHECK(R.samples.violations == 0);
  for (const Counterexample& c : R.summary.counterexamples) {
    REQUIRE(c.g_double >= 0);
    REQUIRE(c.g.lo() >= 0);
  }
  const Leaf& root_side = R.summary.leaves[R.summary.counterexamples[0].leaf];
  CHECK(root_side.verdict == Verdict::refuted);
  // The genuine certificate passes the independent MPFI re-check...
  CheckOptions o;
  o.threads = 2;
  const Certificate good = certificate_of(R);
  const CheckResult ok = check_certificate(pf.problem, spec, good, o);
  INFO((ok.messages.empty() ? std::string() : ok.messages[0]));
  CHECK(ok.ok);
  long certified = 0;
  for (const Leaf& l : R.summary.leaves) certified += l.verdict == Verdict::certified;
  CHECK(ok.certified == certified);
  CHECK(ok.counterexamples == static_cast<long>(R.summary.counterexamples.size()));
  // ...a refuted box relabelled certified does not (and the fractions no longer add up),
  Certificate bad = good;
  bad.boxes[R.summary.counterexamples[0].leaf].verdict = Verdict::certified;
  const CheckResult no = check_certificate(pf.problem, spec, bad, o);
  CHECK_FALSE(no.ok);
  CHECK(no.failures >= 2);
  // ...nor boxes that do not tile the region,
  Certificate gap = good;
  gap.boxes[0].upper[0] = std::nextafter(gap.boxes[0].upper[0], 0.0);
  CHECK_FALSE(check_certificate(pf.problem, spec, gap, o).ok);
  // ...nor a counterexample moved off its point.
  Certificate moved = good;
  moved.counterexamples[0].point[0] = moved.boxes[moved.counterexamples[0].leaf].lower[0] - 1;
  CHECK_FALSE(check_certificate(pf.problem, spec, moved, o).ok);
}

TEST_CASE("a counterexample's problem file starts the certified map at its point", "[certify][problem]") {
  const ProblemFile pf = hover_file({"discrete.kl=0.01"});
  const std::vector<double> x = {0.3, -0.1, 0.05, 0.02, -0.03, 0.01};
  const auto p = counterexample_problem(pf.problem, *pf.certify, x);
  REQUIRE(p);
  const auto ev = make_evaluator(pf.problem, *pf.certify);
  const PointValue d = ev->evaluate_double(x.data());
  // Step 0 of the rollout is the certified one-step map: V_att(1) − V_att(0) = dV.
  RolloutWorkspace<double> ws;
  ws.prepare(*p);
  const RolloutResult r = rollout(*p, Scheme::discrete, ws);
  REQUIRE(r.ok());
  REQUIRE(r.rows >= 2);
  const double V0 = ws.rows[0].V_att(), V1 = ws.rows[1].V_att();
  INFO("V0 " << V0 << " V " << d.V << " dV " << d.g << " rollout dV " << V1 - V0);
  CHECK(V0 == Approx(d.V).epsilon(1e-12));
  CHECK(V1 - V0 == Approx(d.g).epsilon(1e-9).margin(1e-15));
}

TEST_CASE("certify --check: the default budget grows with the dimension, and a budget too small fails a valid certificate",
          "[certify][problem]") {
  CHECK(sub_box_budget(3) == 64);
  CHECK(sub_box_budget(6) == 64);
  CHECK(sub_box_budget(7) == 128);
  CHECK(sub_box_budget(12) == 4096);
  CHECK(sub_box_budget(40) == (64L << 14));
  // the kl = 1 hover box: some certified boxes need MPFI sub-boxes (the natural extension is
  // wider than the run's centred form); one evaluation per box is then not enough
  ProblemFile pf = hover_file({});
  CertifySpec spec = *pf.certify;
  spec.max_boxes = 20000;
  spec.samples = 100;
  const CertifyResult R = certify_problem(pf.problem, spec, 2);
  const Certificate c = certificate_of(R);
  CheckOptions o;
  o.threads = 2;  // max_sub_boxes 0: the default, sub_box_budget(6)
  const CheckResult ok = check_certificate(pf.problem, spec, c, o);
  INFO((ok.messages.empty() ? std::string() : ok.messages[0]));
  REQUIRE(ok.ok);
  REQUIRE(ok.certified_split > 0);
  o.max_sub_boxes = 1;
  const CheckResult tight = check_certificate(pf.problem, spec, c, o);
  CHECK_FALSE(tight.ok);
  CHECK(tight.failures >= ok.certified_split);  // every box that needed sub-boxes
}
