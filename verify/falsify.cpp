#include "verify/falsify.hpp"
#include "src/errors.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>

#include "batch/engine.hpp"
#include "exec/executor.hpp"
#include "src/disturbance.hpp"
#include "src/interrupt.hpp"
#include "src/optimize.hpp"
#include "src/rollout.hpp"
#include "src/run_summary.hpp"

namespace ftstune {

namespace {
int dimension(const FalsifySettings& s) { return s.box.torque_max > 0 ? 15 : 12; }
/// The box of the search variables: rotation vector, Ω0, b0 − b_d(0), v0 − v_d(0), and
/// (when torque_max > 0) a constant torque, in that order.
void bounds(const FalsifySettings& s, std::vector<double>& lo, std::vector<double>& hi) {
  const FalsifyBox& b = s.box;
  lo.clear();
  hi.clear();
  for (int i = 0; i < 3; ++i) lo.push_back(b.rotation_center(i) - b.rotation_max), hi.push_back(b.rotation_center(i) + b.rotation_max);
  const double half_widths[] = {b.omega_max, b.position_max, b.velocity_max, b.torque_max};
  for (int group = 0; group < dimension(s) / 3 - 1; ++group)
    for (int i = 0; i < 3; ++i) lo.push_back(-half_widths[group]), hi.push_back(half_widths[group]);
}
}  // namespace

Problem falsify_problem(const Problem& pb, const FalsifySettings& s, const std::vector<double>& x) {
  Problem p = pb;
  const ReferenceSample r0 = pb.scenario.reference.at(0.0);
  p.scenario.R0 = so3_exp(Vec3d(x[0], x[1], x[2]));
  p.scenario.Omega0 = Vec3d(x[3], x[4], x[5]);
  p.scenario.b0 = r0.b + Vec3d(x[6], x[7], x[8]);
  p.scenario.v0 = r0.v + Vec3d(x[9], x[10], x[11]);
  if (dimension(s) == 15) {
    p.disturbance.torque = Disturbance{};
    p.disturbance.torque.kind = DisturbanceKind::constant;
    p.disturbance.torque.vector = Vec3d(x[12], x[13], x[14]);
  }
  return p;
}

namespace {
/// The objective of p's rollout `res`, whose rows are in ws.
double objective_of(const Problem& p, const FalsifySettings& s, const RolloutResult& res,
                    const RolloutWorkspace<double>& ws, std::string* status) {
  if (status) *status = to_string(res.status);
  if (!res.ok()) {
    // the worst outcome: above any finite objective, earlier failures worse
    return 1e6 * (2.0 - static_cast<double>(std::max<long>(res.step, 0)) / std::max<long>(ws.steps, 1));
  }
  const RunSummary sum = summarize(p, s.scheme, res, ws);
  switch (s.objective) {
    case FalsifyObjective::dV_max: return sum.total.dV_max;
    case FalsifyObjective::final_error: return sum.final_position_error + sum.final_attitude_error;
    case FalsifyObjective::settling_time: return sum.settling_time ? *sum.settling_time : p.scenario.tf;
  }
  return 0;
}
}  // namespace

double falsify_objective(const Problem& p, const FalsifySettings& s, std::string* status) {
  RolloutWorkspace<double> ws;
  ws.prepare(p);
  ClosedLoopModel<double> model = closed_loop_model(p, s.scheme);
  model.record_V_ct = false;  // no objective reads it
  return objective_of(p, s, rollout<double>(model, initial_state<double>(p), ws), ws, status);
}

namespace {
/// falsify_objective of each problem, through the rollout engine (W at a time in SIMD lanes,
/// bitwise the scalar rollout, so the values are falsify_objective's).
class LaneObjective {
 public:
  /// Throws UsageError for a $FTSTUNE_SIMD_ISA naming no kernel here.
  LaneObjective(const Problem& pb, const FalsifySettings& s) : s_(s), engine_(s.scheme, options()) {
    width_ = engine_.flies_in_lanes(pb) ? static_cast<std::size_t>(engine_.lanes()) : 1;
  }
  /// Points per call (1: the horizon is too long for the lanes, one by one).
  std::size_t width() const { return width_; }
  void evaluate(const std::vector<Problem>& pbs, std::size_t count, double* out) {
    ptr_.clear();
    for (std::size_t i = 0; i < count; ++i) ptr_.push_back(&pbs[i]);
    engine_.fly(ptr_.data(), count, [&](std::size_t i, const RolloutResult& res, const RolloutWorkspace<double>& ws) {
      out[i] = objective_of(pbs[i], s_, res, ws, nullptr);
    });
  }

 private:
  static batch::EngineOptions options() {
    batch::EngineOptions opt;
    opt.batch.record_V_ct = false;  // as falsify_objective
    return opt;
  }
  const FalsifySettings& s_;
  batch::RolloutEngine engine_;
  std::size_t width_ = 1;
  std::vector<const Problem*> ptr_;
};
}  // namespace

namespace {
void check_box(const FalsifySettings& s) {
  const FalsifyBox& b = s.box;
  if (!b.rotation_center.allFinite()) throw InputError("the rotation centre must be 3 finite numbers");
  const std::pair<const char*, double> widths[] = {{"rotation_max", b.rotation_max}, {"omega_max", b.omega_max},
                                                   {"position_max", b.position_max}, {"velocity_max", b.velocity_max},
                                                   {"torque_max", b.torque_max}};
  for (const auto& [name, w] : widths)
    if (!(w >= 0 && std::isfinite(w)))
      throw InputError(std::string(name) + " must be finite and >= 0 (got " + std::to_string(w) + ")");
  if (s.budget < 1 || s.budget > 1000000000L) throw InputError("the budget must be between 1 and 1e9 rollouts");
}
}  // namespace

namespace {
/// The i-th point of a uniform sample of the box: n draws of the splitmix64 chain `state`.
void draw(std::uint64_t& state, const std::vector<double>& lo, const std::vector<double>& hi, std::vector<double>& x) {
  for (std::size_t i = 0; i < x.size(); ++i) {
    state = Disturbance::splitmix64(state);
    x[i] = lo[i] + (hi[i] - lo[i]) * (static_cast<double>(state >> 11) * 0x1.0p-53);
  }
}
constexpr std::uint64_t kBaselineTasks = 15;  // with the search: 16 tasks, within every executor's window
}  // namespace

FalsifyResult falsify(const Problem& pb, const FalsifySettings& s) {
  exec::ThreadExecutor one(1);
  return falsify(pb, s, one);
}

namespace {

/// The random baseline's tasks: consecutive runs of the uniform sample (the search's budget
/// and seed), task t over points [first[t], first[t + 1]), starting at state_at[t] of the
/// splitmix64 chain.
struct BaselineTasks {
  std::vector<std::uint64_t> first, state_at;
  std::uint64_t count() const { return state_at.size(); }

  BaselineTasks(const FalsifySettings& s, int n) {
    const std::uint64_t budget = static_cast<std::uint64_t>(s.budget);
    const std::uint64_t tasks = std::min<std::uint64_t>(budget, kBaselineTasks);
    first.resize(tasks + 1);
    state_at.resize(tasks);
    std::uint64_t state = Disturbance::splitmix64(s.seed ^ 0x5A5A5A5AULL);
    for (std::uint64_t t = 0; t <= tasks; ++t) first[t] = budget * t / tasks;
    for (std::uint64_t t = 0; t < tasks; ++t) {
      state_at[t] = state;
      for (std::uint64_t e = first[t]; e < first[t + 1]; ++e)
        for (int i = 0; i < n; ++i) state = Disturbance::splitmix64(state);
    }
  }
  /// Point e of the sample.
  std::vector<double> point(std::uint64_t e, const std::vector<double>& lo, const std::vector<double>& hi) const {
    std::uint64_t t = 0;
    while (first[t + 1] <= e) ++t;
    std::uint64_t state = state_at[t];
    std::vector<double> x(lo.size());
    for (std::uint64_t i = first[t]; i <= e; ++i) draw(state, lo, hi, x);
    return x;
  }
};

/// The search (a global NLopt run, then a local polish from its best point): its record holds
/// the best point, then the best objective after each evaluation; fail_bits 1 and the message
/// in `row` for a bad optimiser (raised on every process after the run).
exec::Record search_task(const Problem& pb, const FalsifySettings& s, const std::vector<double>& lo,
                         const std::vector<double>& hi) {
  exec::Record rec;
  const std::size_t n = lo.size();
  double best = -HUGE_VAL;
  std::vector<double> best_x(n, 0.0), so_far;
  const std::function<double(const std::vector<double>&)> f = [&](const std::vector<double>& x) {
    const double v = falsify_objective(falsify_problem(pb, s, x), s);
    if (v > best) best = v, best_x = x;
    so_far.push_back(best);
    return -v;
  };
  OptimizeSettings os;
  os.seed = s.seed;
  os.max_evals = std::max<long>(1, s.budget * 4 / 5);
  os.xtol_rel = 1e-10;
  os.ftol_rel = 0;
  // start from a seeded point of the box, not its centre: the centre is the nominal initial
  // condition, which (with the analytic v_d(0)) sits exactly on the singularity of (37)
  std::vector<double> x0(n);
  std::uint64_t st0 = Disturbance::splitmix64(s.seed ^ 0xC3C3C3C3ULL);
  draw(st0, lo, hi, x0);
  try {
    const OptimizeResult g = nlopt_minimize(s.optimizer, f, x0, lo, hi, os);
    os.max_evals = std::max<long>(1, s.budget - static_cast<long>(so_far.size()));
    const OptimizeResult l = nlopt_minimize(s.local, f, best_x, lo, hi, os);
    rec.row = g.termination + " then " + l.termination;
  } catch (const UsageError& e) {
    rec.fail_bits = 1;
    rec.row = e.what();
    return rec;
  }
  rec.figures = best_x;
  rec.figures.insert(rec.figures.end(), so_far.begin(), so_far.end());
  return rec;
}

/// Baseline task t (1-based): its record holds the running maxima (index, value), each point
/// that beat every earlier one of its task; W points at a time through the rollout engine.
exec::Record baseline_task(const Problem& pb, const FalsifySettings& s, const BaselineTasks& bt, std::uint64_t t,
                           const std::vector<double>& lo, const std::vector<double>& hi) {
  exec::Record rec;
  std::uint64_t state = bt.state_at[t - 1];
  std::vector<double> x(lo.size());
  double best = -HUGE_VAL;
  LaneObjective lanes(pb, s);  // the same values as one by one
  const std::size_t W = lanes.width();
  std::vector<Problem> points(W);
  std::vector<double> values(W);
  for (std::uint64_t e = bt.first[t - 1]; e < bt.first[t];) {
    throw_if_interrupted("the random baseline of falsify");
    const std::size_t count = static_cast<std::size_t>(std::min<std::uint64_t>(W, bt.first[t] - e));
    for (std::size_t i = 0; i < count; ++i) {
      draw(state, lo, hi, x);
      points[i] = falsify_problem(pb, s, x);
    }
    lanes.evaluate(points, count, values.data());
    for (std::size_t i = 0; i < count; ++i, ++e)
      if (values[i] > best) best = values[i], rec.figures.push_back(static_cast<double>(e)), rec.figures.push_back(values[i]);
  }
  return rec;
}

/// The baseline's best point among its first `used` points: the first point of their maximum
/// (each task's running maxima hold its prefix maxima, first occurrences first).
std::uint64_t baseline_best(const exec::TaskResults& tr, std::uint64_t tasks, std::uint64_t used) {
  double rbest = -HUGE_VAL;
  std::uint64_t rbest_e = 0;
  for (std::uint64_t t = 1; t <= tasks; ++t) {
    const std::vector<double>& m = tr.records[t].figures;
    double cand = -HUGE_VAL;
    std::uint64_t cand_e = 0;
    bool have = false;
    for (std::size_t j = 0; j + 1 < m.size(); j += 2)
      if (static_cast<std::uint64_t>(m[j]) < used) cand_e = static_cast<std::uint64_t>(m[j]), cand = m[j + 1], have = true;
    if (have && cand > rbest) rbest = cand, rbest_e = cand_e;
  }
  return rbest_e;
}

}  // namespace

FalsifyResult falsify(const Problem& pb, const FalsifySettings& s, exec::Executor& executor) {
  check_box(s);
  { const LaneObjective check(pb, s); }  // a bad $FTSTUNE_SIMD_ISA: UsageError before any work
  FalsifyResult out;
  std::vector<double> lo, hi;
  bounds(s, lo, hi);
  const int n = dimension(s);
  const BaselineTasks bt(s, n);
  const std::uint64_t tasks = bt.count();
  // task 0: the search; tasks 1..: the baseline
  const exec::SampleFn task = [&](std::uint64_t k) {
    return k == 0 ? search_task(pb, s, lo, hi) : baseline_task(pb, s, bt, k, lo, hi);
  };
  exec::ExecOptions eo;
  eo.chunk = 1;  // the search is one long task: nothing may wait behind it
  const exec::TaskResults tr = exec::map_tasks(executor, 1 + tasks, task, eo);
  exec::raise_if_failed(tr.exec, "falsify");
  const exec::Record& search = tr.records[0];
  if (search.fail_bits) throw UsageError(search.row);
  out.optimizer_status = search.row;
  const std::vector<double> best_x(search.figures.begin(), search.figures.begin() + n);
  out.search_best_so_far.assign(search.figures.begin() + n, search.figures.end());
  out.search_evaluations = static_cast<long>(out.search_best_so_far.size());
  out.search.x = best_x;
  out.search.problem = falsify_problem(pb, s, best_x);
  out.search.objective = falsify_objective(out.search.problem, s, &out.search.status);
  // the baseline over as many points as the search evaluated (the local polish gets at least
  // one evaluation, so the search may use budget + 1; the baseline drew `budget` points)
  const std::uint64_t used = std::min<std::uint64_t>(static_cast<std::uint64_t>(out.search_evaluations), bt.first[tasks]);
  out.random_evaluations = static_cast<long>(used);
  out.random.x = bt.point(baseline_best(tr, tasks, used), lo, hi);  // the first point if none beat -inf
  out.random.problem = falsify_problem(pb, s, out.random.x);
  out.random.objective = falsify_objective(out.random.problem, s, &out.random.status);
  return out;
}

}  // namespace ftstune
