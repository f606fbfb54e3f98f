// ftstune gap: the discretisation gap, each scheme on the LGVI model and on the CVODE
// plant (sampled-data), per (Δt, T) of the study.
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>

#include "cli/command.hpp"
#include "cli/format.hpp"
#include "cli/output.hpp"
#include "cli/outputs.hpp"
#include "cli/results.hpp"
#include "cli/table.hpp"
#include "src/cvode_plant.hpp"
#include "src/interrupt.hpp"
#include "src/rollout.hpp"
#include "src/run_summary.hpp"
#include "verify/analysis.hpp"

namespace ftstune {
namespace {

struct GapArgs {
  ProblemArgs problem;
  std::string json;
  bool quiet = false;
};

int run(const GapArgs& a) {
  Outputs out("gap");
  const ProblemFile pf = load_problem_file(a.problem);
  out.file(a.json);
  const Problem& base = pf.problem;
  const TextTable t({Column::left_aligned("scheme", 10), Column::right_aligned("dt", 5), Column::right_aligned("T", 5),
                     Column::sep("|"), Column::left_aligned("LGVI", 9), Column::right_aligned("|b_err|_T", 10),
                     Column::right_aligned("att_T", 10), Column::right_aligned("dV_max", 11), Column::sep("|"),
                     Column::left_aligned("CVODE", 9), Column::right_aligned("|b_err|_T", 10),
                     Column::right_aligned("att_T", 10), Column::right_aligned("dV_max", 11), Column::sep("|"),
                     Column::right_aligned("max|db|", 10), Column::right_aligned("max|dR|", 10),
                     Column::right_aligned("max|dW|", 10), Column::sep("|"), Column::right_aligned("steps", 8),
                     Column::right_aligned("rhs", 9)});
  std::cout << t.header();
  int failures = 0;
  std::string undetermined;  // the runs whose dV_max was read from a non-finite V or floor
  const auto dV = [](const RunSummary& s) { return s.total.determined() ? sci(s.total.dV_max, 3) : "undet."; };
  const nlohmann::json rows = run_gap(
      base,
      [&](const GapRow& g) {
        const RunSummary &sl = g.lgvi, &sc = g.cvode;
        for (const RunSummary* s : {&sl, &sc})
          if (s->result.ok() && !s->total.determined())
            undetermined += std::string(undetermined.empty() ? "" : "; ") + to_string(g.scheme) + " dt=" +
                            gen(g.grid.dt) + (s == &sl ? " (LGVI): " : " (CVODE): ") + s->total.why_undetermined();
        std::cout << t.row({to_string(g.scheme), gen(g.grid.dt), gen(g.grid.tf), status_cell(sl.result),
                            sci(sl.final_position_error, 2), sci(sl.final_attitude_error, 2), dV(sl),
                            status_cell(sc.result), sci(sc.final_position_error, 2), sci(sc.final_attitude_error, 2),
                            dV(sc), sci(g.diff.position, 2), sci(g.diff.attitude, 2),
                            sci(g.diff.angular_velocity, 2), std::to_string(g.stats.steps),
                            std::to_string(g.stats.rhs_evals)});
        if (!a.quiet) std::fprintf(stderr, "  [%s dt=%g: CVODE %.3f s]\n", to_string(g.scheme), g.grid.dt, g.cvode_seconds);
      },
      failures);
  std::cout << "max|db| (m), max|dR| (rad, |log(R_lgvi^T R_cvode)|), max|dW| (rad/s): largest differences between "
               "the LGVI model and the CVODE plant over the rows both runs reached.\n";
  if (!a.json.empty()) out.stage(a.json, json_text({{"runs", rows}}, base));
  out.commit();
  if (!a.json.empty()) std::cout << "wrote " << a.json << "\n";
  if (!undetermined.empty()) {
    std::cerr << "ftstune: undetermined: " << shorten(undetermined, 400) << "\n";
    return 1;
  }
  return failures ? 1 : 0;
}

}  // namespace

void add_gap(CLI::App& app, Commands& c) {
  auto a = std::make_shared<GapArgs>();
  auto* cmd = app.add_subcommand(
      "gap", "the discretisation gap: each scheme on the LGVI model and on the CVODE plant (sampled-data), per (dt, T)");
  add_problem_options(cmd, a->problem, false);
  cmd->add_option("--json", a->json, "write the table as JSON");
  cmd->add_flag("--quiet", a->quiet, "no progress lines on stderr");
  c.add(cmd, [a] { return run(*a); });
}

}  // namespace ftstune
