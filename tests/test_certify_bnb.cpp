// The branch-and-bound driver on problems with known answers.

#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <random>

#include "exec/executor.hpp"
#include "certify/branch_and_bound.hpp"
#include "certify/known_answer.hpp"

using namespace ftstune::certify;

namespace {

CertifyOptions one_d(double lo, double hi, int depth) {
  CertifyOptions o;
  o.names = {"x"};
  o.lower = {lo};
  o.upper = {hi};
  o.limits.max_depth = depth;
  o.limits.refine_refuted_depth = depth;  // sharpen the violating set too
  o.limits.max_seconds = 1e9;             // no time limit: deterministic
  return o;
}

double measure(const CertifySummary& s, Verdict v) {
  double m = 0;
  for (const Leaf& l : s.leaves)
    if (l.verdict == v) m += l.upper[0] - l.lower[0];
  return m;
}

}  // namespace

TEST_CASE("1-D known answer: the certified set converges to the analytic one", "[certify][bnb]") {
  // x⁺ = x − h sign(x)|x|^a, V = x²: decrease fails exactly on |x| <= x* = (h/2)^{1/(1−a)}.
  ScalarFtsMap map;
  map.h = 0.1;
  map.a = 0.5;
  const double xs = map.threshold();  // 0.0025
  REQUIRE(xs == Approx(0.0025));
  const MeanValueEvaluator<ScalarFtsMap> ev(map);
  double previous_gap = 1e9;
  for (int depth : {8, 12, 16, 20}) {
    INFO("depth " << depth);
    const CertifySummary s = certify_region(ev, one_d(-1.0, 1.0, depth));
    REQUIRE(s.inconsistent_enclosures == 0);
    // Soundness: no certified leaf meets the failing set [−x*, x*].
    for (const Leaf& l : s.leaves)
      if (l.verdict == Verdict::certified) REQUIRE((l.lower[0] > xs || l.upper[0] < -xs));
    // Every refuted leaf meets it and carries a counterexample that replays.
    for (const Leaf& l : s.leaves) {
      if (l.verdict != Verdict::refuted) continue;
      REQUIRE(l.counterexample >= 0);
      const Counterexample& c = s.counterexamples[l.counterexample];
      REQUIRE(l.lower[0] <= c.point[0]);
      REQUIRE(c.point[0] <= l.upper[0]);
      REQUIRE(std::fabs(c.point[0]) <= xs);
      REQUIRE(ev.evaluate_double(c.point.data()).g >= 0);
      REQUIRE(c.g.lo() >= 0);
    }
    // Convergence: what is not certified outside [−x*, x*] shrinks like the leaf width.
    const double certified = measure(s, Verdict::certified);
    const double gap = (2.0 - 2 * xs) - certified;
    const double leaf_width = 2.0 / std::ldexp(1.0, depth);
    INFO("certified " << certified << " gap " << gap << " leaf width " << leaf_width);
    CHECK(gap >= 0);
    CHECK(gap <= 8 * leaf_width);
    CHECK(gap < previous_gap);
    previous_gap = gap;
    // The refuted set approaches the analytic one from inside (up to boundary leaves).
    const double refuted = measure(s, Verdict::refuted);
    CHECK(refuted <= 2 * xs + 2 * leaf_width);
    if (depth >= 12) CHECK(refuted >= 2 * xs - 4 * leaf_width);
  }
}

TEST_CASE("an uncertain comparison splits the box or leaves it undecided", "[certify][bnb]") {
  // g(x) = (x < 0.5) ? x − 0.25 : x − 0.75 on [0, 1]... with both default outcomes: the
  // left branch alone would certify [0, 0.25) only, the right branch alone [0, 0.75).
  // Variant A: left root 0.75, right root 0.25; the straddling box [0, 1] evaluated with
  // "false" (right branch: x − 0.25) would not certify; with "true" (x − 0.75) it would.
  for (bool less_than : {true, false}) {
    for (double left_root : {0.25, 2.0}) {
      BranchStep f;
      f.c = 0.5;
      f.less_than = less_than;
      f.left_root = left_root;          // 2.0: the left branch is negative on all of [0, 1]
      f.right_root = 2.0 - left_root;   // 0.0 / −... : the right branch positive on x > root
      INFO("less_than " << less_than << " left_root " << left_root);
      const MeanValueEvaluator<BranchStep> ev(f);
      // Depth 0: the root box straddles the branch; it must not be judged.
      {
        const CertifySummary s = certify_region(ev, one_d(0.0, 1.0, 0));
        REQUIRE(s.leaves.size() == 1);
        CHECK(s.leaves[0].verdict != Verdict::certified);
        CHECK(s.invalid_evaluations == 1);
      }
      // Deeper: leaves are judged by the branch that holds on them, never by the other.
      const CertifySummary s = certify_region(ev, one_d(0.0, 1.0, 12));
      for (const Leaf& l : s.leaves) {
        if (l.verdict != Verdict::certified) continue;
        for (double x : {l.lower[0], 0.5 * (l.lower[0] + l.upper[0]), l.upper[0]}) {
          const double truth = x < 0.5 ? x - f.left_root : x - f.right_root;
          REQUIRE(truth < 0);
        }
      }
      CHECK(s.invalid_evaluations > 0);  // the boxes straddling 0.5 were split, not judged
      // The box that contains 0.5 in its interior is never a certified leaf.
      for (const Leaf& l : s.leaves)
        if (l.lower[0] < 0.5 && 0.5 < l.upper[0]) CHECK(l.verdict != Verdict::certified);
    }
  }
}

TEST_CASE("results do not depend on the number of threads", "[certify][bnb]") {
  ScalarFtsMap map;
  const MeanValueEvaluator<ScalarFtsMap> ev(map);
  CertifyOptions o = one_d(-1.0, 1.0, 16);
  o.threads = 1;
  const CertifySummary a = certify_region(ev, o);
  o.threads = 2;
  const CertifySummary b = certify_region(ev, o);
  o.threads = 5;
  const CertifySummary c = certify_region(ev, o);
  REQUIRE(a.leaves.size() == b.leaves.size());
  REQUIRE(a.leaves.size() == c.leaves.size());
  for (size_t i = 0; i < a.leaves.size(); ++i) {
    REQUIRE(a.leaves[i].lower == b.leaves[i].lower);
    REQUIRE(a.leaves[i].upper == c.leaves[i].upper);
    REQUIRE(a.leaves[i].verdict == b.leaves[i].verdict);
    REQUIRE(a.leaves[i].verdict == c.leaves[i].verdict);
  }
  REQUIRE(a.counterexamples.size() == c.counterexamples.size());
  for (size_t i = 0; i < a.counterexamples.size(); ++i) REQUIRE(a.counterexamples[i].point == c.counterexamples[i].point);
  // Leaves are in pre-order: sorted by lower bound in 1-D, and they tile the region.
  for (size_t i = 1; i < a.leaves.size(); ++i) REQUIRE(a.leaves[i].lower[0] == a.leaves[i - 1].upper[0]);
  CHECK(a.leaves.front().lower[0] == -1.0);
  CHECK(a.leaves.back().upper[0] == 1.0);
}

namespace {
bool same_bits(const Interval& a, const Interval& b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}
}  // namespace

TEST_CASE("on the shared executor: outcomes travel bit for bit", "[certify][bnb]") {
  // Every box outcome goes through exec::map_tasks as a Record; the leaves' enclosures and
  // the counterexamples must be exactly what the evaluator gives for that box or point.
  ScalarFtsMap map;
  const MeanValueEvaluator<ScalarFtsMap> ev(map);
  CertifyOptions o = one_d(-1.0, 1.0, 14);
  ftstune::exec::ThreadExecutor three(3);
  o.executor = &three;
  const CertifySummary s = certify_region(ev, o);
  o.executor = nullptr;
  o.threads = 1;
  const CertifySummary r = certify_region(ev, o);
  REQUIRE(s.status == r.status);
  REQUIRE(s.tree == r.tree);
  REQUIRE(s.leaves.size() == r.leaves.size());
  REQUIRE(s.boxes_evaluated == r.boxes_evaluated);
  long checked = 0;
  for (size_t i = 0; i < s.leaves.size(); ++i) {
    const Leaf& l = s.leaves[i];
    REQUIRE(l.lower == r.leaves[i].lower);
    REQUIRE(l.upper == r.leaves[i].upper);
    REQUIRE(l.verdict == r.leaves[i].verdict);
    REQUIRE(l.violated_everywhere == r.leaves[i].violated_everywhere);
    REQUIRE(same_bits(l.g, r.leaves[i].g));
    if (l.evaluated && l.valid) {
      const BoxEnclosure e = ev.enclose(l.lower.data(), l.upper.data());
      REQUIRE(same_bits(l.g, e.g));
      REQUIRE(same_bits(l.V, e.V));
      ++checked;
    }
  }
  CHECK(checked > 10);
  REQUIRE(!s.counterexamples.empty());
  REQUIRE(s.counterexamples.size() == r.counterexamples.size());
  for (const Counterexample& c : s.counterexamples) {
    const PointValue pv = ev.evaluate_double(c.point.data());
    const BoxEnclosure e = ev.enclose_point(c.point.data());
    REQUIRE(std::memcmp(&pv.g, &c.g_double, sizeof pv.g) == 0);
    REQUIRE(std::memcmp(&pv.V, &c.V_double, sizeof pv.V) == 0);
    REQUIRE(same_bits(c.g, e.g));
    REQUIRE(same_bits(c.V, e.V));
    REQUIRE(c.g.lo() >= 0);
  }
}

TEST_CASE("limits leave boxes undecided and say so", "[certify][bnb]") {
  ScalarFtsMap map;
  const MeanValueEvaluator<ScalarFtsMap> ev(map);
  CertifyOptions o = one_d(-1.0, 1.0, 30);
  o.limits.max_boxes = 50;
  const CertifySummary s = certify_region(ev, o);
  CHECK(s.status == CertifyStatus::limits_reached);
  CHECK(s.hit_boxes);
  CHECK(s.boxes_evaluated == 50);
  CHECK(s.fractions.undecided > 0);
  CHECK(s.fractions.certified + s.fractions.refuted + s.fractions.excluded + s.fractions.undecided ==
        Approx(1.0).epsilon(1e-12));
  CertifyOptions bad = o;
  bad.lower = {2.0};
  CHECK(certify_region(ev, bad).status == CertifyStatus::bad_input);
}

TEST_CASE("the excluded set: boxes with sup V <= v_min are not judged", "[certify][bnb]") {
  ScalarFtsMap map;  // failing set |x| <= 0.0025, V = x²
  const MeanValueEvaluator<ScalarFtsMap> ev(map);
  CertifyOptions o = one_d(-1.0, 1.0, 20);
  o.use_v_min = true;
  o.v_min = 0.01 * 0.01;  // V <= 1e-4 ⇔ |x| <= 0.01 ⊃ failing set
  const CertifySummary s = certify_region(ev, o);
  CHECK(s.counterexamples.empty());  // the violations all lie inside the excluded set
  CHECK(s.fractions.refuted == 0);
  for (const Leaf& l : s.leaves) {
    if (l.verdict == Verdict::excluded) REQUIRE(std::fabs(l.lower[0]) <= 0.01 + 1e-12);
    if (l.verdict == Verdict::excluded) REQUIRE(std::fabs(l.upper[0]) <= 0.01 + 1e-12);
  }
  CHECK(s.fractions.excluded <= 0.01);
  CHECK(s.certified_of_judged > 0.999);
}
