#include "verify/analysis.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace ftstune {

LemmaCheck lemma_3_1(const std::vector<double>& V, const std::vector<double>& floor, double alpha,
                     std::string alpha_source) {
  LemmaCheck c;
  c.alpha = alpha;
  c.alpha_source = std::move(alpha_source);
  c.gamma_min = HUGE_VAL;
  for (size_t k = 0; k + 1 < V.size(); ++k) {
    const double dV = V[k + 1] - V[k];
    const double threshold = floor[k] + floor[k + 1];
    if (!(std::fabs(dV) > threshold)) continue;  // the increment's sign is not determined
    // V_k^α with V_k raised to its own floor when below it (a V_k at rounding level has no
    // determined power; the floor keeps γ_k finite and of the right sign)
    const double base = std::max({V[k], floor[k], 1e-300});
    const double gamma = -dV / std::pow(base, alpha);
    ++c.steps_used;
    if (gamma < c.gamma_min) {
      c.gamma_min = gamma;
      c.gamma_min_step = static_cast<long>(k);
    }
    if (dV > 0) {
      ++c.violations;
      if (c.violation_steps.size() < kListedSteps) c.violation_steps.push_back(static_cast<long>(k));
    }
  }
  c.available = c.steps_used > 0;
  if (!c.available) c.gamma_min = 0;
  c.holds = c.available && c.violations == 0 && c.gamma_min > 0;
  return c;
}

DecreaseRate decrease_rate(const std::vector<double>& V, const std::vector<double>& floor) {
  DecreaseRate r;
  std::vector<double> x, y;
  for (size_t k = 0; k + 1 < V.size(); ++k) {
    const double dV = V[k + 1] - V[k];
    if (V[k] > floor[k] && dV < 0 && -dV > floor[k] + floor[k + 1]) {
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

const ComponentAnalysis& RunVerification::component(const std::string& name) const {
  for (const auto& c : components)
    if (c.name == name) return c;
  throw std::out_of_range("no component " + name);
}

namespace {

ComponentAnalysis component(const std::string& name, const std::vector<double>& V, const std::vector<double>& floor,
                            double alpha, const std::string& alpha_source) {
  ComponentAnalysis c;
  c.name = name;
  c.inc = increments_of(V, floor);
  c.lemma = lemma_3_1(V, floor, alpha, alpha_source);
  c.fitted = decrease_rate(V, floor);
  for (size_t k = 0; k + 1 < V.size(); ++k) {
    const double dV = V[k + 1] - V[k];
    if (significant_increment(V[k], V[k + 1], floor[k], floor[k + 1]))
      c.worst_relative = std::max(c.worst_relative, dV / std::max(std::fabs(V[k]), 1e-300));
  }
  return c;
}

std::string fmt(const char* f, double x) {
  char b[64];
  std::snprintf(b, sizeof b, f, x);
  return b;
}

std::string steps_text(const LemmaCheck& l) {
  std::string s;
  for (size_t i = 0; i < l.violation_steps.size(); ++i) s += (i ? ", " : "") + std::to_string(l.violation_steps[i]);
  if (l.violations > static_cast<long>(l.violation_steps.size())) s += ", ...";
  return s;
}

/// "name: n of m positive increments above the floor (largest ΔV ... at k, threshold ...); Lemma 3.1 ..."
std::string increment_evidence(const std::string& label, const ComponentAnalysis& c) {
  std::string e = label + ": " + std::to_string(c.inc.significant) + " of " + std::to_string(c.inc.positive) +
                  " positive increments above the noise floor";
  if (c.inc.significant > 0)
    e += " (largest " + fmt("%.3e", c.inc.dV_max_significant) + " at k = " +
         std::to_string(c.inc.argmax_significant_step) + ")";
  else if (c.inc.positive > 0)
    e += " (largest " + fmt("%.2e", c.inc.dV_max) + ", threshold there " + fmt("%.2e", c.inc.floor_at_argmax) + ")";
  const LemmaCheck& l = c.lemma;
  if (l.available) {
    e += "; Lemma 3.1 with alpha = " + fmt("%.4g", l.alpha) + ": gamma_min = " + fmt("%.3e", l.gamma_min) +
         " over " + std::to_string(l.steps_used) + " steps";
    if (l.violations > 0) e += ", violated at k = " + steps_text(l);
  } else {
    e += "; no increment above the noise floor (Lemma 3.1 not testable)";
  }
  return e;
}

std::string setting_text(const Problem& pb, Scheme scheme, const std::string& plant) {
  char b[200];
  std::snprintf(b, sizeof b, "%s scheme, %s plant, %s, dt = %g, T = %g", to_string(scheme), plant.c_str(),
                to_string(pb.options.coupling), pb.scenario.dt, pb.scenario.tf);
  return b;
}

std::vector<Claim> claims_of(const Problem& pb, Scheme scheme, const std::string& plant, const RolloutResult& res,
                             const RunVerification& v) {
  std::vector<Claim> out;
  const std::string setting = setting_text(pb, scheme, plant);
  std::string failed;
  if (!res.ok())
    failed = "; the run stopped: " + std::string(to_string(res.status)) + " at step " + std::to_string(res.step) +
             " (" + res.status.message() + ")";
  std::string caveat;
  if (plant != "lgvi") caveat += "; the theorem assumes the LGVI model (15), this plant integrates (10)-(13)";
  const auto theorem = [&](const char* name, const char* function, const char* statement, const char* label,
                           const std::string& hypothesis) {
    Claim c;
    c.claim = name;
    c.function = function;
    c.statement = statement;
    const ComponentAnalysis& comp = v.component(function);
    if (scheme != Scheme::discrete) {
      c.evidence = "not this run's law: the theorem concerns the discrete law; " + setting + "; measured " +
                   increment_evidence(label, comp);
    } else if (!comp.inc.determined()) {  // a non-finite V or floor: neither holds nor fails
      c.undetermined = true;
      c.evidence = setting + ": UNDETERMINED: " + label + " or its noise floor is not finite at " +
                   std::to_string(comp.inc.undetermined) + " steps (first: k = " +
                   std::to_string(comp.inc.first_undetermined_step) + ")" + failed;
    } else {
      c.holds = res.ok() && comp.inc.significant == 0 && comp.lemma.holds;
      c.evidence = setting + ": " + increment_evidence(label, comp) + hypothesis + caveat + failed;
    }
    out.push_back(c);
  };
  theorem("Theorem 4.2", "V_l", "the force law (47) makes V_l (46) decrease to 0 in finite time", "V_l (46)",
          pb.options.coupling == Coupling::underactuated
              ? "; the theorem assumes phi_k is applied, this plant applies f_k R_k e3"
              : "");
  theorem("Theorem 5.3", "V_att", "the torque law (80) makes V_att (66) decrease to 0 in finite time", "V_att (66)", "");
  Claim t;
  t.claim = "Table 1";
  t.function = "V";
  const ComponentAnalysis& V = v.components[0];
  const std::string inc = increment_evidence("V = V_pos + V_att (97)", V) + "; dV_max = " + fmt("%.4e", V.inc.dV_max);
  if (scheme == Scheme::discrete) {
    t.statement = "dV_max (97) of the discrete scheme is negligible (to machine precision)";
    t.holds = res.ok() && V.inc.significant == 0;
  } else {
    t.statement = "dV_max (97) of the sampled continuous scheme is significant";
    t.holds = V.inc.significant > 0;
  }
  t.evidence = setting + ": " + inc + failed;
  if (!V.inc.determined()) {
    t.holds.reset();
    t.undetermined = true;
    t.evidence = setting + ": UNDETERMINED: V or its noise floor is not finite at " + std::to_string(V.inc.undetermined) +
                 " steps (first: k = " + std::to_string(V.inc.first_undetermined_step) + ")" + failed;
  }
  out.push_back(t);
  return out;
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
  std::vector<double> fV(n), fp(n), fl(n), fa(n), fpsi(n), fm(n), fo(n);
  const std::vector<LyapunovFloor> floors = noise_floors(closed_loop_model(pb, scheme), ws, n,
                                                         plant == "lgvi" ? StateSource::lgvi : StateSource::integrated);
  for (long k = 0; k < n; ++k) {
    const auto& r = ws.rows[k];
    const LyapunovFloor& f = floors[k];
    V[k] = r.V(), Vp[k] = r.V_pos, Vl[k] = r.V_l, Va[k] = r.V_att(), Vpsi[k] = r.V_psi, Vm[k] = r.V_morse;
    Vo[k] = r.V_own(scheme);
    fV[k] = floor_V(r, f), fp[k] = f.pos, fl[k] = f.l, fa[k] = floor_V_att(r, f), fpsi[k] = f.psi, fm[k] = f.morse;
    fo[k] = floor_V_own(r, f, scheme);
  }
  // α of Lemma 3.1 for each function, from the paper's own decrease relations (each has the
  // exponent 1/p of its scheme; docs/verification.md): the position part (35) on l = 0,
  // (43)-(44); 𝒱_l, the exact (52)-(53); ψ, (68) with (72)-(73); the Morse part, (65); V_att,
  // (74); the sum, the smaller exponent of its parts (both 1/p).
  const bool d = scheme == Scheme::discrete;
  const double a_d = 1 / pb.discrete.p, a_s = 1 / (d ? pb.discrete.p : pb.continuous.p);
  const std::string own_p = d ? "1/p" : "1/p (continuous.p)";
  v.components = {
      component("V", V, fV, a_s, own_p + ": (43)-(44) for (35) and (74) for (66), both parts at rate V^(1/p)"),
      component("V_pos", Vp, fp, a_d, "1/p: (43)-(44), Lemma 4.1 on l = 0"),
      component("V_l", Vl, fl, a_d, "1/p: the exact identity (52)-(53), V_l,k+1 - V_l,k = -lambda_k V_l,k^(1/p)"),
      component("V_att", Va, fa, a_s,
                own_p + (d ? ": (74), Theorem 5.3" : ": (90)-(92), dV/dt = -(Psi^T L Psi)^(1/p) - kp kr |s_K|^(2/p)")),
      component("V_psi", Vpsi, fpsi, a_s,
                own_p + (d ? ": psi_k+1 = Phi_k psi_k (68), (72)-(73) with (psi^T J psi / 2)^(1/p)"
                           : ": (90), dV/dt = -(Psi^T L Psi)^(1/p)")),
      component("V_morse", Vm, fm, a_s, own_p + (d ? ": (65) on psi = 0" : ": (92), -kp kr |s_K|^(2/p)")),
      component(d ? "V_own (V_l + V_att)" : "V_own (V_ct + V_att)", Vo, fo, a_s,
                own_p + (d ? ": (52)-(53) and (74)" : ": (91) and (90), the continuous scheme's own V"))};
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
  v.claims = claims_of(pb, scheme, plant, res, v);
  char buf[320];
  const IncrementStats& t = v.components[0].inc;
  if (!res.ok()) {
    std::snprintf(buf, sizeof buf, "%s at step %ld (%s)", to_string(res.status), res.step, res.status.message().c_str());
  } else if (t.significant == 0) {
    std::snprintf(buf, sizeof buf,
                  "decrease held to rounding (%ld positive increments, none above the noise floor; largest %.2e, "
                  "threshold %.2e)",
                  t.positive, t.dV_max, t.floor_at_argmax);
  } else {
    const long k = t.argmax_significant_step;
    const double Vk = ws.rows[k].V();
    std::snprintf(buf, sizeof buf,
                  "violated at step %ld by dV = %.3e, relative size r = %.2e (%ld significant increments, the "
                  "largest threshold %.2e)",
                  k, t.dV_max_significant, Vk > 0 ? t.dV_max_significant / Vk : 0.0, t.significant, t.noise_floor_max);
  }
  v.verdict = buf;
  return v;
}

}  // namespace ftstune
