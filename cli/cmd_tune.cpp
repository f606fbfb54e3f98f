// ftstune tune: tune the gains of the problem's [tune] section with NLopt or Ceres; print
// the parameters, the cost terms and each scenario before and after; write the tuned
// problem (atomically, with a [meta] record) and the history.
#include <algorithm>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include "cli/command.hpp"
#include "cli/format.hpp"
#include "cli/output.hpp"
#include "cli/outputs.hpp"
#include "cli/table.hpp"
#include "ftstune_version.hpp"
#include "src/rollout.hpp"
#include "src/run_summary.hpp"
#include "src/thread_pool.hpp"
#include "tuning/params.hpp"
#include "tuning/tuner.hpp"

namespace ftstune {
namespace {

struct TuneArgs {
  ProblemArgs problem;
  std::string optimizer = "nlopt:LN_SBPLX";
  long max_evals = 2000;
  double time_limit = 300;
  std::int64_t seed = 1;
  int threads = 0;  // 0: hardware concurrency
  std::string out, json;
  bool quiet = false;
};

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

int run(const TuneArgs& a) {
  Outputs out("tune");
  const ProblemFile pf = load_problem_file(a.problem);
  out.file(a.json);
  out.file(a.out);
  const Problem& pb = pf.problem;
  if (!pf.tune) throw UsageError(pb.source + ": no [tune] section: nothing to tune");
  const TuneSpec& spec = *pf.tune;
  TuneSettings ts;
  ts.optimizer = a.optimizer;
  ts.threads = thread_count(a.threads);
  ts.opt.max_evals = a.max_evals;
  ts.opt.time_limit = a.time_limit;
  ts.opt.seed = static_cast<std::uint64_t>(a.seed);
  if (!a.quiet)
    ts.opt.progress = [](long evals, double best, double secs) {
      std::fprintf(stderr, "[tune] %6ld evaluations  best cost %.6e  %.1f s\n", evals, best, secs);
    };
  TuneResult r;
  try {
    r = run_tune(pb, spec, ts);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  std::cout << "ftstune " FTSTUNE_VERSION " tune " << pb.source << " (" << to_string(spec.scheme) << " scheme, "
            << r.before_scenarios.size() << " scenario" << (r.before_scenarios.size() > 1 ? "s" : "") << ", "
            << (spec.worst_case ? "worst case" : "mean") << ")\n"
            << "optimizer " << a.optimizer << ": " << r.opt.termination << " (" << r.opt.status.message() << "), "
            << r.opt.evaluations << " evaluations, " << fixed(r.opt.seconds, 2) << " s, seed " << a.seed << "\n\n";
  const TextTable params({Column::left_aligned("parameter", 20), Column::right_aligned("initial", 14),
                          Column::right_aligned("final", 14)});
  std::cout << params.header();
  for (size_t i = 0; i < spec.parameters.size(); ++i) {
    const TuneParameter& p = spec.parameters[i];
    std::cout << params.row({p.name, gen(parameter_value(p, r.u0[i])), gen(parameter_value(p, r.u[i]))});
  }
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
  if (!a.out.empty()) {
    ProblemFile tuned = pf;
    tuned.problem = r.tuned;
    tuned.tune = r.tuned_spec;
    std::ostringstream meta;
    meta << "\n[meta]\ntuned_from = \"" << pb.source << "\"\noptimizer = \"" << a.optimizer
         << "\"\nmax_evals = " << a.max_evals << "\ntime_limit = " << a.time_limit << "\nseed = " << a.seed
         << "\nevaluations = " << r.opt.evaluations << "\nstatus = \"" << r.opt.termination << "\"\nfinal_cost = "
         << std::setprecision(17) << r.after.total << "\ninitial_cost = " << r.before.total
         << "\nftstune_version = \"" FTSTUNE_VERSION "\"\n";
    out.stage(a.out, problem_file_toml(tuned, {"Tuned by ftstune " FTSTUNE_VERSION " tune " + pb.source,
                                               "optimizer " + a.optimizer + ", seed " + std::to_string(a.seed)}) +
                         meta.str());
  }
  if (!a.json.empty()) {
    nlohmann::json h = nlohmann::json::array();
    for (const auto& e : r.opt.history) {
      nlohmann::json params_j = nlohmann::json::object();
      for (size_t i = 0; i < e.x.size() && i < spec.parameters.size(); ++i)
        params_j[spec.parameters[i].name] = parameter_value(spec.parameters[i], e.x[i]);
      h.push_back({{"evaluation", e.evaluation}, {"cost", e.cost}, {"parameters", params_j}});
    }
    out.stage(a.json, json_text({{"optimizer", a.optimizer}, {"seed", a.seed}, {"status", r.opt.termination},
                                 {"evaluations", r.opt.evaluations}, {"initial_cost", r.before.total},
                                 {"final_cost", r.after.total}, {"history", h}},
                                pb, &spec));
  }
  out.commit();
  for (const std::string& f : {a.out, a.json})
    if (!f.empty()) std::cout << "\nwrote " << f << "\n";
  return r.opt.usable() ? 0 : 1;
}

}  // namespace

void add_tune(CLI::App& app, Commands& c) {
  auto a = std::make_shared<TuneArgs>();
  auto* cmd = app.add_subcommand("tune", "tune the gains of the problem's [tune] section with NLopt or Ceres");
  add_problem_options(cmd, a->problem, false);
  cmd->add_option("--optimizer", a->optimizer,
                  "nlopt:NAME (e.g. nlopt:LN_BOBYQA, nlopt:GN_CRS2_LM, nlopt:G_MLSL_LDS) | ceres | ceres:numeric");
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
  c.add(cmd, [a] { return run(*a); });
}

}  // namespace ftstune
