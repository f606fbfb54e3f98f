// ftstune tune: tune the gains of the problem's [tune] section with NLopt or Ceres; print
// the parameters, the cost terms and each scenario before and after; write the tuned
// problem (atomically, with a [meta] record) and the history.
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include <filesystem>

#include "cli/command.hpp"
#include "cli/figures.hpp"
#include "cli/format.hpp"
#include "cli/output.hpp"
#include "cli/outputs.hpp"
#include "cli/results.hpp"
#include "cli/table.hpp"
#include "ftstune_version.hpp"
#include "src/rollout.hpp"
#include "src/run_summary.hpp"
#include "src/thread_pool.hpp"
#include "tuning/params.hpp"
#include "tuning/tuner.hpp"

namespace ftstune {
namespace {

namespace fs = std::filesystem;

struct TuneArgs : TuneRequest {
  ProblemArgs problem;
  std::string out, json;
  bool quiet = false;
  std::string pareto;  // "GOAL_A,GOAL_B"
  int points = 7;
};

/// Each requirement re-simulated: value, bound, whether it holds and whether it binds.
void print_requirements(const std::vector<RequirementCheck>& checks) {
  if (checks.empty()) return;
  const TextTable t({Column::left_aligned("requirement", 44), Column::right_aligned("value", 12),
                     Column::right_aligned("bound", 12), Column::right_aligned("holds", 6),
                     Column::right_aligned("binds", 6)});
  std::cout << "\n" << t.header();
  for (const RequirementCheck& c : checks)
    std::cout << t.row({c.name, std::isfinite(c.value) ? gen(c.value) : "-", gen(c.bound), c.holds ? "yes" : "NO",
                        c.binds ? "yes" : "no"});
}

/// Each scenario's closed-loop figures with the gains before and after.
void print_scenarios(const Problem& before_pb, const Problem& after_pb, const TuneSpec& spec) {
  const TextTable t({Column::left_aligned("scenario", 12), Column::left_aligned("", 7), Column::right_aligned("status", 10),
                     Column::right_aligned("|b_err|_T", 10), Column::right_aligned("att_T", 10),
                     Column::right_aligned("settle", 8), Column::right_aligned("max_f", 7),
                     Column::right_aligned("max_tau", 7), Column::right_aligned("dV_max", 11)});
  std::cout << "\n" << t.header();
  const std::vector<Problem> before = tuning_scenarios(before_pb, spec), after = tuning_scenarios(after_pb, spec);
  for (size_t i = 0; i < before.size(); ++i) {
    for (int which = 0; which < 2; ++which) {
      const Problem& p = which == 0 ? before[i] : after[i];
      RolloutWorkspace<double> ws;
      ws.prepare(p);
      const RolloutResult res = rollout(p, spec.scheme, ws);
      const RunSummary s = summarize(p, spec.scheme, res, ws, spec.weights.settle_tol);
      const std::string name = "dt=" + gen(p.scenario.dt) + " T=" + gen(p.scenario.tf);
      std::cout << t.row({which == 0 ? name : "", which == 0 ? "before" : "after", to_string(res.status),
                          sci(s.final_position_error, 2), sci(s.final_attitude_error, 2),
                          s.settling_time ? fixed(*s.settling_time, 2) : "-", fixed(s.max_thrust, 1),
                          fixed(s.max_torque, 2), sci(s.total.dV_max, 2)});
    }
  }
}

/// The optimiser and local algorithm left to their defaults, resolved for this problem.
TuneArgs resolved_args(TuneArgs a, const ProblemFile& pf) {
  static_cast<TuneRequest&>(a) = resolved(static_cast<const TuneRequest&>(a), pf, !a.pareto.empty());
  return a;
}

TuneSettings settings_of(const TuneArgs& a, const ProblemFile& pf) {
  std::function<void(long, double, double)> progress;
  if (!a.quiet)
    progress = [](long evals, double best, double secs) {
      std::fprintf(stderr, "[tune] %6ld evaluations  best cost %.6e  %.1f s\n", evals, best, secs);
    };
  return tune_settings(a, pf, progress);
}

/// The cost term named `name` (its index), or a UsageError naming the choices.
int cost_term_named(const std::string& name) {
  for (int t = 0; t < kPenalty; ++t)
    if (name == cost_term_name(t)) return t;
  std::string choices;
  for (int t = 0; t < kPenalty; ++t) choices += std::string(t ? ", " : "") + cost_term_name(t);
  throw UsageError("--pareto: unknown cost term \"" + name + "\" (one of " + choices + ")");
}

/// ftstune tune --pareto A,B: the ε-constraint sweep, printed and (with --out DIR) written as
/// pareto.csv, pareto.gp (+ .png/.svg with gnuplot) and point_NN.toml, one replayable problem
/// file per point.
int run_pareto(const TuneArgs& a, const ProblemFile& pf, Outputs& out) {
  const auto comma = a.pareto.find(',');
  if (comma == std::string::npos || a.pareto.find(',', comma + 1) != std::string::npos)
    throw UsageError("--pareto: two cost terms separated by a comma, e.g. effort,settling (got \"" + a.pareto + "\")");
  const int ga = cost_term_named(a.pareto.substr(0, comma)), gb = cost_term_named(a.pareto.substr(comma + 1));
  if (ga == gb) throw UsageError("--pareto: two different cost terms (got " + a.pareto + " twice)");
  const Problem& pb = pf.problem;
  const TuneSpec& spec = *pf.tune;
  ParetoResult r;
  r = pareto_front(pb, spec, settings_of(a, pf), ga, gb, a.points);
  const std::string A = cost_term_name(ga), B = cost_term_name(gb);
  std::cout << "ftstune " FTSTUNE_VERSION " tune --pareto " << A << "," << B << " " << pb.source << " ("
            << to_string(spec.scheme) << " scheme, " << spec.requirements.size() << " requirement"
            << (spec.requirements.size() == 1 ? "" : "s") << ", optimizer " << optimizer_text(a) << ", seed " << a.seed
            << ")\nepsilon-constraint sweep: minimise " << A << " subject to " << B << " <= epsilon (raw terms, mean over "
            << "the scenarios), " << r.candidates << " points solved, " << r.points.size()
            << " feasible and non-dominated\n\n";
  std::vector<Column> cols = {Column::right_aligned("point", 5), Column::right_aligned(A, 13),
                              Column::right_aligned(B, 13), Column::right_aligned("epsilon", 13)};
  for (const TuneParameter& p : spec.parameters) cols.push_back(Column::right_aligned(p.name, 16));
  const TextTable t(cols);
  std::cout << t.header();
  std::string csv = "point," + A + "," + B + ",epsilon,evaluations";
  for (const TuneParameter& p : spec.parameters) csv += "," + p.name;
  csv += ",file\n";
  for (size_t i = 0; i < r.points.size(); ++i) {
    const ParetoPoint& q = r.points[i];
    char name[32];
    std::snprintf(name, sizeof name, "point_%02zu.toml", i + 1);
    std::vector<std::string> row = {std::to_string(i + 1), sci(q.a, 5), sci(q.b, 5),
                                    std::isfinite(q.epsilon) ? sci(q.epsilon, 5) : "-"};
    csv += std::to_string(i + 1) + "," + g17(q.a) + "," + g17(q.b) + "," +
           (std::isfinite(q.epsilon) ? g17(q.epsilon) : "inf") + "," + std::to_string(q.evaluations);
    for (size_t j = 0; j < spec.parameters.size(); ++j) {
      const double v = parameter_value(spec.parameters[j], q.u[j]);
      row.push_back(gen(v));
      csv += "," + g17(v);
    }
    csv += std::string(",") + name + "\n";
    std::cout << t.row(row);
    if (a.out.empty()) continue;
    ProblemFile point = pf;
    point.problem = q.problem;
    point.tune = q.tuned_spec;
    std::ostringstream meta;
    meta << std::setprecision(17) << "\n[meta]\ntuned_from = \"" << pb.source << "\"\npareto = \"" << A << "," << B
         << "\"\npoint = " << i + 1 << "\n" << A << " = " << g17(q.a) << "\n" << B << " = " << g17(q.b)
         << "\nepsilon = " << (std::isfinite(q.epsilon) ? g17(q.epsilon) : "inf") << "\noptimizer = \"" << a.optimizer
         << "\"\nlocal = \"" << a.local << "\"\nseed = " << a.seed << "\nmultistart = " << a.multistart
         << "\nmax_evals = " << a.max_evals
         << "\nftstune_version = \"" FTSTUNE_VERSION "\"\n"
         << requirements_meta(q.requirements);
    out.put((fs::path(a.out) / name).string(),
            problem_file_toml(point, {"Pareto point " + std::to_string(i + 1) + " (" + A + ", " + B + ") by ftstune " +
                                          FTSTUNE_VERSION " tune --pareto " + pb.source}) +
                meta.str());
  }
  if (!a.out.empty()) {
    out.put((fs::path(a.out) / "pareto.csv").string(), csv);
    const std::string body = "  set xlabel '" + A + " (raw cost term)'\n  set ylabel '" + B +
                             " (raw cost term)'\n  set title 'Trade-off " + A + " vs " + B + " under the requirements: " +
                             pb.source + "'\n  plot 'pareto.csv' every ::1 using 2:3 with linespoints pt 7 lw 2 "
                             "title 'feasible, non-dominated points'\n";
    out.put((fs::path(a.out) / "pareto.gp").string(), gnuplot_script("pareto", body, 900, 650));
    const DrawResult drawn = draw_figures(a.out, {{"pareto", "the trade-off"}});
    if (drawn.have_gnuplot && drawn.failed.empty())
      for (const char* ext : {".png", ".svg"}) out.wrote((fs::path(a.out) / (std::string("pareto") + ext)).string());
    else if (!drawn.have_gnuplot)
      std::cerr << "ftstune tune: gnuplot not found: wrote pareto.csv and pareto.gp but no image\n";
  }
  out.commit(r.points.empty() ? "no feasible point" : "complete");
  if (!a.out.empty()) std::cout << "\nwrote " << a.out << " (pareto.csv, pareto.gp, point_NN.toml)\n";
  if (r.points.empty()) {
    std::cerr << "ftstune tune: no point of the sweep meets every requirement\n";
    return 1;
  }
  return 0;
}

int run(const TuneArgs& args) {
  Outputs out("tune");
  const ProblemFile pf = load_problem_file(args.problem);
  const TuneArgs a = resolved_args(args, pf);
  if (!a.pareto.empty()) {
    if (!a.out.empty()) out.directory(a.out);
    if (!a.json.empty()) throw UsageError("--json: not with --pareto (the sweep writes pareto.csv into --out)");
  } else {
    out.file(a.json);
    out.file(a.out);
  }
  const Problem& pb = pf.problem;
  if (!pf.tune) throw UsageError(pb.source + ": no [tune] section: nothing to tune");
  const TuneSpec& spec = *pf.tune;
  if (!a.pareto.empty()) return run_pareto(a, pf, out);
  TuneSettings ts = settings_of(a, pf);
  ts.keep_best_on_interrupt = true;  // SIGINT: the best point so far, written marked incomplete
  TuneResult r;
  r = run_tune(pb, spec, ts);
  if (r.interrupted)
    std::cout << "INTERRUPTED (signal " << r.interrupted << ") after " << r.opt.evaluations
              << " evaluations: the best point so far follows, and --out/--json are marked incomplete\n";
  std::cout << "ftstune " FTSTUNE_VERSION " tune " << pb.source << " (" << to_string(spec.scheme) << " scheme, "
            << r.before_scenarios.size() << " scenario" << (r.before_scenarios.size() > 1 ? "s" : "") << ", "
            << (spec.worst_case ? "worst case" : "mean") << ")\n"
            << "optimizer " << optimizer_text(a) << (a.multistart > 1 ? ", " + std::to_string(a.multistart) + " starts" : "")
            << ": " << r.opt.termination << " (" << r.opt.status.message() << "), "
            << r.opt.evaluations << " evaluations, " << fixed(r.opt.seconds, 2) << " s, seed " << a.seed << "\n\n";
  const TextTable params({Column::left_aligned("parameter", 20), Column::right_aligned("initial", 14),
                          Column::right_aligned("final", 14)});
  std::cout << params.header();
  for (size_t i = 0; i < spec.parameters.size(); ++i) {
    const TuneParameter& p = spec.parameters[i];
    std::cout << params.row({p.name, gen(parameter_value(p, r.u0[i])), gen(parameter_value(p, r.u[i]))});
  }
  std::string at_bound;  // a parameter on its box's edge: the box, not a requirement, is active there
  for (size_t i = 0; i < spec.parameters.size(); ++i) {
    const TuneParameter& p = spec.parameters[i];
    const double lo = parameter_variable(p, p.lower), hi = parameter_variable(p, p.upper), tol = 1e-6 * (hi - lo);
    if (r.u[i] <= lo + tol || r.u[i] >= hi - tol)
      at_bound += (at_bound.empty() ? "" : ", ") + p.name + (r.u[i] >= hi - tol ? " (upper)" : " (lower)");
  }
  if (!at_bound.empty()) std::cout << "at a bound of the box: " << at_bound << "\n";
  const TextTable terms({Column::left_aligned("cost term", 20), Column::right_aligned("before", 14),
                         Column::right_aligned("after", 14)});
  std::cout << "\n" << terms.header();
  for (int t = 0; t < kNumTerms; ++t)
    std::cout << terms.row({cost_term_name(t), sci(r.before.terms[t], 6), sci(r.after.terms[t], 6)});
  std::cout << terms.row({"total", sci(r.before.total, 6), sci(r.after.total, 6)});
  if (a.optimizer.rfind("ceres", 0) == 0)
    std::cout << "(Ceres minimised the least-squares form, final 0.5*sum r^2 = " << sci(r.opt.cost, 6)
              << "; the table is the tuner's cost)\n";
  print_scenarios(pb, r.tuned, spec);
  print_requirements(r.requirements);
  const std::string not_met = unmet_requirements(r.requirements);
  if (!a.out.empty()) out.stage(a.out, tuned_problem_toml(pf, r, a));
  if (!a.json.empty()) out.stage(a.json, json_text(tune_json(r, spec, a), pb, &spec));
  out.commit(r.interrupted ? "incomplete: interrupted" : "complete");
  for (const std::string& f : {a.out, a.json})
    if (!f.empty()) std::cout << "\nwrote " << f << (r.interrupted ? " (marked incomplete)" : "") << "\n";
  if (r.interrupted) return 128 + r.interrupted;
  if (!not_met.empty()) {
    std::cerr << "ftstune tune: requirements not met (the least violating point found is reported): " << not_met << "\n";
    return 1;
  }
  return tune_succeeded(r) ? 0 : 1;
}

}  // namespace

void add_tune(CLI::App& app, Commands& c) {
  auto a = std::make_shared<TuneArgs>();
  auto* cmd = app.add_subcommand("tune", "tune the gains of the problem's [tune] section with NLopt or Ceres");
  add_problem_options(cmd, a->problem, false);
  cmd->add_option("--optimizer", a->optimizer,
                  "nlopt:NAME (e.g. nlopt:LN_BOBYQA, nlopt:GN_CRS2_LM, nlopt:G_MLSL_LDS; with requirements "
                  "nlopt:LN_COBYLA, nlopt:GN_ISRES, nlopt:AUGLAG) | ceres | ceres:numeric (default: nlopt:LN_SBPLX, "
                  "or nlopt:AUGLAG with --local LN_SBPLX when the problem has requirements or with --pareto)");
  cmd->add_option("--max-evals", a->max_evals, "evaluation budget (NLopt) / iterations (Ceres)")
      ->check(integer_in(1, 2147483647));
  cmd->add_option("--time-limit", a->time_limit, "wall-time limit (s)")->check(finite_above(0));
  cmd->add_option("--seed", a->seed, "seed of NLopt's stochastic algorithms (0 .. 2^63 - 1)")
      ->check(integer_in(0, 9223372036854775807LL));
  cmd->add_option("--threads", a->threads, "threads for scenario rollouts (0: all cores; at most 4 x the cores)")
      ->check(thread_range());
  cmd->add_option("--out", a->out, "write the tuned problem file here (atomically)");
  cmd->add_option("--json", a->json, "write the history (evaluation, cost, parameters) as JSON");
  cmd->add_flag("--quiet", a->quiet, "no progress lines on stderr");
  cmd->add_option("--multistart", a->multistart,
                  "starts: the problem's gains, then N - 1 seeded points of the box; the best (feasible) result is kept")
      ->check(integer_in(1, 1000));
  cmd->add_option("--local", a->local,
                  "the local algorithm of nlopt:AUGLAG (default LN_SBPLX) and nlopt:G_MLSL* (default LN_BOBYQA)");
  cmd->add_option("--pareto", a->pareto,
                  "GOAL_A,GOAL_B: the trade-off between two cost terms (position, attitude, effort, settling, terminal, "
                  "actuator, lyapunov) under the requirements; with --out DIR writes pareto.csv, pareto.gp/png and a "
                  "problem file per point");
  cmd->add_option("--points", a->points, "points of the --pareto sweep (ends included)")->check(integer_in(2, 100));
  c.add(cmd, [a] { return run(*a); });
}

}  // namespace ftstune
