// ftstune verify: Lyapunov increments per component, decrease rates and convergence for
// each scheme, (Δt, T), plant (LGVI, CVODE sampled-data) and coupling, with verdicts.
#include <iostream>
#include <memory>

#include "cli/command.hpp"
#include "cli/format.hpp"
#include "cli/output.hpp"
#include "cli/outputs.hpp"
#include "cli/results.hpp"
#include "cli/table.hpp"
#include "verify/study.hpp"

namespace ftstune {
namespace {

struct VerifyArgs {
  ProblemArgs problem;
  std::string json;
  bool cvode = true;  // include the CVODE sampled-data plant
  bool quiet = false;
};

int run(const VerifyArgs& a) {
  Outputs out("verify");
  const ProblemFile pf = load_problem_file(a.problem);
  out.file(a.json);
  const std::vector<StudyRollout> study = run_study(pf.problem, true);
  const std::vector<StudyVerification> verified = verify_study(study, a.cvode, a.quiet);
  const TextTable table({Column::left_aligned("scheme", 10), Column::left_aligned("plant", 6),
                         Column::left_aligned("coupling", 14), Column::right_aligned("dt", 5),
                         Column::right_aligned("T", 5), Column::left_aligned("status", 12),
                         Column::right_aligned("dV_max", 10), Column::right_aligned("at_k", 6),
                         Column::right_aligned("pos", 6), Column::right_aligned("signif", 6),
                         Column::right_aligned("alpha", 6), Column::right_aligned("gamma_min", 9),
                         Column::right_aligned("settle", 7), Column::right_aligned("|b_err|_T", 9),
                         Column::right_aligned("att_T", 9), Column::left_aligned("stall", 0)});
  std::cout << table.header();
  std::vector<std::string> verdicts;
  for (const StudyVerification& vr : verified) {
    const RunVerification& v = vr.verify;
    const RolloutResult& res = vr.res;
    const auto& t = v.components[0];
    std::cout << table.row(
        {to_string(v.scheme), vr.plant, to_string(v.coupling), gen(v.dt), gen(v.tf),
         status_cell(res), sci(t.inc.dV_max, 2),
         std::to_string(t.inc.argmax_step), std::to_string(t.inc.positive), std::to_string(t.inc.significant),
         t.rate.available ? fixed(t.rate.alpha, 2) : "-", t.rate.available ? sci(t.rate.gamma_min, 1) : "-",
         v.convergence.settle_step_position ? std::to_string(*v.convergence.settle_step_position) : "-",
         sci(v.convergence.final_position_error, 1), sci(v.convergence.final_attitude_error, 1),
         v.convergence.stalled ? "yes" : "no"});
    verdicts.push_back("  " + std::string(to_string(v.scheme)) + "/" + vr.plant + "/" + to_string(v.coupling) +
                       " dt=" + gen(v.dt) + ": " + v.verdict);
  }
  std::cout << "\nVerdicts (V = V_pos (35) + V_att (66), eq 97; 'significant' = above " << kRoundingFactor
            << " eps max(|V_k|, |V_k+1|); alpha, gamma_min: fitted V_{k+1} - V_k <= -gamma V_k^alpha, Lemma 3.1):\n";
  for (const auto& v : verdicts) std::cout << v << "\n";
  std::cout << "These are the worst cases found along these rollouts, not proofs.\n";
  if (!a.json.empty()) out.stage(a.json, json_text(verify_json(verified), pf.problem));
  out.commit();
  if (!a.json.empty()) std::cout << "wrote " << a.json << "\n";
  return 0;
}

}  // namespace

void add_verify(CLI::App& app, Commands& c) {
  auto a = std::make_shared<VerifyArgs>();
  auto* cmd = app.add_subcommand(
      "verify", "Lyapunov increments, decrease rates and convergence for each scheme, (dt, T), plant and coupling");
  add_problem_options(cmd, a->problem, false);
  cmd->add_option("--json", a->json, "write the runs as JSON");
  cmd->add_flag("!--no-cvode", a->cvode, "skip the CVODE sampled-data plant");
  cmd->add_flag("--quiet", a->quiet, "no progress lines on stderr");
  c.add(cmd, [a] { return run(*a); });
}

}  // namespace ftstune
