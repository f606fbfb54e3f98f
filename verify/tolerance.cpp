#include "verify/tolerance.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "src/interrupt.hpp"
#include "src/rollout.hpp"
#include "src/thread_pool.hpp"

namespace ftstune {

ToleranceBound tolerance_bound(double kl, double dt, double p, double s_max, double psi_max) {
  if (!(psi_max > 0 && psi_max < 1)) throw std::invalid_argument("psi_max must satisfy 0 < psi_max < 1 (eq 81)");
  if (!(s_max > 0 && std::isfinite(s_max))) throw std::invalid_argument("s_max must be finite and > 0 (eq 81)");
  if (!(kl > 0 && dt > 0 && p > 1 && p < 2)) throw std::invalid_argument("kl, dt must be > 0 and 1 < p < 2");
  ToleranceBound b;
  b.bound_impulse = kl * dt * (std::pow(psi_max, 2 / p) + std::pow(s_max, 2 / p)) / psi_max;  // (82)
  b.bound_torque = b.bound_impulse / dt;
  return b;
}

NeighbourhoodCheck check_neighbourhood(const Vec3d& K, double s_max, int directions) {
  NeighbourhoodCheck c;
  c.directions = directions;
  const double golden = M_PI * (3 - std::sqrt(5.0));
  for (int i = 0; i < directions; ++i) {
    const double z = 1 - 2 * (i + 0.5) / directions, r = std::sqrt(1 - z * z);
    const Vec3d n(r * std::cos(golden * i), r * std::sin(golden * i), z);
    bool exited = false, in_S = true;
    for (double th = 1e-3; th <= M_PI; th += 1e-3) {
      const Mat3d Q = so3_exp(Vec3d(th * n));
      const double sk = s_K(Q, K).norm();
      if (sk > s_max) {
        exited = true;
        break;
      }
      for (int a = 0; a < 3 && in_S; ++a) {
        if (Q(a, a) < 0) in_S = false;
        for (int b = a + 1; b < 3; ++b)
          if (Q(a, b) * Q(b, a) > 0) in_S = false;
      }
    }
    c.exits_before_pi += exited;
    c.stay_in_S += in_S;
  }
  return c;
}

bool enters_neighbourhood(const Problem& pb, double s_max, double psi_max, double enter_by) {
  RolloutWorkspace<double> ws;
  ws.prepare(pb);
  const RolloutResult res = rollout(pb, Scheme::discrete, ws);
  if (!res.ok()) return false;
  const long N = ws.steps;
  for (long k = static_cast<long>(std::ceil(enter_by * N)); k <= N; ++k) {
    const auto& r = ws.rows[k];
    const Mat3d Q = r.Rd.transpose() * r.R;
    if (s_K(Q, pb.discrete.K).norm() > s_max || r.psi.norm() > psi_max) return false;
  }
  return true;
}

namespace {
struct Case {
  std::string name;
  Disturbance shape;  // with unit magnitude; scaled by δ
};

Problem with_torque(const Problem& pb, const Disturbance& unit, double delta) {
  Problem p = pb;
  Disturbance d = unit;
  if (d.kind == DisturbanceKind::random) d.bound = delta;
  else d.vector = unit.vector * delta;
  p.disturbance.torque = d;
  return p;
}

/// The largest δ that passes, by bracketing then bisection.
double bisect(const Problem& pb, const Case& c, double start, const ToleranceSettings& s) {
  auto pass = [&](double delta) {
    throw_if_interrupted("the tolerance measurement");
    return enters_neighbourhood(with_torque(pb, c.shape, delta), s.s_max, s.psi_max, s.enter_by);
  };
  double lo = 0, hi = start;
  int expand = 0;
  while (pass(hi) && expand < 12) lo = hi, hi *= 4, ++expand;
  if (expand == 12) return hi;  // no failure found up to here
  for (int i = 0; i < s.iterations; ++i) {
    const double mid = 0.5 * (lo + hi);
    (pass(mid) ? lo : hi) = mid;
  }
  return lo;
}
}  // namespace

ToleranceResult measure_tolerance(const Problem& pb, const ToleranceSettings& s) {
  ToleranceResult r;
  r.bound = tolerance_bound(pb.discrete.kl, pb.scenario.dt, pb.discrete.p, s.s_max, s.psi_max);
  r.neighbourhood = check_neighbourhood(pb.discrete.K, s.s_max);
  Problem clean = pb;
  clean.disturbance.torque = Disturbance{};
  r.undisturbed_enters = enters_neighbourhood(clean, s.s_max, s.psi_max, s.enter_by);
  std::vector<std::vector<Case>> classes(3);
  for (int x = -1; x <= 1; ++x)
    for (int y = -1; y <= 1; ++y)
      for (int z = -1; z <= 1; ++z) {
        if (!x && !y && !z) continue;
        Case c;
        c.shape.kind = DisturbanceKind::constant;
        c.shape.vector = Vec3d(x, y, z).normalized();
        char buf[64];
        std::snprintf(buf, sizeof buf, "constant along (%d, %d, %d)/|.|", x, y, z);
        c.name = buf;
        classes[0].push_back(c);
      }
  for (int i = 0; i < s.random_runs; ++i) {
    Case c;
    c.shape.kind = DisturbanceKind::random;
    c.shape.seed = s.seed + static_cast<std::uint64_t>(i);
    c.name = "random, seed " + std::to_string(c.shape.seed);
    classes[1].push_back(c);
  }
  for (double f : s.frequencies)
    for (int a = 0; a < 3; ++a) {
      Case c;
      c.shape.kind = DisturbanceKind::sinusoidal;
      c.shape.vector = Vec3d::Unit(a);
      c.shape.omega = 2 * M_PI * f;
      char buf[64];
      std::snprintf(buf, sizeof buf, "sinusoidal %g Hz about body axis %d", f, a + 1);
      c.name = buf;
      classes[2].push_back(c);
    }
  const char* names[] = {"constant", "random", "sinusoidal"};
  ThreadPool pool(s.threads);
  for (int k = 0; k < 3; ++k) {
    ToleranceClass tc;
    tc.name = names[k];
    tc.cases = static_cast<int>(classes[k].size());
    if (!r.undisturbed_enters) {
      tc.worst = "the undisturbed closed loop does not enter N";
      r.classes.push_back(tc);
      continue;
    }
    std::vector<double> tol(classes[k].size());
    pool.parallel_for(static_cast<int>(tol.size()),
                      [&](int i) { tol[i] = bisect(pb, classes[k][i], std::max(r.bound.bound_torque, 1e-6), s); });
    size_t worst = 0;
    for (size_t i = 1; i < tol.size(); ++i)
      if (tol[i] < tol[worst]) worst = i;
    tc.empirical_torque = tol[worst];
    tc.worst = classes[k][worst].name;
    r.classes.push_back(tc);
  }
  return r;
}

}  // namespace ftstune
