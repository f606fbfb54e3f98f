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

struct VerifyArgs : VerifyRequest {
  ProblemArgs problem;
  std::string json;
  bool cvode = true;  // include the CVODE sampled-data plant
  bool quiet = false;
};

int run(const VerifyArgs& a) {
  Outputs out("verify");
  const ProblemFile pf = load_problem_file(a.problem);
  out.file(a.json);
  const AttitudeSampling sampling = attitude_sampling(a);
  const std::vector<StudyRollout> study = run_study(pf.problem, true);
  const std::vector<StudyVerification> verified = verify_study(study, a.cvode, a.quiet, &sampling);
  const TextTable table({Column::left_aligned("scheme", 10), Column::left_aligned("plant", 6),
                         Column::left_aligned("coupling", 14), Column::right_aligned("dt", 5),
                         Column::right_aligned("T", 5), Column::left_aligned("status", 12),
                         Column::right_aligned("dV_max", 10), Column::right_aligned("at_k", 6),
                         Column::right_aligned("pos", 6), Column::right_aligned("signif", 6),
                         Column::right_aligned("floor_max", 9), Column::right_aligned("Thm4.2", 6),
                         Column::right_aligned("Thm5.3", 6), Column::right_aligned("Table1", 6),
                         Column::right_aligned("settle", 7), Column::right_aligned("|b_err|_T", 9),
                         Column::right_aligned("att_T", 9), Column::left_aligned("stall", 0)});
  std::cout << table.header();
  std::vector<std::string> verdicts, lemma_lines, basin_lines;
  const auto claim_cell = [](const Claim& c) {
    return c.undetermined ? "undet." : c.holds ? (*c.holds ? "holds" : "FAILS") : "-";
  };
  bool undetermined = false;
  for (const StudyVerification& vr : verified) {
    const RunVerification& v = vr.verify;
    const RolloutResult& res = vr.res;
    const auto& t = v.components[0];
    std::cout << table.row(
        {to_string(v.scheme), vr.plant, to_string(v.coupling), gen(v.dt), gen(v.tf),
         status_cell(res), t.inc.determined() ? sci(t.inc.dV_max, 2) : "undet.",
         std::to_string(t.inc.argmax_step), std::to_string(t.inc.positive), std::to_string(t.inc.significant),
         sci(t.inc.noise_floor_max, 1), claim_cell(v.claims[0]), claim_cell(v.claims[1]), claim_cell(v.claims[2]),
         v.convergence.settle_step_position ? std::to_string(*v.convergence.settle_step_position) : "-",
         sci(v.convergence.final_position_error, 1), sci(v.convergence.final_attitude_error, 1),
         v.convergence.stalled ? "yes" : "no"});
    const std::string name = "  " + std::string(to_string(v.scheme)) + "/" + vr.plant + "/" + to_string(v.coupling) +
                             " dt=" + gen(v.dt);
    verdicts.push_back(name + ": " + v.verdict);
    for (const Claim& c : v.claims) {
      verdicts.push_back("    " + c.claim + " (" + c.function + "): " +
                         (c.undetermined ? "UNDETERMINED" : c.holds ? (*c.holds ? "holds" : "FAILS") : "does not apply") +
                         " -- " + c.evidence);
      undetermined = undetermined || c.undetermined;
    }
    std::string lem = name + ":";
    for (const auto& c : v.components) {
      const LemmaCheck& l = c.lemma;
      lem += " " + c.name.substr(0, c.name.find(' ')) + " " +
             (l.available ? sci(l.gamma_min, 1) + (l.holds ? "" : "!") : std::string("-"));
      if (c.fitted.available)
        lem += " [" + fixed(c.fitted.alpha, 2) + (c.fitted.alpha_in_unit_interval() ? "]" : " OUT]");
    }
    lemma_lines.push_back(lem);
    if (vr.basin) {
      const AttitudeBasin& b = *vr.basin;
      std::string line = name + ": into N " + std::to_string(b.into_N) + " of " + std::to_string(b.count) + "; reached";
      for (int i = 0; i < 4; ++i) line += " " + critical_point_name(i) + " " + std::to_string(b.reached[i]);
      line += ", none " + std::to_string(b.none) + ", failed " + std::to_string(b.failed);
      if (!b.first_failure.empty()) line += " (first: " + b.first_failure + ")";
      basin_lines.push_back(line);
    }
  }
  std::cout << "\nLemma 3.1 per component: gamma_min of V_k+1 - V_k <= -gamma_k V_k^alpha with alpha = 1/p (the theory's), "
               "over the steps whose increment is above the noise floor ('!': violated or not testable); "
               "[fitted alpha], OUT when outside (0, 1):\n";
  for (const auto& l : lemma_lines) std::cout << l << "\n";
  if (!basin_lines.empty()) {
    std::cout << "\nConvergence over SO(3) (Remark 5.1, Corollary 6.1): " << sampling.count
              << " Haar-uniform initial attitudes (seed " << sampling.seed
              << "), the rest of the initial state as the problem's; 'into N' = in N around I (|s_K| <= " << sampling.s_max
              << ", |psi| <= " << sampling.psi_max << ") from " << sampling.enter_by * 100
              << "% of T on; 'reached' = final attitude error to that critical point < " << sampling.theta_reached
              << " rad:\n";
    for (const auto& l : basin_lines) std::cout << l << "\n";
  }
  std::cout << "\nVerdicts and the paper's claims (V = V_pos (35) + V_att (66), eq 97; 'significant' = above the noise "
               "floor nu_k + nu_k+1, the precision V can be computed to at those steps, docs/verification.md):\n";
  for (const auto& v : verdicts) std::cout << v << "\n";
  std::cout << "These are the worst cases found along these rollouts, not proofs.\n";
  if (!a.json.empty()) out.stage(a.json, json_text(verify_json(verified, sampling), pf.problem));
  out.commit();
  if (!a.json.empty()) std::cout << "wrote " << a.json << "\n";
  if (undetermined) {
    std::cerr << "ftstune: undetermined: a claim was read from a non-finite V or noise floor (see the verdicts)\n";
    return 1;
  }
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
  cmd->add_option("--attitudes", a->attitudes,
                  "Haar-uniform initial attitudes per LGVI case for the convergence over SO(3) (0: none)")
      ->check(integer_in(0, 100000));
  cmd->add_option("--seed", a->seed, "seed of the initial attitudes (0 .. 2^63 - 1)")
      ->check(integer_in(0, 9223372036854775807LL));
  cmd->add_option("--s-max", a->s_max, "s_max of N (81) for the convergence over SO(3)")->check(finite_above(0));
  cmd->add_option("--psi-max", a->psi_max, "Psi_max of N (81), < 1")->check(finite_number());
  cmd->add_option("--threads", a->threads, "threads (0: all cores; at most 4 x the cores)")->check(thread_range());
  c.add(cmd, [a] { return run(*a); });
}

}  // namespace ftstune
