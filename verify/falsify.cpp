#include "verify/falsify.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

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

double falsify_objective(const Problem& p, const FalsifySettings& s, std::string* status) {
  RolloutWorkspace<double> ws;
  ws.prepare(p);
  const RolloutResult res = rollout(p, s.scheme, ws);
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

namespace {
void check_box(const FalsifySettings& s) {
  const FalsifyBox& b = s.box;
  if (!b.rotation_center.allFinite()) throw std::invalid_argument("the rotation centre must be 3 finite numbers");
  const std::pair<const char*, double> widths[] = {{"rotation_max", b.rotation_max}, {"omega_max", b.omega_max},
                                                   {"position_max", b.position_max}, {"velocity_max", b.velocity_max},
                                                   {"torque_max", b.torque_max}};
  for (const auto& [name, w] : widths)
    if (!(w >= 0 && std::isfinite(w)))
      throw std::invalid_argument(std::string(name) + " must be finite and >= 0 (got " + std::to_string(w) + ")");
  if (s.budget < 1 || s.budget > 1000000000L) throw std::invalid_argument("the budget must be between 1 and 1e9 rollouts");
}
}  // namespace

FalsifyResult falsify(const Problem& pb, const FalsifySettings& s) {
  check_box(s);
  FalsifyResult out;
  std::vector<double> lo, hi;
  bounds(s, lo, hi);
  const int n = dimension(s);
  // the search: global, then a local polish from its best point
  double best = -HUGE_VAL;
  std::vector<double> best_x((size_t)n, 0.0);
  const std::function<double(const std::vector<double>&)> f = [&](const std::vector<double>& x) {
    const double v = falsify_objective(falsify_problem(pb, s, x), s);
    if (v > best) best = v, best_x = x;
    out.search_best_so_far.push_back(best);
    return -v;
  };
  OptimizeSettings os;
  os.seed = s.seed;
  os.max_evals = std::max<long>(1, s.budget * 4 / 5);
  os.xtol_rel = 1e-10;
  os.ftol_rel = 0;
  // start from a seeded point of the box, not its centre: the centre is the nominal initial
  // condition, which (with the analytic v_d(0)) sits exactly on the singularity of (37)
  std::vector<double> x0((size_t)n);
  std::uint64_t st0 = Disturbance::splitmix64(s.seed ^ 0xC3C3C3C3ULL);
  for (int i = 0; i < n; ++i) {
    st0 = Disturbance::splitmix64(st0);
    x0[i] = lo[i] + (hi[i] - lo[i]) * (static_cast<double>(st0 >> 11) * 0x1.0p-53);
  }
  const OptimizeResult g = nlopt_minimize(s.optimizer, f, x0, lo, hi, os);
  os.max_evals = std::max<long>(1, s.budget - static_cast<long>(out.search_best_so_far.size()));
  const OptimizeResult l = nlopt_minimize(s.local, f, best_x, lo, hi, os);
  out.optimizer_status = g.termination + " then " + l.termination;
  out.search_evaluations = static_cast<long>(out.search_best_so_far.size());
  out.search.x = best_x;
  out.search.problem = falsify_problem(pb, s, best_x);
  out.search.objective = falsify_objective(out.search.problem, s, &out.search.status);
  // the baseline: uniform random samples in the same box, same budget and seed
  std::uint64_t state = Disturbance::splitmix64(s.seed ^ 0x5A5A5A5AULL);
  double rbest = -HUGE_VAL;
  std::vector<double> rx((size_t)n), rbest_x;
  for (long e = 0; e < out.search_evaluations; ++e) {
    throw_if_interrupted("the random baseline of falsify");
    for (int i = 0; i < n; ++i) {
      state = Disturbance::splitmix64(state);
      rx[i] = lo[i] + (hi[i] - lo[i]) * (static_cast<double>(state >> 11) * 0x1.0p-53);
    }
    const double v = falsify_objective(falsify_problem(pb, s, rx), s);
    if (v > rbest) rbest = v, rbest_x = rx;
  }
  out.random_evaluations = out.search_evaluations;
  out.random.x = rbest_x;
  out.random.problem = falsify_problem(pb, s, rbest_x);
  out.random.objective = falsify_objective(out.random.problem, s, &out.random.status);
  return out;
}

}  // namespace ftstune
