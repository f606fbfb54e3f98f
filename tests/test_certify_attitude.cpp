// The hover attitude one-step problem: identities in double, soundness of the interval
// enclosures at points of random boxes (every form), centred vs natural forms, interval
// Jet derivatives vs finite differences, and certification runs whose certified boxes are
// sampled (seeded) for violations and whose counterexamples are replayed.

#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "certify/branch_and_bound.hpp"
#include "certify/attitude_step.hpp"
#include "src/so3.hpp"

using namespace ftstune;
using namespace ftstune::certify;

namespace {
using HoverStep = AttitudeStep<false>;

AttitudeStepConfig config(double kl, PsiForm pf = PsiForm::reduced, MorseForm mf = MorseForm::increment) {
  AttitudeStepConfig c;  // paper's gains: p = 1.2, K = diag(1.5, 1.25, 1), k_p = 1.5, Γ = 0.1
  c.gains.kl = kl;
  c.dt = 0.01;
  c.psi_form = pf;
  c.morse_form = mf;
  return c;
}

void random_point(std::mt19937_64& rng, double R, double W, double* x) {
  std::uniform_real_distribution<double> r(-R, R), w(-W, W);
  for (int j = 0; j < 3; ++j) x[j] = r(rng);
  for (int j = 3; j < 6; ++j) x[j] = w(rng);
}

bool overlap(const Interval& a, const Interval& b) { return !(a.hi() < b.lo() || b.hi() < a.lo()); }

CertifyOptions region(const double* lo, const double* hi, long boxes) {
  CertifyOptions o;
  o.names = {"r_x", "r_y", "r_z", "omega_x", "omega_y", "omega_z"};
  o.lower.assign(lo, lo + 6);
  o.upper.assign(hi, hi + 6);
  o.limits.max_depth = 80;
  o.limits.max_boxes = boxes;  // a box budget, not a time limit: deterministic
  o.limits.max_seconds = 1e9;
  o.threads = 2;
  return o;
}

/// Samples n points in the certified volume (leaf ∝ volume) and returns how many violate
/// ΔV < 0 in double beyond rounding (ΔV > 64 ε (|V_k| + |V_k+1|)); `worst` gets max ΔV.
long sample_certified(const CertifySummary& s, const HoverStep& step, long n, unsigned seed, double& worst,
                      long& certified_leaves) {
  std::vector<double> cum;
  std::vector<const Leaf*> leaves;
  double acc = 0;
  for (const Leaf& l : s.leaves) {
    if (l.verdict != Verdict::certified) continue;
    double v = 1;
    for (int j = 0; j < 6; ++j) v *= l.upper[j] - l.lower[j];
    acc += v;
    cum.push_back(acc);
    leaves.push_back(&l);
  }
  certified_leaves = static_cast<long>(leaves.size());
  if (leaves.empty()) return 0;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0, 1);
  long bad = 0;
  worst = -1e300;
  for (long i = 0; i < n; ++i) {
    const size_t k = std::min<size_t>(std::lower_bound(cum.begin(), cum.end(), U(rng) * acc) - cum.begin(), cum.size() - 1);
    const Leaf& l = *leaves[k];
    double x[6];
    for (int j = 0; j < 6; ++j) x[j] = l.lower[j] + U(rng) * (l.upper[j] - l.lower[j]);
    const AttitudeStep<false>::StepDouble d = step.step_double(x);
    worst = std::max(worst, d.dV);
    if (d.dV > 64 * 2.2e-16 * (std::fabs(d.V) + std::fabs(d.V_next))) ++bad;
  }
  return bad;
}

}  // namespace

TEST_CASE("one step in double: literal and reduced ΔV agree and ψ_{k+1} = Φ_k ψ_k (eq 68)", "[certify][attitude]") {
  for (double kl : {1.0, 0.01}) {
    const HoverStep step(config(kl));
    std::mt19937_64 rng(11);
    for (int i = 0; i < 5000; ++i) {
      double x[6];
      random_point(rng, 0.5, 0.5, x);
      const AttitudeStep<false>::StepDouble d = step.step_double(x);
      INFO("kl " << kl << " dV " << d.dV << " reduced " << d.dV_reduced);
      REQUIRE(std::fabs(d.dV - d.dV_reduced) <= 1e-14 * (1 + std::fabs(d.V)));
      REQUIRE(d.psi_residual <= 1e-13);
    }
  }
}

TEST_CASE("interval enclosures contain the one-step values at points of random boxes", "[certify][attitude]") {
  const std::pair<PsiForm, MorseForm> forms[] = {{PsiForm::reduced, MorseForm::increment},
                                                 {PsiForm::literal, MorseForm::increment},
                                                 {PsiForm::reduced, MorseForm::entries},
                                                 {PsiForm::both, MorseForm::both}};
  for (double kl : {1.0, 0.01}) {
    for (const auto& f : forms) {
      const HoverStep step(config(kl, f.first, f.second));
      const MeanValueEvaluator<HoverStep> ev(step);
      std::mt19937_64 rng(12);
      std::uniform_real_distribution<double> U(0, 1);
      long valid = 0;
      for (int i = 0; i < 300; ++i) {
        double c[6];
        random_point(rng, 0.5, 0.5, c);
        const int kind = i % 4;
        if (kind == 1)
          for (int j = 0; j < 3; ++j) c[j] = 0;  // boxes around r = 0 (z_K singular)
        if (kind == 2) {                          // boxes around ψ = 0: ω = −k_l z_K(Q)
          const Mat3d Q = so3_exp(Vec3d(c[0], c[1], c[2]));
          using ftstune::z_K;
          const Vec3d z = z_K(s_K(Q, step.config().gains.K), step.config().gains.q());
          for (int j = 0; j < 3; ++j) c[3 + j] = -kl * z(j);
        }
        const double rad = std::pow(10.0, -1 - 5 * U(rng));
        double lo[6], hi[6];
        for (int j = 0; j < 6; ++j) lo[j] = c[j] - rad * U(rng), hi[j] = c[j] + rad * U(rng);
        const BoxEnclosure e = ev.enclose(lo, hi);
        REQUIRE_FALSE(e.inconsistent);
        if (!e.valid) continue;
        ++valid;
        for (int k = 0; k < 6; ++k) {
          double x[6];
          for (int j = 0; j < 6; ++j) x[j] = lo[j] + U(rng) * (hi[j] - lo[j]);
          const BoxEnclosure p = ev.enclose_point(x);
          REQUIRE(p.valid);
          INFO("form " << to_string(f.first) << "/" << to_string(f.second) << " kl " << kl << " box g " << e.g
                       << " point g " << p.g << " box V " << e.V << " point V " << p.V);
          REQUIRE(overlap(e.g, p.g));  // both enclose the exact ΔV(x): rigorous check
          REQUIRE(overlap(e.V, p.V));
          const PointValue d = ev.evaluate_double(x);
          REQUIRE(d.g >= p.g.lo() - 1e-14);  // the double value is the exact one up to rounding
          REQUIRE(d.g <= p.g.hi() + 1e-14);
          REQUIRE(d.V >= p.V.lo() - 1e-14);
          REQUIRE(d.V <= p.V.hi() + 1e-14);
          REQUIRE(p.g.width() <= 1e-13);  // and the point enclosure is tight
        }
      }
      CHECK(valid >= 270);  // only boxes straddling a real branch may be invalid
    }
  }
}

TEST_CASE("the centred form is much tighter than the natural extension on small boxes", "[certify][attitude]") {
  // The literal composition (law, then plant, then V from the entries of Q) has strong
  // dependency (F_kᵀ J Ω_k enters u_k and the plant with opposite signs; <I − Q, K> is a
  // difference of O(1) entries): there the mean-value form must win by a wide margin. (On
  // the reduced/increment form the natural extension is already tight: the test below only
  // asks that the intersection is never wider.)
  const HoverStep step(config(1.0, PsiForm::literal, MorseForm::entries));
  const MeanValueEvaluator<HoverStep> centred(step, true, false), natural(step, false);
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> U(0, 1);
  int tighter = 0, n = 0;
  for (int i = 0; i < 100; ++i) {
    double c[6], lo[6], hi[6];
    random_point(rng, 0.5, 0.5, c);
    if (std::fabs(c[0]) + std::fabs(c[1]) + std::fabs(c[2]) < 0.1) continue;  // away from r = 0
    for (int j = 0; j < 6; ++j) lo[j] = c[j] - 1e-3, hi[j] = c[j] + 1e-3;
    const BoxEnclosure a = centred.enclose(lo, hi), b = natural.enclose(lo, hi);
    REQUIRE(a.valid);
    REQUIRE(b.valid);
    REQUIRE(a.g.width() <= b.g.width());
    ++n;
    if (a.g.width() < 0.2 * b.g.width()) ++tighter;
  }
  CHECK(tighter >= 0.9 * n);
  const HoverStep reduced(config(1.0));
  const MeanValueEvaluator<HoverStep> rc(reduced, true, false), rn(reduced, false);
  for (int i = 0; i < 50; ++i) {
    double c[6], lo[6], hi[6];
    random_point(rng, 0.5, 0.5, c);
    for (int j = 0; j < 6; ++j) lo[j] = c[j] - 1e-3, hi[j] = c[j] + 1e-3;
    const BoxEnclosure a = rc.enclose(lo, hi), b = rn.enclose(lo, hi);
    if (a.valid && b.valid) REQUIRE(a.g.width() <= b.g.width());
  }
}

TEST_CASE("interval Jet derivatives enclose finite differences of the double map", "[certify][attitude]") {
  const HoverStep step(config(1.0));
  std::mt19937_64 rng(14);
  for (int i = 0; i < 100; ++i) {
    double c[6];
    random_point(rng, 0.5, 0.5, c);
    std::array<IJet<6>, 6> x;
    for (int j = 0; j < 6; ++j) x[j] = IJet<6>(Interval(c[j] - 1e-4, c[j] + 1e-4), j);
    IJet<6> g[kMaxPieces], V[kMaxPieces];
    FlagScope flags;
    step(x.data(), g, V);
    if (!flags.clean()) continue;
    const PieceLayout L = step.layout();
    for (int j = 0; j < 6; ++j) {
      Interval d(0.0);
      for (int p = 0; p < L.g_pieces; ++p) d = d + g[p].v[j];
      if (!d.bounded()) continue;  // unbounded where z_K or x^q is singular
      const double h = 1e-6;
      double xp[6], xm[6];
      std::copy(c, c + 6, xp);
      std::copy(c, c + 6, xm);
      xp[j] += h;
      xm[j] -= h;
      const double fd = (step.step_double(xp).dV_reduced - step.step_double(xm).dV_reduced) / (2 * h);
      INFO("coordinate " << j << " fd " << fd << " enclosure " << d);
      REQUIRE(fd >= d.lo() - 1e-7);
      REQUIRE(fd <= d.hi() + 1e-7);
    }
  }
}

TEST_CASE("the core's branchy templates on intervals record undecided branches", "[certify][attitude]") {
  // What the overloads in interval_core.hpp replace: instantiated on Interval, the core's own
  // z_K, pow_q and Rodrigues branch on comparisons that are undecided on a box touching 0.
  const Interval q(1.0 / 6);
  {
    FlagScope s;
    Vec3<Interval> S(Interval(-1e-3, 1e-3), Interval(0.0), Interval(0.0));
    (void)ftstune::z_K<Interval>(S, q);
    CHECK(s.flags().undecided >= 1);
  }
  {
    FlagScope s;
    (void)ftstune::pow_q<Interval>(Interval(-1.0, 1.0), q);
    CHECK(s.flags().undecided == 1);
  }
  {
    FlagScope s;
    Interval A, B;
    ftstune::rodrigues_coefficients<Interval>(Interval(0.0, 0.1), A, B);  // straddles kSeriesTheta2 = 1e-2
    CHECK(s.flags().undecided == 1);
  }
  {
    FlagScope s;  // the overloads: no branch, finite
    Vec3<Interval> S(Interval(-1e-3, 1e-3), Interval(0.0), Interval(0.0));
    const Vec3<Interval> z = z_K(S, q);
    Interval A, B;
    rodrigues_coefficients(Interval(0.0, 1e-6), A, B);
    CHECK(s.clean());
    CHECK(z(0).bounded());
  }
}

TEST_CASE("soundness, k_l = 0.01: sampled certified points decrease, counterexamples replay", "[certify][attitude]") {
  const HoverStep step(config(0.01));
  const MeanValueEvaluator<HoverStep> ev(step);
  // A sub-region where sampling finds violations next to decrease.
  const double lo[6] = {0.1, -0.2, -0.2, -0.5, -0.5, -0.5}, hi[6] = {0.4, 0.2, 0.2, 0.5, 0.5, 0.5};
  CertifyOptions o = region(lo, hi, 12000);
  const CertifySummary s = certify_region(ev, o);
  REQUIRE(s.inconsistent_enclosures == 0);
  REQUIRE(s.fractions.certified > 0.05);
  REQUIRE(!s.counterexamples.empty());
  double worst;
  long nleaves;
  const long bad = sample_certified(s, step, 100000, 20240615, worst, nleaves);
  INFO("certified leaves " << nleaves << ", largest sampled dV " << worst);
  CHECK(bad == 0);
  CHECK(worst < 0);
  for (const Counterexample& c : s.counterexamples) {
    const Leaf& l = s.leaves[c.leaf];
    for (int j = 0; j < 6; ++j) REQUIRE((l.lower[j] <= c.point[j] && c.point[j] <= l.upper[j]));
    const AttitudeStep<false>::StepDouble d = step.step_double(c.point.data());
    REQUIRE(d.dV >= 0);   // replays in plain double
    REQUIRE(c.g.lo() >= 0);  // and the interval at the point proves it
  }
}

TEST_CASE("soundness, k_l = 1 near the equilibrium and r = 0", "[certify][attitude]") {
  const HoverStep step(config(1.0));
  const MeanValueEvaluator<HoverStep> ev(step);
  const double lo[6] = {-0.02, -0.02, -0.02, -0.05, -0.05, -0.05}, hi[6] = {0.02, 0.02, 0.02, 0.05, 0.05, 0.05};
  CertifyOptions o = region(lo, hi, 15000);
  o.use_v_min = true;
  o.v_min = 1e-6;
  const CertifySummary s = certify_region(ev, o);
  REQUIRE(s.inconsistent_enclosures == 0);
  CHECK(s.counterexamples.empty());
  CHECK(s.fractions.certified > 0.9);
  double worst;
  long nleaves;
  const long bad = sample_certified(s, step, 100000, 20240616, worst, nleaves);
  INFO("certified leaves " << nleaves << ", largest sampled dV " << worst);
  CHECK(bad == 0);
  // A box with r = 0 in its interior (z_K not differentiable there, its enclosure finite)
  // is certified in one evaluation when ω is bounded away from 0.
  const double lo0[6] = {-1e-3, -1e-3, -1e-3, 0.2, 0.1, 0.1}, hi0[6] = {1e-3, 1e-3, 1e-3, 0.3, 0.2, 0.2};
  const MeanValueEvaluator<HoverStep> ev_full(step, true, false);  // always derivatives
  const BoxEnclosure e = ev_full.enclose(lo0, hi0);
  REQUIRE(e.valid);
  CHECK(e.g.hi() < 0);
  REQUIRE(e.split_score.size() == 6);
  CHECK(std::isinf(e.split_score[0]));  // ∂ΔV/∂r_x unbounded on it: r is not centred
  const CertifySummary s0 = certify_region(ev, region(lo0, hi0, 10));
  CHECK(s0.fractions.certified == 1.0);
  CHECK(s0.leaves.size() == 1);
}
