// A problem's [certify] section through the branch and bound: see certify.hpp.
#include "certify/certify.hpp"
#include "src/errors.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <random>
#include <sstream>
#include <tuple>
#include <stdexcept>

#include "certify/attitude_step.hpp"
#include "certify/mp_interval.hpp"
#include "certify/position_step.hpp"
#include "exec/executor.hpp"
#include "src/thread_pool.hpp"

namespace ftstune {
namespace certify {

namespace {

AttitudeStepConfig attitude_config(const Problem& pb, const CertifySpec& s) {
  AttitudeStepConfig c;
  c.gains = pb.discrete;
  c.J = pb.plant.J;
  c.dt = pb.scenario.dt;
  c.psi_form = s.psi_form;
  c.morse_form = s.morse_form;
  c.condition = s.condition;
  c.rate_gamma = s.gamma;
  c.rate_alpha = s.alpha;
  return c;
}

PositionStepConfig position_config(const Problem& pb, const CertifySpec& s) {
  PositionStepConfig c;
  c.gains = pb.discrete;
  c.plant = pb.plant;
  c.dt = pb.scenario.dt;
  c.function = s.position_V;
  c.form = s.position_form;
  c.condition = s.condition;
  c.rate_gamma = s.gamma;
  c.rate_alpha = s.alpha;
  return c;
}

template <class F>
std::unique_ptr<BoxEvaluator> evaluator_of(const F& f, Enclosure e) {
  return std::make_unique<MeanValueEvaluator<F>>(f, e == Enclosure::centred);
}

/// The coordinates of the map the spec makes: hover attitude has the first six only.
std::vector<ResolvedCoordinate> map_coordinates(const CertifySpec& spec) {
  std::vector<ResolvedCoordinate> c = resolve_coordinates(spec);
  if (spec.function == Function::attitude && !is_tracking(spec)) c.resize(6);
  return c;
}

double relative_volume(const std::vector<double>& lo, const std::vector<double>& hi, const std::vector<double>& rlo,
                       const std::vector<double>& rhi) {
  double v = 1;
  for (size_t j = 0; j < lo.size(); ++j)
    if (rhi[j] > rlo[j]) v *= (hi[j] - lo[j]) / (rhi[j] - rlo[j]);
  return v;
}

}  // namespace

bool is_tracking(const CertifySpec& spec) {
  if (spec.function != Function::attitude) return false;
  for (const ResolvedCoordinate& c : resolve_coordinates(spec))
    for (int i = 6; i < 12; ++i)
      if (c.name == attitude_coordinates()[i] && (c.in_region || c.lower != 0 || c.upper != 0)) return true;
  return false;
}

std::unique_ptr<BoxEvaluator> make_evaluator(const Problem& pb, const CertifySpec& spec) {
  if (spec.function == Function::position) {
    if (pb.options.coupling != Coupling::fully_actuated)
      throw ProblemError("certify.function = \"position\" needs options.coupling = \"fully_actuated\" "
                                  "(the translational loop alone; the underactuated loop couples to the attitude)");
    return evaluator_of(PositionStep(position_config(pb, spec)), spec.enclosure);
  }
  if (is_tracking(spec)) return evaluator_of(AttitudeStep<true>(attitude_config(pb, spec)), spec.enclosure);
  return evaluator_of(AttitudeStep<false>(attitude_config(pb, spec)), spec.enclosure);
}

SampleCheck sample_certified(const BoxEvaluator& ev, const CertifySummary& s, long n, std::uint64_t seed) {
  SampleCheck out;
  std::vector<double> cum;
  std::vector<const Leaf*> leaves;
  double acc = 0;
  for (const Leaf& l : s.leaves) {
    if (l.verdict != Verdict::certified) continue;
    acc += relative_volume(l.lower, l.upper, s.lower, s.upper);
    cum.push_back(acc);
    leaves.push_back(&l);
  }
  if (leaves.empty() || n <= 0) return out;
  std::mt19937_64 rng(seed);
  const auto U = [&rng] { return std::generate_canonical<double, 64>(rng); };  // [0, 1)
  const int d = ev.dimension();
  std::vector<double> x(d);
  for (long i = 0; i < n; ++i) {
    const size_t k = std::min<size_t>(std::lower_bound(cum.begin(), cum.end(), U() * acc) - cum.begin(), cum.size() - 1);
    const Leaf& l = *leaves[k];
    for (int j = 0; j < d; ++j) x[j] = std::min(l.upper[j], l.lower[j] + U() * (l.upper[j] - l.lower[j]));
    const PointValue p = ev.evaluate_double(x.data());
    ++out.points;
    const double tol = 64 * kEps * (std::fabs(p.V) + std::fabs(p.V + p.g));
    if (!(p.g <= tol)) ++out.violations;  // NaN counts as a violation: reported, never silent
    if (std::isfinite(p.g)) {
      out.max_g = std::max(out.max_g, p.g);
      if (p.V > 0) out.max_g_over_V = std::max(out.max_g_over_V, p.g / p.V);
    }
  }
  return out;
}

CertifyResult certify_problem(const Problem& pb, const CertifySpec& spec, int threads,
                              std::function<void(long, long, double)> progress) {
  exec::ThreadExecutor ex(std::max(1, threads));
  return certify_problem(pb, spec, ex, std::move(progress));
}

CertifyResult describe_certification(const Problem& pb, const CertifySpec& spec) {
  CertifyResult R;
  R.spec = spec;
  R.tracking = is_tracking(spec);
  R.coordinates = map_coordinates(spec);
  (void)make_evaluator(pb, spec);  // throws ProblemError when (pb, spec) make no map
  const DiscreteGains& G = pb.discrete;
  if (spec.function == Function::attitude) {
    R.function_text = std::string("V_att (66) over one step of the discrete attitude law (60)-(80) on the LGVI (15), ") +
                      (R.tracking ? "tracking (Omega_d,k, Omega_d,k+1 coordinates)" : "hover (R_d = I)");
    R.parameters = {{"p", G.p},       {"K_1", G.K(0)},        {"K_2", G.K(1)},        {"K_3", G.K(2)},
                    {"kl", G.kl},     {"kp", G.kp},           {"Gamma", G.Gamma},     {"J_11", pb.plant.J(0, 0)},
                    {"J_22", pb.plant.J(1, 1)}, {"J_33", pb.plant.J(2, 2)}, {"J_12", pb.plant.J(0, 1)},
                    {"J_13", pb.plant.J(0, 2)}, {"J_23", pb.plant.J(1, 2)}, {"dt", pb.scenario.dt}};
  } else {
    R.function_text = std::string(spec.position_V == PositionLyapunov::V_l ? "V_l (46)" : "V_pos (35)") +
                      " over one step of the fully actuated translational loop (47), (15)";
    R.parameters = {{"p", G.p},         {"P_11", G.P(0, 0)}, {"P_22", G.P(1, 1)}, {"P_33", G.P(2, 2)},
                    {"P_12", G.P(0, 1)}, {"P_13", G.P(0, 2)}, {"P_23", G.P(1, 2)}, {"beta", G.beta},
                    {"kappa", G.kappa}, {"m", pb.plant.m},   {"dt", pb.scenario.dt}};
  }
  {
    std::ostringstream c;
    if (spec.condition == Condition::decrease) c << "dV = V(k+1) - V(k) < 0";
    else c << "dV + gamma V(k)^alpha < 0 with gamma = " << spec.gamma << ", alpha = " << spec.alpha;
    if (spec.v_min > 0) c << ", for V(k) > v_min = " << spec.v_min;
    R.condition_text = c.str();
  }
  return R;
}

CertifyResult certify_problem(const Problem& pb, const CertifySpec& spec, exec::Executor& executor,
                              std::function<void(long, long, double)> progress) {
  CertifyResult R = describe_certification(pb, spec);
  const std::unique_ptr<BoxEvaluator> ev = make_evaluator(pb, spec);
  CertifyOptions o;
  for (const ResolvedCoordinate& c : R.coordinates) {
    o.names.push_back(c.name);
    o.lower.push_back(c.lower);
    o.upper.push_back(c.upper);
  }
  o.use_v_min = spec.v_min > 0;
  o.v_min = spec.v_min;
  o.limits.max_depth = static_cast<int>(spec.max_depth);
  o.limits.max_boxes = spec.max_boxes;
  o.limits.max_seconds = spec.max_seconds;
  o.limits.refine_refuted_depth = static_cast<int>(spec.refine_refuted);
  o.executor = &executor;
  o.threads = executor.workers();
  o.progress = std::move(progress);
  R.summary = certify_region(*ev, o);
  if (R.summary.status == CertifyStatus::bad_input) throw ProblemError("certify: " + R.summary.message);
  R.samples = sample_certified(*ev, R.summary, spec.samples, spec.seed);
  return R;
}

std::optional<Problem> counterexample_problem(const Problem& pb, const CertifySpec& spec, const std::vector<double>& x) {
  if (is_tracking(spec)) return std::nullopt;
  Problem p = pb;
  p.scenario.reference = Reference{};
  p.scenario.reference.kind = TrajectoryKind::hover;
  p.scenario.reference.point = Vec3d::Zero();
  p.scenario.tf = 10 * pb.scenario.dt;
  p.options.coupling = Coupling::fully_actuated;
  p.options.heading = Vec3d(1, 0, 0);
  p.disturbance = Disturbances{};
  p.sensor = SensorNoise{};
  p.vehicle = VehicleSpec{};
  if (spec.function == Function::attitude) {
    p.scenario.b0 = Vec3d::Zero();
    p.scenario.v0 = Vec3d::Zero();
    p.scenario.R0 = so3_exp(Vec3d(x[0], x[1], x[2]));
    p.scenario.Omega0 = Vec3d(x[3], x[4], x[5]);
  } else {
    p.scenario.b0 = Vec3d(x[0], x[1], x[2]);
    p.scenario.v0 = Vec3d(x[3], x[4], x[5]);
    p.scenario.R0 = Mat3d::Identity();
    p.scenario.Omega0 = Vec3d::Zero();
  }
  return p;
}

// ---- the independent check ----------------------------------------------------------------

namespace {

/// g and V of functor f on MPFI over [lo, hi]: pieces of one term intersected, terms summed.
template <class F>
bool mp_enclose(const F& f, const PieceLayout& L, const std::vector<double>& lo, const std::vector<double>& hi,
                MpInterval& g, MpInterval& V) {
  FlagScope flags;
  std::vector<MpInterval> x;
  for (size_t j = 0; j < lo.size(); ++j) x.emplace_back(lo[j], hi[j]);
  MpInterval gp[kMaxPieces], vp[kMaxPieces];
  f(x.data(), gp, vp);
  const auto sum = [](const MpInterval* p, const int* term, int n) {
    MpInterval total(0.0);
    for (int t = 0; t < kMaxPieces; ++t) {
      bool any = false;
      MpInterval e = MpInterval::entire();
      for (int i = 0; i < n; ++i)
        if (term[i] == t) {
          e = any ? intersect(e, p[i]) : p[i];
          any = true;
        }
      if (any) total = total + e;
    }
    return total;
  };
  g = sum(gp, L.g_term, L.g_pieces);
  V = L.v_pieces > 0 ? sum(vp, L.v_term, L.v_pieces) : MpInterval::entire();
  return flags.clean();
}

/// Whether pred(g, V) holds on all of [lo, hi] by MPFI, bisecting (widest relative coordinate)
/// while evaluations stay within `budget`. Adds the evaluations made to `count`.
template <class F, class Pred>
bool mp_holds(const F& f, const PieceLayout& L, std::vector<double> lo, std::vector<double> hi,
              const std::vector<double>& rlo, const std::vector<double>& rhi, long budget, long& count, bool& split,
              Pred pred) {
  struct Box {
    std::vector<double> lo, hi;
  };
  std::vector<Box> stack{{std::move(lo), std::move(hi)}};
  long used = 0;
  while (!stack.empty()) {
    Box b = std::move(stack.back());
    stack.pop_back();
    if (used >= budget) return false;
    ++used;
    ++count;
    MpInterval g, V;
    if (mp_enclose(f, L, b.lo, b.hi, g, V) && pred(g, V)) continue;
    int best = -1;
    double bw = 0;
    for (size_t j = 0; j < b.lo.size(); ++j) {
      const double m = 0.5 * b.lo[j] + 0.5 * b.hi[j];
      if (!(m > b.lo[j] && m < b.hi[j])) continue;
      const double w = (b.hi[j] - b.lo[j]) / (rhi[j] - rlo[j]);
      if (w > bw) bw = w, best = static_cast<int>(j);
    }
    if (best < 0) return false;
    split = true;
    const double m = 0.5 * b.lo[best] + 0.5 * b.hi[best];
    Box left = b, right = b;
    left.hi[best] = m;
    right.lo[best] = m;
    stack.push_back(std::move(right));
    stack.push_back(std::move(left));
  }
  return true;
}

}  // namespace

long sub_box_budget(int dimension) { return 64L << std::min(14, std::max(0, dimension - 6)); }

namespace {

template <class F>
CheckResult check_with(const F& f, const BoxEvaluator& ev, const std::vector<double>& rlo,
                       const std::vector<double>& rhi, const Certificate& c, const CheckOptions& opt_in,
                       CheckResult R) {
  CheckOptions opt = opt_in;
  if (opt.max_sub_boxes <= 0) opt.max_sub_boxes = sub_box_budget(static_cast<int>(rlo.size()));
  const PieceLayout L = f.layout();
  std::mutex mu;
  const auto fail = [&](const std::string& m) {
    std::lock_guard<std::mutex> lock(mu);
    ++R.failures;
    if (R.messages.size() < 10) R.messages.push_back(m);
  };
  std::atomic<long> evaluations{0}, certified{0}, certified_split{0}, excluded{0};
  ThreadPool pool(std::max(1, opt.threads));
  pool.parallel_for(static_cast<int>(c.boxes.size()), [&](int i) {
    const Certificate::Box& b = c.boxes[i];
    if (b.verdict != Verdict::certified && b.verdict != Verdict::excluded && !b.violated_everywhere) return;
    PrecisionScope prec(opt.bits);
    long count = 0;
    bool split = false;
    bool ok;
    if (b.verdict == Verdict::certified) {
      ok = mp_holds(f, L, b.lower, b.upper, rlo, rhi, opt.max_sub_boxes, count, split,
                    [](const MpInterval& g, const MpInterval&) { return g.hi_lt(0.0); });
      ++certified;
      if (split) ++certified_split;
    } else if (b.violated_everywhere) {  // a refuted box claimed violated at every point: inf g >= 0 (V > v_min)
      const double vmin = c.v_min;
      ok = b.verdict == Verdict::refuted &&
           mp_holds(f, L, b.lower, b.upper, rlo, rhi, opt.max_sub_boxes, count, split,
                    [vmin](const MpInterval& g, const MpInterval& V) { return g.lo_ge(0.0) && (vmin <= 0 || V.lo_gt(vmin)); });
    } else {
      const double vmin = c.v_min;
      ok = vmin > 0 && mp_holds(f, L, b.lower, b.upper, rlo, rhi, opt.max_sub_boxes, count, split,
                                [vmin](const MpInterval&, const MpInterval& V) { return V.hi_le(vmin); });
      ++excluded;
    }
    evaluations += count;
    if (!ok) {
      std::ostringstream m;
      m.precision(17);
      m << "boxes[" << i << "] (" << to_string(b.verdict) << (b.violated_everywhere ? ", violated_everywhere" : "")
        << ") does not hold in MPFI at " << opt.bits << " bits within "
        << opt.max_sub_boxes << " sub-boxes: lower [";
      for (size_t j = 0; j < b.lower.size(); ++j) m << (j ? ", " : "") << b.lower[j];
      m << "], upper [";
      for (size_t j = 0; j < b.upper.size(); ++j) m << (j ? ", " : "") << b.upper[j];
      m << "]";
      fail(m.str());
    }
  });
  R.evaluations += evaluations;
  R.certified = certified;
  R.certified_split = certified_split;
  R.excluded = excluded;
  // Counterexamples: exactly one in each refuted box; each replays in double to its claimed
  // dV and V and is proved in MPFI at the point.
  std::vector<int> held(c.boxes.size(), 0);
  for (const Certificate::Point& p : c.counterexamples)
    if (p.leaf >= 0 && p.leaf < static_cast<long>(c.boxes.size())) ++held[p.leaf];
  for (size_t b = 0; b < c.boxes.size(); ++b)
    if ((c.boxes[b].verdict == Verdict::refuted) != (held[b] == 1)) {
      fail("counterexamples: box " + std::to_string(b) + " (" + to_string(c.boxes[b].verdict) + ") holds " +
           std::to_string(held[b]) + " counterexamples (a refuted box holds exactly one, any other none)");
    }
  for (size_t i = 0; i < c.counterexamples.size(); ++i) {
    const Certificate::Point& p = c.counterexamples[i];
    ++R.counterexamples;
    bool inside = p.leaf >= 0 && p.leaf < static_cast<long>(c.boxes.size()) && p.point.size() == rlo.size();
    if (inside) {
      const Certificate::Box& b = c.boxes[p.leaf];
      inside = b.verdict == Verdict::refuted;
      for (size_t j = 0; j < p.point.size() && inside; ++j) inside = b.lower[j] <= p.point[j] && p.point[j] <= b.upper[j];
    }
    if (p.point.size() != rlo.size()) {
      fail("counterexample " + std::to_string(i) + " has the wrong number of coordinates");
      continue;
    }
    const PointValue d = ev.evaluate_double(p.point.data());
    PrecisionScope prec(opt.bits);
    MpInterval g, V;
    const bool clean = mp_enclose(f, L, p.point, p.point, g, V);
    ++R.evaluations;
    const bool v_ok = c.v_min <= 0 || (d.V > c.v_min && V.lo_gt(c.v_min));
    if (!inside || !(d.g >= 0) || !clean || !g.lo_ge(0.0) || !v_ok) {
      std::ostringstream m;
      m << "counterexamples[" << i << "]" << (inside ? "" : " lies in no refuted box") << ": dV in double " << d.g
        << ", MPFI inf dV " << g.lo_down() << (clean ? "" : " (undecided branch)");
      fail(m.str());
    }
    for (const auto& [name, claimed, replayed] : {std::tuple<const char*, double, double>{"dV", p.dV, d.g},
                                                   std::tuple<const char*, double, double>{"V", p.V, d.V}})
      if (!(claimed == replayed)) {
        std::ostringstream m;
        m.precision(17);
        m << "counterexamples[" << i << "]." << name << ": the certificate says " << claimed
          << ", the replay in double gives " << replayed;
        fail(m.str());
      }
    if (!(p.enclosure_lo <= p.enclosure_hi) || !(p.enclosure_lo >= 0) || !(p.enclosure_hi >= g.lo_down()) ||
        !(p.enclosure_lo <= g.hi_up()))
      fail("counterexamples[" + std::to_string(i) +
           "].dV_enclosure: not an interval with lower bound >= 0 meeting the MPFI enclosure at the point");
  }
  return R;
}

}  // namespace

Certificate certificate_of(const CertifyResult& R) {
  const CertifySummary& S = R.summary;
  Certificate c;
  c.coordinates = S.names;
  c.lower = S.lower;
  c.upper = S.upper;
  c.tree = S.tree;
  c.v_min = R.spec.v_min;
  for (const Leaf& l : S.leaves)
    c.boxes.push_back({l.lower, l.upper, l.verdict, l.depth, l.verdict == Verdict::refuted && l.violated_everywhere});
  for (const Counterexample& x : S.counterexamples)
    c.counterexamples.push_back({x.point, x.g_double, x.V_double, x.g.lo(), x.g.hi(), x.leaf});
  c.fractions = S.fractions;
  c.certified_of_judged = S.certified_of_judged;
  c.status = to_string(S.status);
  c.hit_depth = S.hit_depth;
  c.hit_boxes = S.hit_boxes;
  c.hit_time = S.hit_time;
  c.max_depth_reached = S.max_depth_reached;
  c.samples = R.samples;
  return c;
}

CheckResult check_certificate(const Problem& pb, const CertifySpec& spec, const Certificate& c, const CheckOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  CheckResult R;
  const auto fail = [&R](const std::string& m) {
    ++R.failures;
    if (R.messages.size() < 10) R.messages.push_back(m);
  };
  // The region: the spec's, coordinate by coordinate.
  const std::vector<ResolvedCoordinate> coords = map_coordinates(spec);
  std::vector<double> rlo, rhi;
  for (const ResolvedCoordinate& rc : coords) rlo.push_back(rc.lower), rhi.push_back(rc.upper);
  bool same = c.coordinates.size() == coords.size() && c.lower == rlo && c.upper == rhi;
  for (size_t j = 0; same && j < coords.size(); ++j) same = c.coordinates[j] == coords[j].name;
  if (!same) {
    fail("coordinates, region: not the problem's [certify] coordinates and region");
    R.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return R;
  }
  // The leaves tile the region: the bisection tree replayed from the region gives them
  // exactly, each at its claimed depth.
  bool tiled = true;
  {
    const int n = static_cast<int>(rlo.size());
    size_t ti = 0, li = 0;
    bool ok = true;
    struct Frame {
      std::vector<double> lo, hi;
      long depth;
    };
    std::vector<Frame> stack{{rlo, rhi, 0}};
    while (!stack.empty() && ok) {
      Frame f = std::move(stack.back());
      stack.pop_back();
      if (ti >= c.tree.size()) {
        ok = false;
        break;
      }
      const int d = c.tree[ti++];
      if (d < 0) {
        ok = li < c.boxes.size() && c.boxes[li].lower == f.lo && c.boxes[li].upper == f.hi;
        if (!ok && li < c.boxes.size()) {
          fail("boxes[" + std::to_string(li) + "], tree: not the box the recorded bisection tree gives there");
          tiled = false;
        }
        if (ok && c.boxes[li].depth != f.depth)
          fail("boxes[" + std::to_string(li) + "].depth: " + std::to_string(c.boxes[li].depth) +
               " is not its depth in the tree, " + std::to_string(f.depth));
        ++li;
        continue;
      }
      if (d >= n) {
        ok = false;
        break;
      }
      const double m = Interval(f.lo[d], f.hi[d]).mid();
      Frame left = f, right = f;
      left.hi[d] = m;
      right.lo[d] = m;
      ++left.depth, ++right.depth;
      stack.push_back(std::move(right));
      stack.push_back(std::move(left));
    }
    if (tiled && (!ok || ti != c.tree.size() || li != c.boxes.size())) {
      tiled = false;
      fail("tree: the recorded bisection tree does not give the boxes (" + std::to_string(li) + " leaves of " +
           std::to_string(c.boxes.size()) + " matched)");
    }
  }
  // The fractions, certified_of_judged, the status and the depth figures are the leaves'.
  {
    long double v[4] = {0, 0, 0, 0}, everywhere = 0;
    long deepest = 0;
    bool undecided_at_limit = false;
    for (const Certificate::Box& b : c.boxes) {
      v[static_cast<int>(b.verdict)] += relative_volume(b.lower, b.upper, rlo, rhi);
      if (b.violated_everywhere) everywhere += relative_volume(b.lower, b.upper, rlo, rhi);
      deepest = std::max(deepest, b.depth);
      undecided_at_limit = undecided_at_limit || (b.verdict == Verdict::undecided && b.depth >= spec.max_depth);
    }
    const double claimed[4] = {c.fractions.certified, c.fractions.refuted, c.fractions.excluded, c.fractions.undecided};
    for (int k = 0; k < 4; ++k)
      if (std::fabs(double(v[k]) - claimed[k]) > 1e-12)  // the leaves' volumes summed differently: ~1e-16
        fail(std::string("fractions.") + to_string(static_cast<Verdict>(k)) + ": " + std::to_string(claimed[k]) +
             " is not the leaves' volume " + std::to_string(double(v[k])));
    if (std::fabs(double(everywhere) - c.fractions.violated_everywhere) > 1e-12)
      fail("fractions.violated_everywhere: " + std::to_string(c.fractions.violated_everywhere) +
           " is not the volume of the boxes marked violated_everywhere, " + std::to_string(double(everywhere)));
    const long double judged = v[0] + v[1] + v[3];
    const double of_judged = judged > 0 ? double(v[0] / judged) : 0.0;
    if (std::fabs(of_judged - c.certified_of_judged) > 1e-12)
      fail("certified_of_judged: " + std::to_string(c.certified_of_judged) + " is not the leaves' " +
           std::to_string(of_judged));
    const bool complete = v[3] == 0 && !c.hit_boxes && !c.hit_time;
    if (c.status != (complete ? "complete" : "limits_reached"))
      fail("status: \"" + c.status + "\" is not the leaves' \"" + (complete ? "complete" : "limits_reached") +
           "\" (undecided volume " + std::to_string(double(v[3])) + ", limits.hit_boxes " +
           (c.hit_boxes ? "true" : "false") + ", limits.hit_time " + (c.hit_time ? "true" : "false") + ")");
    if (v[3] > 0 && !c.hit_boxes && !c.hit_time && !c.hit_depth)
      fail("limits.hit_boxes, limits.hit_time, limits.hit_depth: undecided leaves, yet no limit was hit");
    if (c.hit_depth && !undecided_at_limit) fail("limits.hit_depth: no undecided leaf lies at max_depth");
    if (c.max_depth_reached != deepest)
      fail("max_depth_reached: " + std::to_string(c.max_depth_reached) + " is not the deepest leaf's depth " +
           std::to_string(deepest));
  }
  if (c.v_min != spec.v_min) fail("v_min: not the problem's certify.v_min");
  const std::unique_ptr<BoxEvaluator> ev = make_evaluator(pb, spec);
  if (spec.function == Function::position)
    R = check_with(PositionStep(position_config(pb, spec)), *ev, rlo, rhi, c, opt, R);
  else if (is_tracking(spec))
    R = check_with(AttitudeStep<true>(attitude_config(pb, spec)), *ev, rlo, rhi, c, opt, R);
  else
    R = check_with(AttitudeStep<false>(attitude_config(pb, spec)), *ev, rlo, rhi, c, opt, R);
  // The seeded sampling of the certified boxes replays to the claimed figures.
  if (tiled) {
    CertifySummary S;
    S.lower = rlo;
    S.upper = rhi;
    for (const Certificate::Box& b : c.boxes) {
      Leaf l;
      l.lower = b.lower;
      l.upper = b.upper;
      l.verdict = b.verdict;
      S.leaves.push_back(std::move(l));
    }
    const SampleCheck s = sample_certified(*ev, S, spec.samples, spec.seed);
    const std::tuple<const char*, double, double> figures[] = {
        {"points", double(c.samples.points), double(s.points)},
        {"violations", double(c.samples.violations), double(s.violations)},
        {"max_dV", c.samples.max_g, s.max_g},
        {"max_dV_over_V", c.samples.max_g_over_V, s.max_g_over_V}};
    for (const auto& [name, claimed, replayed] : figures)
      if (!(claimed == replayed)) {
        std::ostringstream m;
        m.precision(17);
        m << "samples." << name << ": the certificate says " << claimed << ", the seeded sampling replays to "
          << replayed;
        fail(m.str());
      }
  }
  R.ok = R.failures == 0;
  R.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return R;
}

}  // namespace certify
}  // namespace ftstune
