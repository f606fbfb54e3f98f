#include "verify/tolerance.hpp"
#include "src/errors.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "exec/executor.hpp"
#include "src/attitude_law.hpp"
#include "src/interrupt.hpp"
#include "src/rollout.hpp"

namespace ftstune {

ToleranceBound tolerance_bound(double kl, double dt, double p, double s_max, double psi_max) {
  if (!(psi_max > 0 && psi_max < 1)) throw InputError("psi_max must satisfy 0 < psi_max < 1 (eq 81)");
  if (!(s_max > 0 && std::isfinite(s_max))) throw InputError("s_max must be finite and > 0 (eq 81)");
  if (!(kl > 0 && dt > 0 && p > 1 && p < 2)) throw InputError("kl, dt must be > 0 and 1 < p < 2");
  ToleranceBound b;
  b.bound_impulse = kl * dt * (std::pow(psi_max, 2 / p) + std::pow(s_max, 2 / p)) / psi_max;  // (82)
  b.bound_torque = b.bound_impulse / dt;
  return b;
}

ToleranceReadings tolerance_readings(const Problem& pb, double s_max, double psi_max) {
  const double kl = pb.discrete.kl, p = pb.discrete.p;
  const double lambda_min = Eigen::SelfAdjointEigenSolver<Mat3d>(pb.plant.J).eigenvalues().minCoeff();
  ToleranceReadings r;
  r.printed = tolerance_bound(kl, pb.scenario.dt, p, s_max, psi_max).bound_torque;                 // (82)
  r.exponent_1p = kl * (std::pow(psi_max, 1 / p) + std::pow(s_max, 1 / p)) / psi_max;                // (87)-(88)
  r.J_weighted = kl * (std::pow(lambda_min * psi_max * psi_max, 1 / p) + std::pow(s_max, 2 / p)) / psi_max;
  return r;
}

double steady_state_torque(const Problem& pb, double s_max, double psi_max, const Vec3d& d) {
  const DiscreteGains& g = pb.discrete;
  const double q = g.q();
  // at rest in the steady state ω* = 0, so ψ* = k_l z_K(Q*) and |ψ*| = k_l |s_K|^{1 − 2q}:
  // N's two conditions bound |ψ*| by k_l s_max^{2/p − 1} and by Ψ_max
  const double psi_lim = std::min(g.kl * std::pow(s_max, 2 / g.p - 1), psi_max);
  const Vec3d Jd = pb.plant.J.inverse() * d.normalized();
  const Vec3d j = Jd.normalized();
  const double a = std::pow(psi_lim * psi_lim * j.dot(pb.plant.J * j), q);  // (ψ*ᵀJψ*)^q of (69)
  // (1 − Φ)ψ* = ΔtJ⁻¹τ with 1 − Φ = 2Γ/(a + Γ)
  return 2 * g.Gamma * psi_lim / (pb.scenario.dt * Jd.norm() * (a + g.Gamma));
}

NeighbourhoodCheck check_neighbourhood(const Vec3d& K, double s_max, int directions) {
  NeighbourhoodCheck c;
  c.directions = directions;
  const double golden = M_PI * (3 - std::sqrt(5.0));
  for (int i = 0; i < directions; ++i) {
    const double z = 1 - 2 * (i + 0.5) / directions, r = std::sqrt(1 - z * z);
    const Vec3d n(r * std::cos(golden * i), r * std::sin(golden * i), z);
    bool exited = false, inside = true;
    for (double th = 1e-3; th <= M_PI; th += 1e-3) {
      const Mat3d Q = so3_exp(Vec3d(th * n));
      if (s_K(Q, K).norm() > s_max) {
        exited = true;
        c.max_exit_angle = std::max(c.max_exit_angle, th);
        break;
      }
      if (inside && !in_S(Q)) inside = false;
    }
    c.exits_before_pi += exited;
    c.stay_in_S += inside;
  }
  return c;
}

bool in_S(const Mat3d& Q) {
  for (int a = 0; a < 3; ++a) {
    if (Q(a, a) < 0) return false;
    for (int b = a + 1; b < 3; ++b)
      if (Q(a, b) * Q(b, a) > 0) return false;
  }
  return true;
}

bool in_N_around_identity(const Mat3d& Q, const Vec3d& psi, const Vec3d& K, const NeighbourhoodN& n) {
  return s_K(Q, K).norm() <= n.s_max && psi.norm() <= n.psi_max && Q(0, 0) >= 0 && Q(1, 1) >= 0 && Q(2, 2) >= 0 &&
         attitude_error_angle(Q) <= n.theta_max && (!n.strict_S || in_S(Q));
}

NeighbourhoodN neighbourhood_of_identity(const Vec3d& K, double s_max, double psi_max) {
  NeighbourhoodN n;
  n.s_max = s_max;
  n.psi_max = psi_max;
  // one ray step beyond the largest exit angle: every state of the component around I
  n.theta_max = check_neighbourhood(K, s_max).max_exit_angle + 1e-3;
  return n;
}

namespace {
double uniform01(std::uint64_t& state) {
  state = Disturbance::splitmix64(state);
  return static_cast<double>(state >> 11) * 0x1.0p-53;
}
}  // namespace

std::vector<Problem> tolerance_initial_conditions(const Problem& pb, const ToleranceSettings& s) {
  std::vector<Problem> out;
  out.push_back(pb);
  for (int i = 1; i < s.initial_conditions; ++i) {
    std::uint64_t state = Disturbance::splitmix64(s.seed ^ Disturbance::splitmix64(0x1C0FFEEull + i));
    const double z = 2 * uniform01(state) - 1, phi = 2 * M_PI * uniform01(state);
    const double r = std::sqrt(std::max(0.0, 1 - z * z));
    const Vec3d n(r * std::cos(phi), r * std::sin(phi), z);
    const double theta = s.ic_rotation * uniform01(state);
    Disturbance ball;  // a point uniform in the ball |w| ≤ ic_omega, from (state, i)
    ball.kind = DisturbanceKind::random;
    ball.bound = s.ic_omega;
    ball.seed = state;
    Problem p = pb;
    p.scenario.R0 = pb.scenario.R0 * so3_exp(Vec3d(theta * n));
    p.scenario.Omega0 = pb.scenario.Omega0 + ball.at(0.0, i);
    out.push_back(p);
  }
  return out;
}

double tolerance_case_horizon(double tf, double dt, double enter_by, double frequency) {
  const double t_enter = enter_by * tf;
  const double window = std::max(tf - t_enter, 1 / frequency);
  return std::max(tf, std::ceil((t_enter + window) / dt - 1e-9) * dt);
}

namespace {

/// The rollout of pb in ws (prepared here when it does not fit), scored from t_enter on.
bool enters(const Problem& pb, const NeighbourhoodN& n, double t_enter, RolloutWorkspace<double>& ws) {
  if (!ws.fits(pb)) ws.prepare(pb);
  const RolloutResult res = rollout(pb, Scheme::discrete, ws);
  if (!res.ok()) return false;
  const long N = ws.steps;
  const long k0 = std::min(N, static_cast<long>(std::ceil(t_enter / pb.scenario.dt - 1e-9)));
  for (long k = k0; k <= N; ++k) {
    const auto& r = ws.rows[k];
    if (!in_N_around_identity(Mat3d(r.Rd.transpose() * r.R), r.psi, pb.discrete.K, n)) return false;
  }
  return true;
}

struct Case {
  std::string name;
  Disturbance shape;  // with unit magnitude; scaled by δ
  double tf = 0;      // this case's horizon (a sinusoid's scored window covers one period)
};

Problem with_torque(const Problem& pb, const Disturbance& unit, double delta, double tf) {
  Problem p = pb.on_grid({pb.scenario.dt, tf});
  Disturbance d = unit;
  if (d.kind == DisturbanceKind::random) d.bound = delta;
  else d.vector = unit.vector * delta;
  p.disturbance.torque = d;
  return p;
}

struct GridCases {
  std::vector<std::vector<Case>> classes = std::vector<std::vector<Case>>(3);
  int skipped_sinusoids = 0;
};

GridCases cases_of(const Problem& pb, const ToleranceSettings& s) {
  GridCases g;
  const double T = pb.scenario.tf, dt = pb.scenario.dt;
  for (int x = -1; x <= 1; ++x)
    for (int y = -1; y <= 1; ++y)
      for (int z = -1; z <= 1; ++z) {
        if (!x && !y && !z) continue;
        Case c;
        c.shape.kind = DisturbanceKind::constant;
        c.shape.vector = Vec3d(x, y, z).normalized();
        c.tf = T;
        char buf[64];
        std::snprintf(buf, sizeof buf, "constant along (%d, %d, %d)/|.|", x, y, z);
        c.name = buf;
        g.classes[0].push_back(c);
      }
  for (int i = 0; i < s.random_runs; ++i) {
    Case c;
    c.shape.kind = DisturbanceKind::random;
    c.shape.seed = s.seed + static_cast<std::uint64_t>(i);
    c.tf = T;
    c.name = "random, seed " + std::to_string(c.shape.seed);
    g.classes[1].push_back(c);
  }
  for (double f : s.frequencies)
    for (int a = 0; a < 3; ++a) {
      if (!(f < 0.5 / dt)) {  // at or above Nyquist the samples sin(2πf kΔt) alias (5 Hz at Δt = 0.1: all 0)
        ++g.skipped_sinusoids;
        continue;
      }
      Case c;
      c.shape.kind = DisturbanceKind::sinusoidal;
      c.shape.vector = Vec3d::Unit(a);
      c.shape.omega = 2 * M_PI * f;
      c.tf = tolerance_case_horizon(T, dt, s.enter_by, f);
      char buf[80];
      std::snprintf(buf, sizeof buf, "sinusoidal %g Hz about body axis %d", f, a + 1);
      c.name = buf;
      g.classes[2].push_back(c);
    }
  return g;
}

/// One (Δt, T) made ready: its cases, initial conditions and the undisturbed check; its
/// bisections (one per case) run as tasks of exec::map_tasks.
struct GridPlan {
  Problem pb;
  ToleranceGrid out;
  std::vector<Problem> ics;
  GridCases g;
  double t_enter = 0;
  std::vector<std::pair<int, std::size_t>> jobs;  // (class, case) per bisection
  std::vector<BisectionResult> res;
};

GridPlan plan_grid(const Problem& pb, const ToleranceSettings& s, const NeighbourhoodN& n) {
  GridPlan plan;
  plan.pb = pb;
  ToleranceGrid& out = plan.out;
  out.grid = pb.grid();
  out.bound = tolerance_bound(pb.discrete.kl, pb.scenario.dt, pb.discrete.p, s.s_max, s.psi_max);
  out.readings = tolerance_readings(pb, s.s_max, s.psi_max);
  plan.t_enter = s.enter_by * pb.scenario.tf;
  Problem clean = pb;
  clean.disturbance.torque = Disturbance{};
  plan.ics = tolerance_initial_conditions(clean, s);
  plan.g = cases_of(clean, s);
  // the steady-state prediction over the constant class's directions
  out.steady_state_torque = HUGE_VAL;
  for (const Case& c : plan.g.classes[0]) {
    const double t = steady_state_torque(pb, s.s_max, s.psi_max, c.shape.vector);
    if (t < out.steady_state_torque) out.steady_state_torque = t, out.steady_state_worst = c.name;
  }
  {
    RolloutWorkspace<double> ws;
    out.undisturbed_enters = true;
    for (const Problem& p : plan.ics) out.undisturbed_enters = out.undisturbed_enters && enters(p, n, plan.t_enter, ws);
  }
  for (int k = 0; k < 3; ++k)
    for (std::size_t c = 0; c < plan.g.classes[k].size(); ++c) plan.jobs.push_back({k, c});
  plan.res.resize(plan.jobs.size());
  return plan;
}

/// The bisection of one case of a plan (a pure function of the plan and the case).
BisectionResult bisect_case(const GridPlan& plan, std::size_t job, const ToleranceSettings& s, const NeighbourhoodN& n) {
  const Case& c = plan.g.classes[plan.jobs[job].first][plan.jobs[job].second];
  RolloutWorkspace<double> ws;
  auto pass = [&](double delta) {
    throw_if_interrupted("the tolerance measurement");
    for (const Problem& p : plan.ics)
      if (!enters(with_torque(p, c.shape, delta, c.tf), n, plan.t_enter, ws)) return false;
    return true;
  };
  return bisect_tolerance(pass, std::max(plan.out.bound.bound_torque, 1e-6), s.iterations, s.scan);
}

/// Every bisection of every plan whose undisturbed loop enters N, as one map over the
/// executor (collective under MPI): results in plan order on every process.
void run_plans(std::vector<GridPlan>& plans, const ToleranceSettings& s, const NeighbourhoodN& n,
               exec::Executor& executor) {
  std::vector<std::pair<std::size_t, std::size_t>> tasks;  // (plan, job)
  for (std::size_t p = 0; p < plans.size(); ++p)
    if (plans[p].out.undisturbed_enters)
      for (std::size_t j = 0; j < plans[p].jobs.size(); ++j) tasks.push_back({p, j});
  const exec::TaskResults tr = exec::map_tasks(executor, tasks.size(), [&](std::uint64_t i) {
    const BisectionResult b = bisect_case(plans[tasks[i].first], tasks[i].second, s, n);
    exec::Record rec;
    rec.figures = {b.value, b.monotone ? 1.0 : 0.0, b.unbounded ? 1.0 : 0.0};
    return rec;
  });
  exec::raise_if_failed(tr.exec, "the tolerance measurement");
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    const std::vector<double>& f = tr.records[i].figures;
    BisectionResult& b = plans[tasks[i].first].res[tasks[i].second];
    b.value = f[0];
    b.monotone = f[1] != 0;
    b.unbounded = f[2] != 0;
  }
}

ToleranceGrid finish_grid(const GridPlan& plan) {
  ToleranceGrid out = plan.out;
  const char* names[] = {"constant", "random", "sinusoidal"};
  out.ratio = HUGE_VAL;
  for (int k = 0; k < 3; ++k) {
    ToleranceClass tc;
    tc.name = names[k];
    tc.cases = static_cast<int>(plan.g.classes[k].size());
    if (k == 2) tc.skipped = plan.g.skipped_sinusoids;
    if (!out.undisturbed_enters) {
      tc.worst = "the undisturbed closed loop does not enter N around I from every initial condition";
    } else if (tc.cases > 0) {
      tc.empirical_torque = HUGE_VAL;
      for (size_t i = 0; i < plan.jobs.size(); ++i) {
        if (plan.jobs[i].first != k) continue;
        const BisectionResult& r = plan.res[i];
        tc.non_monotone += !r.monotone;
        tc.unbounded += r.unbounded;
        if (r.value < tc.empirical_torque) tc.empirical_torque = r.value, tc.worst = plan.g.classes[k][plan.jobs[i].second].name;
      }
    }
    if (tc.cases > 0) out.ratio = std::min(out.ratio, tc.empirical_torque / out.bound.bound_torque);
    out.classes.push_back(tc);
  }
  if (!std::isfinite(out.ratio)) out.ratio = 0;
  out.holds = out.ratio >= 1;
  return out;
}

ToleranceResult result_from(const ToleranceGrid& g, const Problem& pb, const ToleranceSettings& s,
                            const NeighbourhoodN& n) {
  ToleranceResult r;
  r.bound = g.bound;
  r.neighbourhood = check_neighbourhood(pb.discrete.K, s.s_max);
  r.N = n;
  r.undisturbed_enters = g.undisturbed_enters;
  r.classes = g.classes;
  return r;
}

}  // namespace

bool enters_neighbourhood(const Problem& pb, const NeighbourhoodN& n, double enter_by) {
  RolloutWorkspace<double> ws;
  return enters(pb, n, enter_by * pb.scenario.tf, ws);
}

ToleranceResult measure_tolerance(const Problem& pb, const ToleranceSettings& s) {
  exec::ThreadExecutor ex(std::max(1, s.threads));
  return measure_tolerance(pb, s, ex);
}

ToleranceResult measure_tolerance(const Problem& pb, const ToleranceSettings& s, exec::Executor& executor) {
  tolerance_bound(pb.discrete.kl, pb.scenario.dt, pb.discrete.p, s.s_max, s.psi_max);  // validates the arguments
  NeighbourhoodN n = neighbourhood_of_identity(pb.discrete.K, s.s_max, s.psi_max);
  n.strict_S = s.strict_S;
  std::vector<GridPlan> plans;
  plans.push_back(plan_grid(pb, s, n));
  run_plans(plans, s, n, executor);
  const ToleranceGrid g = finish_grid(plans[0]);
  ToleranceResult r = result_from(g, pb, s, n);
  r.per_dt.push_back(g);
  return r;
}

ToleranceResult measure_tolerance_study(const Problem& pb, const ToleranceSettings& s) {
  exec::ThreadExecutor ex(std::max(1, s.threads));
  return measure_tolerance_study(pb, s, ex);
}

ToleranceResult measure_tolerance_study(const Problem& pb, const ToleranceSettings& s, exec::Executor& executor) {
  tolerance_bound(pb.discrete.kl, pb.scenario.dt, pb.discrete.p, s.s_max, s.psi_max);
  NeighbourhoodN n = neighbourhood_of_identity(pb.discrete.K, s.s_max, s.psi_max);
  n.strict_S = s.strict_S;
  std::vector<GridPlan> plans;
  for (const TimeGrid& t : pb.scenario.study) plans.push_back(plan_grid(pb.on_grid(t), s, n));
  std::size_t own = plans.size();
  for (std::size_t i = 0; i < plans.size() && own == plans.size(); ++i)
    if (plans[i].out.grid.dt == pb.scenario.dt && plans[i].out.grid.tf == pb.scenario.tf) own = i;
  const bool own_in_study = own < plans.size();
  if (!own_in_study) plans.push_back(plan_grid(pb, s, n));  // measured, not listed in per_dt
  run_plans(plans, s, n, executor);
  std::vector<ToleranceGrid> grids;
  for (const GridPlan& p : plans) grids.push_back(finish_grid(p));
  ToleranceResult r = result_from(grids[own], pb, s, n);
  if (!own_in_study) grids.pop_back();
  r.per_dt = grids;
  return r;
}

}  // namespace ftstune
