#include "verify/analysis.hpp"

#include <cmath>
#include <cstdio>

namespace ftstune {

DecreaseRate decrease_rate(const std::vector<double>& V) {
  DecreaseRate r;
  double vmax = 0;
  for (double v : V) vmax = std::max(vmax, std::fabs(v));
  const double floor = 1e6 * kEps * vmax;  // V above rounding
  std::vector<double> x, y;
  for (size_t k = 0; k + 1 < V.size(); ++k) {
    const double dV = V[k + 1] - V[k];
    if (V[k] > floor && dV < 0 && -dV > 1e3 * kEps * V[k]) {
      x.push_back(std::log(V[k]));
      y.push_back(std::log(-dV));
    }
  }
  if (x.size() < 3) return r;
  double mx = 0, my = 0;
  for (size_t i = 0; i < x.size(); ++i) mx += x[i], my += y[i];
  mx /= x.size();
  my /= y.size();
  double sxx = 0, sxy = 0;
  for (size_t i = 0; i < x.size(); ++i) sxx += (x[i] - mx) * (x[i] - mx), sxy += (x[i] - mx) * (y[i] - my);
  if (!(sxx > 0)) return r;
  r.alpha = sxy / sxx;
  r.gamma_min = HUGE_VAL;
  for (size_t i = 0; i < x.size(); ++i) r.gamma_min = std::min(r.gamma_min, std::exp(y[i] - r.alpha * x[i]));
  r.steps_used = static_cast<long>(x.size());
  r.available = true;
  return r;
}

namespace {
ComponentAnalysis component(const std::string& name, const std::vector<double>& V) {
  ComponentAnalysis c;
  c.name = name;
  c.inc = increments_of(V);
  c.rate = decrease_rate(V);
  for (size_t k = 0; k + 1 < V.size(); ++k) {
    const double dV = V[k + 1] - V[k];
    const double scale = std::max(std::fabs(V[k]), std::fabs(V[k + 1]));
    if (significant_increment(V[k], V[k + 1]) && scale > 0)
      c.worst_relative = std::max(c.worst_relative, dV / std::max(std::fabs(V[k]), 1e-300));
  }
  return c;
}
}  // namespace

TrajectoryDifference compare_trajectories(const RolloutWorkspace<double>& a, long rows_a,
                                          const RolloutWorkspace<double>& b, long rows_b) {
  TrajectoryDifference d;
  d.rows = std::min(rows_a, rows_b);
  for (long k = 0; k < d.rows; ++k) {
    d.position = std::max(d.position, (a.rows[k].b - b.rows[k].b).norm());
    d.attitude = std::max(d.attitude, so3_log(a.rows[k].R.transpose() * b.rows[k].R).norm());
    d.angular_velocity = std::max(d.angular_velocity, (a.rows[k].Omega - b.rows[k].Omega).norm());
  }
  return d;
}

RunVerification analyze_run(const Problem& pb, Scheme scheme, const std::string& plant, const RolloutResult& res,
                            const RolloutWorkspace<double>& ws, double tol_position, double tol_attitude) {
  RunVerification v;
  v.scheme = scheme;
  v.plant = plant;
  v.coupling = pb.options.coupling;
  v.dt = pb.scenario.dt;
  v.tf = pb.scenario.tf;
  v.result = res;
  const long n = res.rows;
  std::vector<double> V(n), Vp(n), Vl(n), Va(n), Vpsi(n), Vm(n), Vo(n);
  for (long k = 0; k < n; ++k) {
    const auto& r = ws.rows[k];
    V[k] = r.V(), Vp[k] = r.V_pos, Vl[k] = r.V_l, Va[k] = r.V_att(), Vpsi[k] = r.V_psi, Vm[k] = r.V_morse;
    Vo[k] = (scheme == Scheme::discrete ? r.V_l : r.V_ct) + r.V_att();
  }
  v.components = {component("V", V),          component("V_pos", Vp),    component("V_l", Vl),
                  component("V_att", Va),      component("V_psi", Vpsi),  component("V_morse", Vm),
                  component(scheme == Scheme::discrete ? "V_own (V_l + V_att)" : "V_own (V_ct + V_att)", Vo)};
  ConvergenceAnalysis& c = v.convergence;
  if (n > 0) {
    c.final_position_error = (ws.rows[n - 1].b - ws.rows[n - 1].bd).norm();
    c.final_attitude_error = ws.rows[n - 1].att_err;
    const long kp = position_settled_from(ws, n, tol_position);
    const long ka = settled_from(n, [&](long k) { return ws.rows[k].att_err < tol_attitude; });
    if (kp >= 0) c.settle_step_position = kp;
    if (ka >= 0) c.settle_step_attitude = ka;
    const long tail = std::max<long>(1, n / 10);
    auto err = [&](long k) { return (ws.rows[k].b - ws.rows[k].bd).norm() + ws.rows[k].att_err; };
    const double e0 = err(n - 1 - std::min(tail, n - 1)), e1 = err(n - 1);
    c.tail_decay = e0 > 0 ? e1 / e0 : 0.0;
    c.stalled = res.ok() &&
                (c.final_position_error >= tol_position || c.final_attitude_error >= tol_attitude) && c.tail_decay > 0.5;
  }
  char buf[256];
  const IncrementStats& t = v.components[0].inc;
  if (!res.ok()) {
    std::snprintf(buf, sizeof buf, "%s at step %ld (%s)", to_string(res.status), res.step, res.status.message().c_str());
  } else if (t.significant == 0) {
    std::snprintf(buf, sizeof buf, "decrease held to rounding (%ld positive increments, none above %g eps |V|)",
                  t.positive, kRoundingFactor);
  } else {
    const double Vk = ws.rows[t.argmax_step].V();
    std::snprintf(buf, sizeof buf, "violated at step %ld by dV = %.3e, relative size r = %.2e (%ld significant increments)",
                  t.argmax_step, t.dV_max, Vk > 0 ? t.dV_max / Vk : 0.0, t.significant);
  }
  v.verdict = buf;
  return v;
}

}  // namespace ftstune
