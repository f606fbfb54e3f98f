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
  nlohmann::json rows = nlohmann::json::array();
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
  for (Scheme scheme : {Scheme::discrete, Scheme::continuous}) {
    for (const TimeGrid& c : base.scenario.study) {
      throw_if_interrupted("gap");
      const Problem pb = base.on_grid(c);
      RolloutWorkspace<double> wl, wc;
      wl.prepare(pb);
      wc.prepare(pb);
      const RolloutResult rl = rollout(pb, scheme, wl);
      CvodeStats st;
      const auto t0 = std::chrono::steady_clock::now();
      const RolloutResult rc = rollout_cvode(pb, scheme, CvodeMode::sampled, wc, st);
      const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (rc.status == StatusCode::solver_failed) ++failures;
      const RunSummary sl = summarize(pb, scheme, rl, wl), sc = summarize(pb, scheme, rc, wc, 1e-3, StateSource::integrated);
      const TrajectoryDifference diff = compare_trajectories(wl, rl.rows, wc, rc.rows);
      std::cout << t.row({to_string(scheme), gen(c.dt), gen(c.tf), status_cell(sl.result), sci(sl.final_position_error, 2),
                          sci(sl.final_attitude_error, 2), sci(sl.total.dV_max, 3), status_cell(sc.result),
                          sci(sc.final_position_error, 2), sci(sc.final_attitude_error, 2), sci(sc.total.dV_max, 3),
                          sci(diff.position, 2), sci(diff.attitude, 2), sci(diff.angular_velocity, 2),
                          std::to_string(st.steps), std::to_string(st.rhs_evals)});
      if (!a.quiet) std::fprintf(stderr, "  [%s dt=%g: CVODE %.3f s]\n", to_string(scheme), c.dt, secs);
      nlohmann::json lg = run_json(sl), cv = run_json(sc);
      cv["solver"] = cvode_stats_json(st, pb.cvode, CvodeMode::sampled);
      rows.push_back({{"scheme", to_string(scheme)},
                      {"coupling", to_string(pb.options.coupling)},
                      {"dt", c.dt},
                      {"tf", c.tf},
                      {"lgvi", lg},
                      {"cvode", cv},
                      {"max_position_difference", diff.position},
                      {"max_attitude_difference", diff.attitude},
                      {"max_angular_velocity_difference", diff.angular_velocity},
                      {"compared_rows", diff.rows}});
    }
  }
  std::cout << "max|db| (m), max|dR| (rad, |log(R_lgvi^T R_cvode)|), max|dW| (rad/s): largest differences between "
               "the LGVI model and the CVODE plant over the rows both runs reached.\n";
  if (!a.json.empty()) out.stage(a.json, json_text({{"runs", rows}}, base));
  out.commit();
  if (!a.json.empty()) std::cout << "wrote " << a.json << "\n";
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
