#include "report.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "analysis.hpp"
#include "format.hpp"
#include "cvode_plant.hpp"
#include "ftstune_version.hpp"
#include "params.hpp"
#include "problem_io.hpp"
#include "tolerance.hpp"
#include "tuner.hpp"

namespace ftstune {
namespace fs = std::filesystem;

namespace {

std::string run_name(Scheme s, double dt) {
  char b[64];
  std::snprintf(b, sizeof b, "%s_dt%g", to_string(s), dt);
  return b;
}

/// The data behind the error and Lyapunov figures: one row per step.
std::string figure_csv(const RolloutWorkspace<double>& ws, long rows) {
  std::string s =
      "t,pos_err,vel_err,omega_err,att_err,f,tau_norm,tau_x,tau_y,tau_z,V,dV_decrease,dV_increase,"
      "b_x,b_y,b_z,bd_x,bd_y,bd_z\n";
  for (long k = 0; k < rows; ++k) {
    const StepRecord<double>& r = ws.rows[k];
    const double dV = k + 1 < rows ? ws.rows[k + 1].V() - r.V() : 0.0;
    const double vals[] = {r.t,
                           (r.b - r.bd).norm(),
                           (r.v - r.vd).norm(),
                           r.omega.norm(),
                           r.att_err,
                           r.f,
                           r.tau.norm(),
                           r.tau(0),
                           r.tau(1),
                           r.tau(2),
                           r.V(),
                           dV < 0 ? -dV : NAN,
                           dV > 0 ? dV : NAN,
                           r.b(0),
                           r.b(1),
                           r.b(2),
                           r.bd(0),
                           r.bd(1),
                           r.bd(2)};
    for (size_t i = 0; i < sizeof vals / sizeof vals[0]; ++i) {
      if (i) s += ',';
      s += std::isnan(vals[i]) ? std::string("NaN") : g17(vals[i]);
    }
    s += '\n';
  }
  return s;
}

/// A gnuplot script drawing `body` once for PNG and once for SVG.
std::string gnuplot_script(const std::string& name, const std::string& body, int w = 1200, int h = 900) {
  std::ostringstream os;
  os << "# " << name << ": written by ftstune " FTSTUNE_VERSION "; run `gnuplot " << name
     << ".gp` in this folder to redraw\n"
     << "set datafile separator ','\nset datafile missing 'NaN'\nset grid\n"
     << "do for [fmt in \"png svg\"] {\n"
     << "  if (fmt eq \"png\") { set terminal pngcairo size " << w << "," << h << " font ',10'; set output '" << name
     << ".png' } else { set terminal svg size " << w << "," << h << " font ',10' dynamic; set output '" << name
     << ".svg' }\n"
     << body << "  unset output\n}\n";
  return os.str();
}

std::string errors_body(const std::string& data, const std::string& title) {
  const std::string f = "'../data/" + data + "'";
  return "  set multiplot layout 3,2 title '" + title + "'\n"
         "  set logscale y\n"
         "  set xlabel 't (s)'\n"
         "  set title '(a) position error |b - b_d| (m)'\n  plot " + f + " every ::1 using 1:2 with lines lw 2 notitle\n"
         "  set title '(b) velocity error |v - v_d(t)| (m/s), against the analytic v_d'\n  plot " + f + " every ::1 using 1:3 with lines lw 2 notitle\n"
         "  set title '(c) angular velocity error |omega| (rad/s)'\n  plot " + f + " every ::1 using 1:4 with lines lw 2 notitle\n"
         "  set title '(d) attitude error angle, eq (96) (rad)'\n  plot " + f + " every ::1 using 1:5 with lines lw 2 notitle\n"
         "  unset logscale y\n"
         "  set title '(e) thrust f (N)'\n  plot " + f + " every ::1 using 1:6 with lines lw 2 notitle\n"
         "  set title '(f) torque (N m)'\n  plot " + f + " every ::1 using 1:8 with lines title 'tau_x', '' every ::1 using 1:9 with lines title 'tau_y', '' every ::1 using 1:10 with lines title 'tau_z'\n"
         "  unset multiplot\n";
}

std::string lyapunov_body(const std::string& data, const std::string& title) {
  const std::string f = "'../data/" + data + "'";
  return "  set multiplot layout 2,1 title '" + title + "'\n"
         "  set logscale y\n  set format y '10^{%L}'\n  set xlabel 't (s)'\n"
         "  set title 'V_k = V_{pos} (35) + V_{att} (66)'\n  plot " + f + " every ::1 using 1:11 with lines lw 2 notitle\n"
         "  set title '|V_{k+1} - V_k|: decreases (blue), increases (red, marked)'\n"
         "  plot " + f + " every ::1 using 1:12 with lines lc rgb '#1f77b4' title 'decrease', " + f +
         " every ::1 using 1:13 with points pt 7 ps 0.6 lc rgb '#d62728' title 'increase (dV > 0)'\n"
         "  unset multiplot\n";
}

/// Text for a markdown table cell: a literal '|' would end the cell.
std::string cell(const std::string& x) {
  std::string out;
  for (char c : x) out += c == '|' ? std::string("\\|") : std::string(1, c);
  return out;
}

struct Figure {
  std::string name, caption;
};

}  // namespace

void write_report(const Problem& base, const std::vector<StudyRun>& study, const std::string& study_text,
                  const std::string& dir, bool quiet) {
  const auto t0 = std::chrono::steady_clock::now();
  auto progress = [&](const std::string& what) {
    if (quiet) return;
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::fprintf(stderr, "[report %6.2f s] %s\n", el, what.c_str());
  };
  const fs::path root(dir), figs = root / "figures", data = root / "data";
  std::error_code ec;
  fs::create_directories(figs, ec);
  fs::create_directories(data, ec);
  if (ec) throw std::runtime_error(dir + ": cannot create the report directory (" + ec.message() + ")");
  std::vector<Figure> figures;
  std::ostringstream md;

  // ---- figures of the study (the problem's own coupling: the paper's vehicle) ----
  const Coupling coupling = base.options.coupling;
  const StudyRun* first_discrete = nullptr;
  const StudyRun* first_continuous = nullptr;
  for (const StudyRun& r : study) {
    if (r.pb.options.coupling != coupling) continue;
    if (r.scheme == Scheme::discrete && !first_discrete) first_discrete = &r;
    if (r.scheme == Scheme::continuous && !first_continuous) first_continuous = &r;
    const std::string name = run_name(r.scheme, r.pb.scenario.dt);
    write_file_atomic((data / (name + ".csv")).string(), figure_csv(r.ws, r.res.rows));
    char title[200];
    std::snprintf(title, sizeof title, "%s FTS scheme, %s, dt = %g s, T = %g s (%s)",
                  r.scheme == Scheme::discrete ? "discrete-time" : "sampled continuous", to_string(coupling),
                  r.pb.scenario.dt, r.pb.scenario.tf, to_string(r.res.status));
    write_file_atomic((figs / ("errors_" + name + ".gp")).string(),
                      gnuplot_script("errors_" + name, errors_body(name + ".csv", title)));
    figures.push_back({"errors_" + name, std::string("Tracking errors and inputs (the six panels of the paper's Fig 4): ") + title});
    write_file_atomic((figs / ("lyapunov_" + name + ".gp")).string(),
                      gnuplot_script("lyapunov_" + name, lyapunov_body(name + ".csv", title), 1200, 800));
    figures.push_back({"lyapunov_" + name, std::string("Lyapunov function and its increments (what Table 1 summarises): ") + title});
  }
  progress("study figures written");

  // ---- tuned discrete gains (the problem's [tune], or the default spec below) ----
  Problem tp = base;
  if (!tp.tune.present) {
    tp.tune.present = true;
    tp.tune.scheme = Scheme::discrete;
    tp.tune.parameters = {{"discrete.kl", std::min(0.005, base.discrete.kl), 1.0, true},
                          {"discrete.Gamma", std::min(1e-3, base.discrete.Gamma), std::max(10.0, base.discrete.Gamma), true},
                          {"discrete.beta", std::min(1e-3, base.discrete.beta), std::max(1.0, base.discrete.beta), true},
                          {"discrete.kappa", std::min(1e-3, base.discrete.kappa), std::max(1.0, base.discrete.kappa), true}};
    tp.tune.weights.position = 1.0;
    tp.tune.weights.attitude = 0.1;
    tp.tune.weights.terminal = 100.0;
    tp.tune.weights.actuator = 1000.0;
    tp.tune.weights.torque_max = 9.5;
  }
  TuneSettings ts;
  ts.optimizer = "nlopt:LN_SBPLX";
  ts.opt.max_evals = 2000;
  ts.opt.time_limit = 60;
  const TuneResult tuned = run_tune(tp, ts);
  Problem tuned_pb = tuned.tuned;
  tuned_pb.tune = TuneSpec{};
  progress("tuning done (" + std::to_string(tuned.opt.evaluations) + " evaluations)");
  RolloutWorkspace<double> tws;
  tws.prepare(tuned_pb);
  const RolloutResult tres = rollout(tuned_pb, Scheme::discrete, tws);
  const RunSummary tsum = summarize(tuned_pb, Scheme::discrete, tres, tws);
  write_file_atomic((data / "tuned_discrete.csv").string(), figure_csv(tws, tres.rows));
  {
    char title[200];
    std::snprintf(title, sizeof title, "tuned discrete-time FTS scheme, %s, dt = %g s, T = %g s", to_string(coupling),
                  tuned_pb.scenario.dt, tuned_pb.scenario.tf);
    write_file_atomic((figs / "errors_tuned_discrete.gp").string(),
                      gnuplot_script("errors_tuned_discrete", errors_body("tuned_discrete.csv", title)));
    figures.push_back({"errors_tuned_discrete", std::string("Tracking errors and inputs with tuned gains: ") + title});
  }
  write_file_atomic((root / "tuned-problem.toml").string(),
                    problem_to_toml(tuned_pb, {"Discrete gains tuned by ftstune " FTSTUNE_VERSION " report (nlopt:LN_SBPLX)"}));

  // ---- Fig 3: the 3-D trajectory against the desired helix ----
  if (first_discrete && first_continuous) {
    const std::string d = "'../data/" + run_name(Scheme::discrete, first_discrete->pb.scenario.dt) + ".csv'";
    const std::string c = "'../data/" + run_name(Scheme::continuous, first_continuous->pb.scenario.dt) + ".csv'";
    const std::string body =
        "  set title 'Trajectory of the vehicle against the desired helix (the paper''s Fig 3), dt = " +
        fixed(first_discrete->pb.scenario.dt, 3) + " s'\n"
        "  set xlabel 'x (m)'\n  set ylabel 'y (m)'\n  set zlabel 'z (m, e3 down)'\n  set view 60,30\n"
        "  splot " + d + " every ::1 using 17:18:19 with lines lw 3 lc rgb 'black' dt 2 title 'desired b_d', " + d +
        " every ::1 using 14:15:16 with lines lw 2 lc rgb '#1f77b4' title 'discrete FTS (paper gains)', " + c +
        " every ::1 using 14:15:16 with lines lw 2 lc rgb '#ff7f0e' title 'sampled continuous FTS', "
        "'../data/tuned_discrete.csv' every ::1 using 14:15:16 with lines lw 2 lc rgb '#2ca02c' title 'discrete FTS (tuned gains)'\n";
    write_file_atomic((figs / "trajectory3d.gp").string(), gnuplot_script("trajectory3d", body, 1000, 800));
    figures.insert(figures.begin(), {"trajectory3d", "The 3-D trajectory against the desired helix (the paper's Fig 3)"});
  }

  // ---- verify (LGVI and CVODE sampled-data, both couplings) ----
  std::ostringstream vt;
  vt << "| scheme | plant | coupling | Δt | status | ΔV_max | at step | significant | α | γ_min | final \\|b̃\\| | final Φ | verdict |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  const std::vector<VerifiedRun> verified = verify_study(study, true, true);
  for (const VerifiedRun& vr : verified) {
    const StudyRun& r = *vr.run;
    const VerifyRun& v = vr.verify;
    const ComponentAnalysis& t = v.components[0];
    vt << "| " << to_string(r.scheme) << " | " << vr.plant << " | " << to_string(r.pb.options.coupling) << " | "
       << r.pb.scenario.dt << " | " << to_string(vr.res.status) << " | " << sci(t.inc.dV_max, 2) << " | "
       << t.inc.argmax_step << " | " << t.inc.significant << " | "
       << (t.rate.available ? fixed(t.rate.alpha, 2) : "-") << " | " << (t.rate.available ? sci(t.rate.gamma_min, 1) : "-")
       << " | " << sci(v.convergence.final_position_error, 1) << " | " << sci(v.convergence.final_attitude_error, 1)
       << " | " << cell(v.verdict) << " |\n";
  }
  progress("verify done");

  // ---- tolerance of eq (82), on the tuned gains ----
  ToleranceSettings tol;
  tol.s_max = 0.1;
  tol.psi_max = 0.5;
  tol.random_runs = 8;
  tol.threads = 2;
  const ToleranceResult tr = measure_tolerance(tuned_pb, tol);
  progress("tolerance done");

  // ---- CVODE gap, with a figure at the first Δt ----
  std::ostringstream gt;
  gt << "| scheme | Δt | LGVI ΔV_max | CVODE ΔV_max | LGVI \\|b̃\\|_T | CVODE \\|b̃\\|_T | max \\|Δb\\| (m) | CVODE steps |\n"
        "|---|---|---|---|---|---|---|---|\n";
  for (const VerifiedRun& vr : verified) {  // the CVODE runs of the verify table, reused
    const StudyRun& r = *vr.run;
    if (vr.plant != "cvode" || r.pb.options.coupling != coupling) continue;
    const RunSummary sc = summarize(r.pb, r.scheme, vr.res, vr.cvode_ws);
    const TrajectoryDifference diff = compare_trajectories(r.ws, r.res.rows, vr.cvode_ws, vr.res.rows);
    gt << "| " << to_string(r.scheme) << " | " << r.pb.scenario.dt << " | " << sci(r.summary.total.dV_max, 2) << " | "
       << sci(sc.total.dV_max, 2) << " | " << sci(r.summary.final_position_error, 2) << " | "
       << sci(sc.final_position_error, 2) << " | " << sci(diff.position, 2) << " | " << vr.stats.steps << " |\n";
    if (&r == first_discrete || &r == first_continuous)
      write_file_atomic((data / ("cvode_" + run_name(r.scheme, r.pb.scenario.dt) + ".csv")).string(),
                        figure_csv(vr.cvode_ws, vr.res.rows));
  }
  if (first_discrete && first_continuous) {
    const std::string dn = run_name(Scheme::discrete, first_discrete->pb.scenario.dt);
    const std::string cn = run_name(Scheme::continuous, first_continuous->pb.scenario.dt);
    const std::string body =
        "  set title 'Position error on the LGVI model and on the CVODE plant (sampled-data), dt = " +
        fixed(first_discrete->pb.scenario.dt, 3) + " s'\n  set logscale y\n  set xlabel 't (s)'\n  set ylabel '|b - b_d| (m)'\n"
        "  plot '../data/" + dn + ".csv' every ::1 using 1:2 with lines lw 2 title 'discrete, LGVI', '../data/cvode_" + dn +
        ".csv' every ::1 using 1:2 with lines lw 2 dt 2 title 'discrete, CVODE', '../data/" + cn +
        ".csv' every ::1 using 1:2 with lines lw 2 title 'continuous, LGVI', '../data/cvode_" + cn +
        ".csv' every ::1 using 1:2 with lines lw 2 dt 2 title 'continuous, CVODE'\n";
    write_file_atomic((figs / "cvode_gap.gp").string(), gnuplot_script("cvode_gap", body, 1100, 600));
    figures.push_back({"cvode_gap", "The discretisation gap: the same laws on the LGVI model and on the continuous plant"});
  }
  progress("CVODE gap done");

  // ---- run gnuplot ----
  const bool have_gnuplot = std::system("command -v gnuplot >/dev/null 2>&1") == 0;
  std::vector<std::string> failed;
  if (have_gnuplot) {
    for (const Figure& f : figures) {
      const std::string cmd = "cd '" + figs.string() + "' && gnuplot '" + f.name + ".gp' >'" + f.name + ".log' 2>&1";
      if (std::system(cmd.c_str()) != 0) failed.push_back(f.name);
      else fs::remove(figs / (f.name + ".log"), ec);
    }
    progress("figures drawn with gnuplot (" + std::to_string(figures.size() - failed.size()) + " of " +
             std::to_string(figures.size()) + ")");
  } else {
    std::cerr << "ftstune report: gnuplot not found: wrote the data, the gnuplot scripts and report.md, but no images "
                 "(install the Debian package gnuplot-nox)\n";
  }

  // ---- report.md ----
  md << "# ftstune report: " << base.source << "\n\n"
     << "Produced by `ftstune " FTSTUNE_VERSION " report` (or `reproduce --out`). Every number below is computed by "
        "the toolkit from the problem file; the paper's values come from `data/table1.csv`.\n\n";
  if (!have_gnuplot) md << "> gnuplot is not installed: the figures' data and scripts are here, but no images. Install the Debian package `gnuplot-nox` and run `gnuplot NAME.gp` in `figures/`.\n\n";
  for (const auto& f : failed) md << "> gnuplot failed on `figures/" << f << ".gp` (see `figures/" << f << ".log`).\n";
  md << "## Settings\n\n| setting | value | source |\n|---|---|---|\n";
  auto row = [&](const std::string& k, const std::string& v, const std::string& src) {
    md << "| " << k << " | " << v << " | " << src << " |\n";
  };
  auto paper_or = [&](bool same, const std::string& paper_value) {
    return same ? std::string("paper") : "changed (the paper: " + paper_value + ")";
  };
  const Problem& b = base;
  row("m", g10(b.plant.m) + " kg", paper_or(b.plant.m == 4.0, "4 kg"));
  row("g", g10(b.plant.g) + " m/s²", "NOT IN THE PAPER");
  row("J", "diag(" + g10(b.plant.J(0, 0)) + ", " + g10(b.plant.J(1, 1)) + ", " + g10(b.plant.J(2, 2)) + ") kg m²", "NOT IN THE PAPER");
  row("trajectory", to_string(b.scenario.reference.kind), paper_or(b.scenario.reference.kind == TrajectoryKind::helix, "helix"));
  row("dt, T", g10(b.scenario.dt) + " s, " + g10(b.scenario.tf) + " s", paper_or(b.scenario.dt == 0.01 && b.scenario.tf == 5.0, "0.01 s, 5 s"));
  row("P, β, κ, k_l, Γ", g10(b.discrete.P(0, 0)) + " I, " + g10(b.discrete.beta) + ", " + g10(b.discrete.kappa) + ", " +
          g10(b.discrete.kl) + ", " + g10(b.discrete.Gamma),
      paper_or(b.discrete.P == 4.0 * Mat3d::Identity() && b.discrete.beta == 0.01 && b.discrete.kappa == 0.009 &&
                   b.discrete.kl == 0.01 && b.discrete.Gamma == 0.1,
               "4 I, 0.01, 0.009, 0.01, 0.1"));
  row("p, K, k_p (discrete)", g10(b.discrete.p) + ", diag(" + g10(b.discrete.K(0)) + ", " + g10(b.discrete.K(1)) + ", " +
          g10(b.discrete.K(2)) + "), " + g10(b.discrete.kp),
      "NOT IN THE PAPER");
  row("P_r, κ_t, L_Ψ, k_p, κ_r", g10(b.continuous.Pr(0, 0)) + " I, " + g10(b.continuous.kt) + ", " + g10(b.continuous.L(0, 0)) +
          " I, " + g10(b.continuous.kp) + ", " + g10(b.continuous.kr),
      paper_or(b.continuous.Pr == 5.0 * Mat3d::Identity() && b.continuous.kt == 0.8 &&
                   b.continuous.L == 3.5 * Mat3d::Identity() && b.continuous.kp == 4.5 && b.continuous.kr == 0.04,
               "5 I, 0.8, 3.5 I, 4.5, 0.04"));
  row("p, K (continuous)", g10(b.continuous.p) + ", diag(" + g10(b.continuous.K(0)) + ", " + g10(b.continuous.K(1)) + ", " +
          g10(b.continuous.K(2)) + ")", "NOT IN THE PAPER");
  row("thrust, coupling", std::string(to_string(b.options.thrust)) + ", " + to_string(b.options.coupling), "the paper's reading (docs/readings.md)");
  row("desired attitude, rates, torque", std::string(to_string(b.options.desired_attitude)) + ", " +
          to_string(b.options.desired_rates) + ", " + to_string(b.options.continuous_torque), "NOT IN THE PAPER (docs/readings.md)");
  md << "\n## Table 1, reproduced\n\n```\n" << study_text << "```\n\n";
  md << "## Figures\n\n";
  for (const Figure& f : figures)
    md << "- " << f.caption << ": [PNG](figures/" << f.name << ".png), [SVG](figures/" << f.name
       << ".svg), script `figures/" << f.name << ".gp`\n";
  if (!figures.empty()) md << "\n![" << figures[0].caption << "](figures/" << figures[0].name << ".png)\n";
  for (const Figure& f : figures)
    if (f.name.rfind("errors_discrete", 0) == 0) {
      md << "\n![" << f.caption << "](figures/" << f.name << ".png)\n";
      break;
    }
  md << "\n## Tuned gains against the paper's\n\n"
     << "`nlopt:LN_SBPLX`, " << tuned.opt.evaluations << " evaluations, " << fixed(tuned.opt.seconds, 2) << " s, "
     << tuned.opt.status << "; cost " << sci(tuned.before.total, 3) << " → " << sci(tuned.after.total, 3)
     << " (tuned problem: `tuned-problem.toml`).\n\n| parameter | paper problem | tuned |\n|---|---|---|\n";
  for (size_t i = 0; i < tp.tune.parameters.size(); ++i)
    md << "| " << tp.tune.parameters[i].name << " | " << g10(parameter_value(tp.tune.parameters[i], tuned.u0[i])) << " | "
       << g10(parameter_value(tp.tune.parameters[i], tuned.u[i])) << " |\n";
  const StudyRun* paper_run = first_discrete;
  md << "\n| figure | paper gains | tuned |\n|---|---|---|\n";
  if (paper_run) {
    const RunSummary& p = paper_run->summary;
    md << "| final position error (m) | " << sci(p.final_position_error, 2) << " | " << sci(tsum.final_position_error, 2) << " |\n"
       << "| final attitude error (rad) | " << sci(p.final_attitude_error, 2) << " | " << sci(tsum.final_attitude_error, 2) << " |\n"
       << "| settling time (s) | " << (p.settling_time ? fixed(*p.settling_time, 2) : "-") << " | "
       << (tsum.settling_time ? fixed(*tsum.settling_time, 2) : "-") << " |\n"
       << "| max thrust (N) | " << fixed(p.max_thrust, 1) << " | " << fixed(tsum.max_thrust, 1) << " |\n"
       << "| max torque (N m) | " << fixed(p.max_torque, 2) << " | " << fixed(tsum.max_torque, 2) << " |\n"
       << "| ΔV_max (97) | " << sci(p.total.dV_max, 2) << " | " << sci(tsum.total.dV_max, 2) << " |\n";
  }
  md << "\nFigure: [errors with tuned gains](figures/errors_tuned_discrete.png).\n";
  md << "\n## Verification (LGVI model and CVODE plant, sampled-data)\n\n" << vt.str()
     << "\nα, γ_min: the fitted V_{k+1} − V_k ≤ −γ_k V_k^α of Lemma 3.1 over the decreasing steps above rounding. "
        "These are the worst cases found along these rollouts, not proofs.\n";
  md << "\n## Disturbance tolerance, eq (82), with the tuned gains\n\n"
     << "N (81): |s_K| ≤ " << tol.s_max << ", |ψ| ≤ " << tol.psi_max << ". Bound (82): |uD| ≤ "
     << sci(tr.bound.bound_impulse, 3) << " N m s, i.e. |τ_D| ≤ " << sci(tr.bound.bound_torque, 3) << " N m. "
     << "Rays from I leaving {|s_K| ≤ s_max} before π: " << tr.neighbourhood.exits_before_pi << "/"
     << tr.neighbourhood.directions << "; staying inside S (58) until then: " << tr.neighbourhood.stay_in_S << "/"
     << tr.neighbourhood.directions << (tr.neighbourhood.inside_S() ? "" : " (N is not inside S × R³, as Corollary 6.1 assumes)")
     << ".\n\n| class | cases | empirical \\|τ_D\\| (N m) | ratio to the bound | worst case |\n|---|---|---|---|---|\n";
  for (const auto& c : tr.classes)
    md << "| " << c.name << " | " << c.cases << " | " << sci(c.empirical_torque, 3) << " | "
       << sci(c.empirical_torque / tr.bound.bound_torque, 2) << " | " << cell(c.worst) << " |\n";
  md << "\n## The CVODE gap (" << to_string(coupling) << ")\n\n" << gt.str()
     << "\nFigure: [position error, LGVI against CVODE](figures/cvode_gap.png).\n";
  write_file_atomic((root / "report.md").string(), md.str());
  std::cout << "wrote the report: " << (root / "report.md").string() << " (" << figures.size() << " figures in "
            << figs.string() << (have_gnuplot ? "" : ", scripts only: install gnuplot-nox for the images") << ")\n";
}

}  // namespace ftstune
