#include "cli/report.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "cli/command.hpp"
#include "cli/figures.hpp"
#include "cli/output.hpp"
#include "cli/paper_table.hpp"
#include "cli/results.hpp"
#include "cli/format.hpp"
#include "cli/table.hpp"
#include "ftstune_version.hpp"
#include "src/problem_io.hpp"
#include "src/interrupt.hpp"
#include "tuning/params.hpp"
#include "verify/analysis.hpp"

namespace ftstune {
namespace fs = std::filesystem;

// ---- computing ----------------------------------------------------------------------------

ReportData compute_report(const ProblemFile& pf, const std::vector<StudyRollout>& study,
                          const std::function<void(const std::string&)>& progress) {
  const Problem& base = pf.problem;
  const ReportSettings settings = pf.report.value_or(ReportSettings{});
  ReportData d;
  d.tune = pf.tune ? *pf.tune : default_discrete_tuning(base);
  TuneSettings ts;
  // with [[tune.requirement]]s and the default optimizer, the constrained one `tune` uses
  TuneRequest req;
  req.optimizer = !d.tune.requirements.empty() && settings.tune_optimizer == ReportSettings{}.tune_optimizer
                      ? std::string()
                      : settings.tune_optimizer;
  req = resolved(req, pf, false);
  ts.optimizer = req.optimizer;
  d.optimizer = optimizer_text(req);
  ts.opt.local = req.local;
  ts.population = pf.campaign;
  ts.opt.max_evals = settings.tune_max_evals;
  ts.opt.time_limit = settings.tune_time_limit;
  d.tuned = run_tune(base, d.tune, ts);
  d.tuned_problem = d.tuned.tuned;
  if (progress) progress("tuning done (" + std::to_string(d.tuned.opt.evaluations) + " evaluations)");
  d.tuned_ws.prepare(d.tuned_problem);
  d.tuned_res = rollout(d.tuned_problem, Scheme::discrete, d.tuned_ws);
  d.tuned_summary = summarize(d.tuned_problem, Scheme::discrete, d.tuned_res, d.tuned_ws);
  d.verified = verify_study(study, true, true);
  if (progress) progress("verify done");
  d.tolerance_settings.s_max = settings.s_max;
  d.tolerance_settings.psi_max = settings.psi_max;
  d.tolerance_settings.random_runs = static_cast<int>(settings.tolerance_random_runs);
  d.tolerance_settings.threads = 2;
  d.tolerance = measure_tolerance_study(d.tuned_problem, d.tolerance_settings);
  if (progress) progress("tolerance done");
  return d;
}

// ---- writing ------------------------------------------------------------------------------

namespace {

std::string run_name(Scheme s, double dt) { return std::string(to_string(s)) + "_dt" + gen(dt); }

/// The study's figures and data (the problem's own coupling: the paper's vehicle), the tuned
/// run's, the 3-D trajectory and the CVODE gap; returns them in report order.
struct FigureWriter {
  fs::path figs, data;
  Outputs& outputs;
  std::vector<Figure> figures;
  bool paper = false;  // the paper's study: captions cite its figures and Table 1

  void put(const fs::path& path, const std::string& text) { outputs.put(path.string(), text); }
  void errors_and_lyapunov(const std::string& name, const std::string& title) {
    put(figs / ("errors_" + name + ".gp"), gnuplot_script("errors_" + name, errors_body(name + ".csv", title)));
    figures.push_back({"errors_" + name, std::string("Tracking errors and inputs") +
                                             (paper ? " (the six panels of the paper's Fig 4)" : "") + ": " + title});
    put(figs / ("lyapunov_" + name + ".gp"),
        gnuplot_script("lyapunov_" + name, lyapunov_body(name + ".csv", title), 1200, 800));
    figures.push_back({"lyapunov_" + name, std::string("Lyapunov function and its increments") +
                                               (paper ? " (what Table 1 summarises)" : "") + ": " + title});
  }
};

struct StudyPicks {
  const StudyRollout* discrete = nullptr;    // the first discrete run of the problem's coupling
  const StudyRollout* continuous = nullptr;  // likewise, continuous
};

StudyPicks write_study_figures(const Problem& base, const std::vector<StudyRollout>& study, FigureWriter& w) {
  StudyPicks picks;
  const Coupling coupling = base.options.coupling;
  for (const StudyRollout& r : study) {
    if (r.pb.options.coupling != coupling) continue;
    if (r.scheme == Scheme::discrete && !picks.discrete) picks.discrete = &r;
    if (r.scheme == Scheme::continuous && !picks.continuous) picks.continuous = &r;
    const std::string name = run_name(r.scheme, r.pb.scenario.dt);
    w.put(w.data / (name + ".csv"), figure_csv(r.ws, r.res.rows));
    char title[200];
    std::snprintf(title, sizeof title, "%s FTS scheme, %s, dt = %g s, T = %g s (%s)",
                  r.scheme == Scheme::discrete ? "discrete-time" : "sampled continuous", to_string(coupling),
                  r.pb.scenario.dt, r.pb.scenario.tf, to_string(r.res.status));
    w.errors_and_lyapunov(name, title);
  }
  return picks;
}

void write_tuned_figure(const ReportData& d, Coupling coupling, FigureWriter& w) {
  w.put(w.data / "tuned_discrete.csv", figure_csv(d.tuned_ws, d.tuned_res.rows));
  char title[200];
  std::snprintf(title, sizeof title, "tuned discrete-time FTS scheme, %s, dt = %g s, T = %g s", to_string(coupling),
                d.tuned_problem.scenario.dt, d.tuned_problem.scenario.tf);
  w.put(w.figs / "errors_tuned_discrete.gp",
        gnuplot_script("errors_tuned_discrete", errors_body("tuned_discrete.csv", title)));
  w.figures.push_back({"errors_tuned_discrete", std::string("Tracking errors and inputs with tuned gains: ") + title});
}

/// The 3-D trajectory, altitude −z up (e3 points down: the plot is the way the vehicle flies).
void write_trajectory_figure(const Problem& base, bool paper, const StudyPicks& picks, FigureWriter& w) {
  if (!picks.discrete || !picks.continuous) return;
  const std::string d = "'../data/" + run_name(Scheme::discrete, picks.discrete->pb.scenario.dt) + ".csv'";
  const std::string c = "'../data/" + run_name(Scheme::continuous, picks.continuous->pb.scenario.dt) + ".csv'";
  const std::string kind = to_string(base.scenario.reference.kind);
  const std::string what = "The 3-D trajectory against the desired " + kind + (paper ? " (the paper's Fig 3)" : "");
  const std::string gains = paper ? "paper gains" : "the problem''s gains";  // '' : a quote in gnuplot's '...'
  std::string title = what;
  for (size_t i = title.find('\''); i != std::string::npos; i = title.find('\'', i + 2)) title.insert(i, "'");
  const std::string body =
      "  set title '" + title + ", dt = " + gen(picks.discrete->pb.scenario.dt) + " s'\n" +
      "  set xlabel 'x (m)'\n  set ylabel 'y (m)'\n  set zlabel 'altitude -z (m)' rotate parallel offset -1,0\n"
      "  set view 60,30\n  set xyplane relative 0.05\n"
      "  set key top left opaque box\n"
      "  splot " +
      d + " every ::1 using 17:18:(-$19) with lines lw 4 lc rgb 'black' title 'desired b_d', " + d +
      " every ::1 using 14:15:(-$16) with lines lw 2 lc rgb '#1f77b4' title 'discrete FTS (" + gains + ")', " + c +
      " every ::1 using 14:15:(-$16) with lines lw 2 lc rgb '#ff7f0e' title 'sampled continuous FTS', "
      "'../data/tuned_discrete.csv' every ::1 using 14:15:(-$16) with lines lw 1 dt 2 lc rgb '#2ca02c' "
      "title 'discrete FTS (tuned gains)'\n";
  w.put(w.figs / "trajectory3d.gp", gnuplot_script("trajectory3d", body, 1000, 800));
  w.figures.insert(w.figures.begin(), {"trajectory3d", what + " (altitude -z up)"});
}

/// The CVODE gap table (the CVODE runs of the verification, reused) and its figure.
std::string write_gap(const Problem& base, const ReportData& d, const StudyPicks& picks, FigureWriter& w) {
  const Coupling coupling = base.options.coupling;
  MarkdownTable gt({"scheme", "Δt", "LGVI ΔV_max", "CVODE ΔV_max", "LGVI \\|b̃\\|_T", "CVODE \\|b̃\\|_T",
                    "max \\|Δb\\| (m)", "CVODE steps"});
  for (const StudyVerification& vr : d.verified) {
    const StudyRollout& r = *vr.run;
    if (vr.plant != "cvode" || r.pb.options.coupling != coupling) continue;
    const RunSummary sc = summarize(r.pb, r.scheme, vr.res, vr.cvode_ws, 1e-3, StateSource::integrated);
    const TrajectoryDifference diff = compare_trajectories(r.ws, r.res.rows, vr.cvode_ws, vr.res.rows);
    std::ostringstream dt;
    dt << r.pb.scenario.dt;
    gt.add({to_string(r.scheme), dt.str(), sci(r.summary.total.dV_max, 2), sci(sc.total.dV_max, 2),
            sci(r.summary.final_position_error, 2), sci(sc.final_position_error, 2), sci(diff.position, 2),
            std::to_string(vr.stats.steps)});
    if (&r == picks.discrete || &r == picks.continuous)
      w.put(w.data / ("cvode_" + run_name(r.scheme, r.pb.scenario.dt) + ".csv"), figure_csv(vr.cvode_ws, vr.res.rows));
  }
  if (picks.discrete && picks.continuous) {
    const std::string dn = run_name(Scheme::discrete, picks.discrete->pb.scenario.dt);
    const std::string cn = run_name(Scheme::continuous, picks.continuous->pb.scenario.dt);
    const std::string body =
        "  set title 'Position error on the LGVI model and on the CVODE plant (sampled-data), dt = " +
        fixed(picks.discrete->pb.scenario.dt, 3) +
        " s'\n  set logscale y\n  set format y '10^{%L}'\n  set xlabel 't (s)'\n  set ylabel '|b - b_d| (m)'\n"
        "  plot '../data/" +
        dn + ".csv' every ::1 using 1:2 with lines lw 2 title 'discrete, LGVI', '../data/cvode_" + dn +
        ".csv' every ::1 using 1:2 with lines lw 2 dt 2 title 'discrete, CVODE', '../data/" + cn +
        ".csv' every ::1 using 1:2 with lines lw 2 title 'continuous, LGVI', '../data/cvode_" + cn +
        ".csv' every ::1 using 1:2 with lines lw 2 dt 2 title 'continuous, CVODE'\n";
    w.put(w.figs / "cvode_gap.gp", gnuplot_script("cvode_gap", body, 1100, 600));
    w.figures.push_back({"cvode_gap", "The discretisation gap: the same laws on the LGVI model and on the continuous plant"});
  }
  return gt.str();
}

/// "holds", "FAILS" or "-" (the claim does not concern the run's law).
std::string claim_cell(const RunVerification& v, size_t i) {
  if (i >= v.claims.size() || !v.claims[i].holds) return "-";
  return *v.claims[i].holds ? "holds" : "FAILS";
}

/// The paper's claim about ΔV_max is "Table 1" in its study and "(97) negligible" on another problem.
std::string claim_name(const std::string& claim, bool paper) {
  return !paper && claim == "Table 1" ? "ΔV_max (97) negligible" : claim;
}

std::string verify_table(const ReportData& d, bool paper) {
  MarkdownTable vt({"scheme", "plant", "coupling", "Δt", "T", "status", "ΔV_max", "at step", "significant",
                    "Thm 4.2 (𝒱_l)", "Thm 5.3 (V_att)", claim_name("Table 1", paper) + " (V)", "γ_min (α = 1/p)",
                    "final \\|b̃\\|",
                    "final Φ"});
  for (const StudyVerification& vr : d.verified) {
    const StudyRollout& r = *vr.run;
    const RunVerification& v = vr.verify;
    const ComponentAnalysis& t = v.components[0];
    std::ostringstream dt, tf;
    dt << r.pb.scenario.dt;
    tf << r.pb.scenario.tf;
    vt.add({to_string(r.scheme), vr.plant, to_string(r.pb.options.coupling), dt.str(), tf.str(),
            to_string(vr.res.status), sci(t.inc.dV_max, 2), std::to_string(t.inc.argmax_step),
            std::to_string(t.inc.significant), claim_cell(v, 0), claim_cell(v, 1), claim_cell(v, 2),
            t.lemma.available ? sci(t.lemma.gamma_min, 1) : "-", sci(v.convergence.final_position_error, 1),
            sci(v.convergence.final_attitude_error, 1)});
  }
  return vt.str();
}

/// Each failed claim with its evidence (the setting is in the evidence).
std::string failed_claims(const ReportData& d, bool paper) {
  std::ostringstream md;
  for (const StudyVerification& vr : d.verified)
    for (const Claim& c : vr.verify.claims)
      if (c.holds && !*c.holds)
        md << "- **" << claim_name(c.claim, paper) << "** (" << c.statement << "): " << c.evidence << "\n";
  return md.str();
}

/// The settings table: each value and whether it is the paper's.
std::string settings_table(const Problem& b, bool paper) {
  MarkdownTable t({"setting", "value", paper ? "source" : "the paper's section 8"});
  auto paper_or = [paper](bool same, const std::string& paper_value) {
    if (!paper) return same ? std::string("the same") : paper_value;
    return same ? std::string("paper") : "changed (the paper: " + paper_value + ")";
  };
  t.add({"m", g10(b.plant.m) + " kg", paper_or(b.plant.m == 4.0, "4 kg")});
  t.add({"g", g10(b.plant.g) + " m/s²", "NOT IN THE PAPER"});
  t.add({"J", "diag(" + g10(b.plant.J(0, 0)) + ", " + g10(b.plant.J(1, 1)) + ", " + g10(b.plant.J(2, 2)) + ") kg m²",
         "NOT IN THE PAPER"});
  t.add({"trajectory", to_string(b.scenario.reference.kind),
         paper_or(b.scenario.reference.kind == TrajectoryKind::helix, "helix")});
  t.add({"dt, T", g10(b.scenario.dt) + " s, " + g10(b.scenario.tf) + " s",
         paper_or(b.scenario.dt == 0.01 && b.scenario.tf == 5.0, "0.01 s, 5 s")});
  t.add({"P, β, κ, k_l, Γ",
         g10(b.discrete.P(0, 0)) + " I, " + g10(b.discrete.beta) + ", " + g10(b.discrete.kappa) + ", " +
             g10(b.discrete.kl) + ", " + g10(b.discrete.Gamma),
         paper_or(b.discrete.P == 4.0 * Mat3d::Identity() && b.discrete.beta == 0.01 && b.discrete.kappa == 0.009 &&
                      b.discrete.kl == 0.01 && b.discrete.Gamma == 0.1,
                  "4 I, 0.01, 0.009, 0.01, 0.1")});
  t.add({"p, K, k_p (discrete)",
         g10(b.discrete.p) + ", diag(" + g10(b.discrete.K(0)) + ", " + g10(b.discrete.K(1)) + ", " +
             g10(b.discrete.K(2)) + "), " + g10(b.discrete.kp),
         "NOT IN THE PAPER"});
  t.add({"P_r, κ_t, L_Ψ, k_p, κ_r",
         g10(b.continuous.Pr(0, 0)) + " I, " + g10(b.continuous.kt) + ", " + g10(b.continuous.L(0, 0)) + " I, " +
             g10(b.continuous.kp) + ", " + g10(b.continuous.kr),
         paper_or(b.continuous.Pr == 5.0 * Mat3d::Identity() && b.continuous.kt == 0.8 &&
                      b.continuous.L == 3.5 * Mat3d::Identity() && b.continuous.kp == 4.5 && b.continuous.kr == 0.04,
                  "5 I, 0.8, 3.5 I, 4.5, 0.04")});
  t.add({"p, K (continuous)",
         g10(b.continuous.p) + ", diag(" + g10(b.continuous.K(0)) + ", " + g10(b.continuous.K(1)) + ", " +
             g10(b.continuous.K(2)) + ")",
         "NOT IN THE PAPER"});
  t.add({"thrust, coupling", std::string(to_string(b.options.thrust)) + ", " + to_string(b.options.coupling),
         "the paper's reading (docs/readings.md)"});
  t.add({"desired attitude, rates, torque",
         std::string(to_string(b.options.desired_attitude)) + ", " + to_string(b.options.desired_rates) + ", " +
             to_string(b.options.continuous_torque),
         "NOT IN THE PAPER (docs/readings.md)"});
  return t.str();
}

std::string tuned_section(const ReportData& d, const StudyPicks& picks, bool paper) {
  std::ostringstream md;
  const TuneResult& tuned = d.tuned;
  const std::string own = paper ? "paper" : "problem's";
  md << "\n## Tuned gains against the " << own << (paper ? "'s" : "") << "\n\n"
     << "`" << d.optimizer << "`, " << tuned.opt.evaluations << " evaluations, "
     << fixed(tuned.opt.seconds, 2) << " s, " << tuned.opt.termination << "; cost " << sci(tuned.before.total, 3)
     << " → " << sci(tuned.after.total, 3) << " (tuned problem: `tuned-problem.toml`).\n\n";
  MarkdownTable params({"parameter", paper ? "paper problem" : "the problem", "tuned"});
  for (size_t i = 0; i < d.tune.parameters.size(); ++i)
    params.add({d.tune.parameters[i].name, g10(parameter_value(d.tune.parameters[i], tuned.u0[i])),
                g10(parameter_value(d.tune.parameters[i], tuned.u[i]))});
  md << params.str();
  if (picks.discrete) {
    const RunSummary& p = picks.discrete->summary;
    const RunSummary& t = d.tuned_summary;
    MarkdownTable cmp({"figure", paper ? "paper gains" : "the problem's gains", "tuned"});
    cmp.add({"final position error (m)", sci(p.final_position_error, 2), sci(t.final_position_error, 2)});
    cmp.add({"final attitude error (rad)", sci(p.final_attitude_error, 2), sci(t.final_attitude_error, 2)});
    cmp.add({"settling time (s)", p.settling_time ? fixed(*p.settling_time, 2) : "-",
             t.settling_time ? fixed(*t.settling_time, 2) : "-"});
    cmp.add({"max thrust (N)", fixed(p.max_thrust, 1), fixed(t.max_thrust, 1)});
    cmp.add({"max torque (N m)", fixed(p.max_torque, 2), fixed(t.max_torque, 2)});
    cmp.add({"ΔV_max (97)", sci(p.total.dV_max, 2), sci(t.total.dV_max, 2)});
    md << "\n" << cmp.str();
  } else {
    md << "\n| figure | " << (paper ? "paper gains" : "the problem's gains") << " | tuned |\n|---|---|---|\n";
  }
  if (!tuned.requirements.empty()) {  // [[tune.requirement]]: each re-simulated at the tuned gains
    MarkdownTable req({"requirement", "value", "bound", "holds", "binds"});
    for (const RequirementCheck& c : tuned.requirements)
      req.add({c.name, std::isfinite(c.value) ? g10(c.value) : "-", g10(c.bound), c.holds ? "yes" : "**NO**",
               c.binds ? "yes" : "no"});
    md << "\nThe problem's requirements at the tuned gains (" << (tuned.feasible() ? "all hold" : "NOT all hold")
       << "):\n\n" << req.str();
  }
  md << "\nFigure: [errors with tuned gains](figures/errors_tuned_discrete.png).\n";
  return md.str();
}

/// How each run tracks its reference (any problem): the figures a UAV engineer reads first.
std::string tracking_section(const ReportData& d, const StudyPicks& picks, const Problem& base) {
  std::ostringstream md;
  md << "\n## Tracking: " << to_string(base.scenario.reference.kind) << ", dt = " << gen(base.scenario.dt)
     << " s, T = " << gen(base.scenario.tf) << " s\n\n";
  MarkdownTable t({"run", "status", "settling (s)", "overshoot", "max \\|b̃\\| (m)", "RMS \\|b̃\\| (m)",
                   "final \\|b̃\\| (m)", "heading error max / RMS / final (rad)", "thrust peak / RMS (N)",
                   "torque peak / RMS (N m)", "time saturated (s)"});
  auto row = [&](const std::string& name, const RunSummary& s) {
    t.add({name, status_cell(s.result), s.settling_time ? fixed(*s.settling_time, 2) : "not reached",
           fixed(100 * s.overshoot, 1) + " %", sci(s.max_position_error, 2), sci(s.rms_position_error, 2),
           sci(s.final_position_error, 2),
           sci(s.heading_error_max, 2) + " / " + sci(s.heading_error_rms, 2) + " / " + sci(s.heading_error_final, 2),
           fixed(s.max_thrust, 2) + " / " + fixed(s.rms_thrust, 2), fixed(s.max_torque, 3) + " / " + fixed(s.rms_torque, 3),
           fixed(s.clipped_steps * s.dt, 2)});
  };
  if (picks.discrete) row("discrete, the problem's gains", picks.discrete->summary);
  row("discrete, tuned gains", d.tuned_summary);
  if (picks.continuous) row("sampled continuous", picks.continuous->summary);
  md << t.str()
     << "\nsettling: the first t after which |b̃| < " << gen(d.tuned_summary.settle_tol)
     << " m for good; overshoot: how far the vehicle passes the reference along its initial error, as a fraction of "
        "it; heading error: the angle from R e1 to b1c's part normal to R e3; torque: |τ|; saturated: steps whose "
        "command the actuator limits ([vehicle]) changed.\n";
  return md.str();
}

std::string tolerance_section(const ReportData& d) {
  const ToleranceResult& tr = d.tolerance;
  const ToleranceSettings& tol = d.tolerance_settings;
  std::ostringstream md;
  md << "\n## Disturbance tolerance, eq (82), with the tuned gains\n\n"
     << "N (81): |s_K| ≤ " << tol.s_max << ", |ψ| ≤ " << tol.psi_max << ". Bound (82): |uD| ≤ "
     << sci(tr.bound.bound_impulse, 3) << " N m s, i.e. |τ_D| ≤ " << sci(tr.bound.bound_torque, 3) << " N m. "
     << "Rays from I leaving {|s_K| ≤ s_max} before π: " << tr.neighbourhood.exits_before_pi << "/"
     << tr.neighbourhood.directions << "; staying inside S (58) until then: " << tr.neighbourhood.stay_in_S << "/"
     << tr.neighbourhood.directions
     << (tr.neighbourhood.inside_S() ? "" : " (N is not inside S × R³, as Corollary 6.1 assumes)") << ".\n\n";
  MarkdownTable t({"class", "cases", "empirical \\|τ_D\\| (N m)", "ratio to the bound", "worst case"});
  for (const auto& c : tr.classes)
    t.add({c.name, std::to_string(c.cases), sci(c.empirical_torque, 3), sci(c.empirical_torque / tr.bound.bound_torque, 2),
           c.worst});
  md << t.str();
  if (!tr.per_dt.empty()) {
    md << "\nEvery (Δt, T) of the study (torques in N m; steady state: the fixed point (1 − Φ)ψ* = ΔtJ⁻¹τ at the edge of "
          "N, docs/verification.md; ratio: the smallest empirical class over the bound (82)):\n\n";
    MarkdownTable g({"Δt", "T", "(82)", "(87) 1/p", "J-weighted", "steady state", "constant", "random", "sinusoid",
                     "constant / steady", "ratio", "verdict"});
    for (const ToleranceGrid& grid : tr.per_dt) {
      const auto cell = [&](const char* name) {
        for (const ToleranceClass& c : grid.classes)
          if (c.name == name && c.cases > 0) return sci(c.empirical_torque, 3) + (c.non_monotone ? "*" : "");
        return std::string("-");
      };
      double constant = 0;
      for (const ToleranceClass& c : grid.classes)
        if (c.name == "constant") constant = c.empirical_torque;
      std::ostringstream dt, tf;
      dt << grid.grid.dt;
      tf << grid.grid.tf;
      g.add({dt.str(), tf.str(), sci(grid.readings.printed, 3), sci(grid.readings.exponent_1p, 3),
             sci(grid.readings.J_weighted, 3), sci(grid.steady_state_torque, 3), cell("constant"), cell("random"),
             cell("sinusoidal"), grid.steady_state_torque > 0 ? fixed(constant / grid.steady_state_torque, 3) : "-",
             fixed(grid.ratio, 3),
             !grid.undisturbed_enters ? "undisturbed loop does not enter N"
             : grid.holds             ? "bound holds"
                                      : "bound violated"});
    }
    md << g.str();
  }
  return md.str();
}

}  // namespace

std::vector<std::string> write_report(const Problem& base, const std::vector<StudyRollout>& study,
                                      const ReportData& d, const std::string& study_text, const std::string& dir,
                                      const std::function<void(const std::string&)>& progress, Outputs& outputs) {
  const fs::path root(dir);
  FigureWriter w{root / "figures", root / "data", outputs, {}};
  const bool paper = is_paper_study(base, read_table1(source_file("data/table1.csv")));
  w.paper = paper;
  std::error_code ec;
  fs::create_directories(w.figs, ec);
  fs::create_directories(w.data, ec);
  if (ec) throw FileError(dir + ": cannot create the report directory (" + ec.message() + ")");
  const Coupling coupling = base.options.coupling;
  const StudyPicks picks = write_study_figures(base, study, w);
  write_tuned_figure(d, coupling, w);
  w.put(root / "tuned-problem.toml",
        problem_to_toml(d.tuned_problem, {"Discrete gains tuned by ftstune " FTSTUNE_VERSION " report (" + d.optimizer + ")"}));
  write_trajectory_figure(base, paper, picks, w);
  const std::string gap = write_gap(base, d, picks, w);
  const DrawResult drawn = draw_figures(w.figs.string(), w.figures);
  for (const Figure& f : w.figures)
    if (drawn.have_gnuplot && std::find(drawn.failed.begin(), drawn.failed.end(), f.name) == drawn.failed.end())
      for (const char* ext : {".png", ".svg"}) outputs.wrote((w.figs / (f.name + ext)).string());
  if (drawn.have_gnuplot) {
    if (progress)
      progress("figures drawn with gnuplot (" + std::to_string(w.figures.size() - drawn.failed.size()) + " of " +
               std::to_string(w.figures.size()) + ")");
  } else {
    std::cerr << "ftstune report: gnuplot not found: wrote the data, the gnuplot scripts and report.md, but no images "
                 "(install the Debian package gnuplot-nox)\n";
  }

  std::ostringstream md;
  md << "# ftstune report: " << base.source << "\n\n"
     << "Produced by `ftstune " FTSTUNE_VERSION " report` (or `reproduce --out`). Every number below is computed by "
        "the toolkit from the problem file"
     << (paper ? "; the paper's values come from `data/table1.csv`" : "") << ".\n\n";
  if (!drawn.have_gnuplot)
    md << "> gnuplot is not installed: the figures' data and scripts are here, but no images. Install the Debian "
          "package `gnuplot-nox` and run `gnuplot NAME.gp` in `figures/`.\n\n";
  for (const auto& f : drawn.failed)
    md << "> gnuplot failed on `figures/" << f << ".gp` (see `figures/" << f << ".log`).\n";
  md << "## Settings\n\n" << settings_table(base, paper);
  md << (paper ? "\n## Table 1, reproduced\n\n```\n" : "\n## The study: every (dt, T) of scenario.study\n\n```\n")
     << study_text << "```\n";
  md << tracking_section(d, picks, base) << "\n";
  md << "## Figures\n\n";
  for (const Figure& f : w.figures)
    md << "- " << f.caption << ": [PNG](figures/" << f.name << ".png), [SVG](figures/" << f.name << ".svg), script `figures/"
       << f.name << ".gp`\n";
  if (!w.figures.empty()) md << "\n![" << w.figures[0].caption << "](figures/" << w.figures[0].name << ".png)\n";
  for (const Figure& f : w.figures)
    if (f.name.rfind("errors_discrete", 0) == 0) {
      md << "\n![" << f.caption << "](figures/" << f.name << ".png)\n";
      break;
    }
  md << tuned_section(d, picks, paper);
  md << "\n## Verification (LGVI model and CVODE plant, sampled-data)\n\n" << verify_table(d, paper)
     << "\nsignificant: increments above the noise floor (the precision V can be computed to at those steps); "
        "γ_min: min_k −(V_{k+1} − V_k)/V_k^α of Lemma 3.1 with α = 1/p over the steps above the floor (negative: "
        "violated). Each claim is judged on its own function (docs/verification.md); '-': the claim does not concern "
        "the run's law. These are the worst cases found along these rollouts, not proofs.\n\nThe claims that fail, "
        "with their evidence:\n\n"
     << failed_claims(d, paper);
  md << tolerance_section(d);
  md << "\n## The CVODE gap (" << to_string(coupling) << ")\n\n" << gap
     << "\nFigure: [position error, LGVI against CVODE](figures/cvode_gap.png).\n";
  w.put(root / "report.md", md.str());
  std::cout << "wrote the report: " << (root / "report.md").string() << " (" << w.figures.size() << " figures in "
            << w.figs.string() << (drawn.have_gnuplot ? "" : ", scripts only: install gnuplot-nox for the images") << ")\n";
  return drawn.failed;
}

int make_report(const ProblemFile& pf, const std::vector<StudyRollout>& study, const std::string& study_text,
                const std::string& dir, bool quiet, Outputs& outputs) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::function<void(const std::string&)> progress = [&](const std::string& what) {
    if (quiet) return;
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::fprintf(stderr, "[report %6.2f s] %s\n", el, what.c_str());
  };
  const ReportData data = compute_report(pf, study, progress);
  const std::vector<std::string> failed = write_report(pf.problem, study, data, study_text, dir, progress, outputs);
  for (const auto& f : failed)
    std::cerr << "ftstune: error: gnuplot failed on " << (fs::path(dir) / "figures" / (f + ".gp")).string() << " (see its .log)\n";
  return failed.empty() ? 0 : 1;
}

}  // namespace ftstune
