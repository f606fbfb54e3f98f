// ftstune tolerance: the disturbance bound of eq (82) against the tolerance the closed loop shows.
#include <algorithm>
#include <iostream>
#include <memory>

#include "cli/command.hpp"
#include "cli/format.hpp"
#include "cli/output.hpp"
#include "cli/outputs.hpp"
#include "cli/results.hpp"
#include "cli/table.hpp"
#include "ftstune_version.hpp"
#include "src/thread_pool.hpp"
#include "verify/tolerance.hpp"

namespace ftstune {
namespace {

struct ToleranceArgs : ToleranceRequest {
  ProblemArgs problem;
  std::string json;
};

int run(const ToleranceArgs& a) {
  Outputs out("tolerance");
  const ProblemFile pf = load_problem_file(a.problem);
  out.file(a.json);
  const Problem& pb = pf.problem;
  const ToleranceSettings s = tolerance_settings(a);
  ToleranceResult r;
  try {
    r = measure_tolerance(pb, s);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  const NeighbourhoodCheck& n = r.neighbourhood;
  std::cout << "ftstune " FTSTUNE_VERSION " tolerance " << pb.source << " (discrete scheme, kl = " << pb.discrete.kl
            << ", dt = " << pb.scenario.dt << ", p = " << pb.discrete.p << ")\n"
            << "N (81): |s_K| <= " << s.s_max << ", |psi| <= " << s.psi_max << " (Psi_max < 1: yes)\n"
            << "  rays from I leaving {|s_K| <= s_max} before theta = pi: " << n.exits_before_pi << " of " << n.directions
            << (n.well_defined() ? " (a neighbourhood of I alone: well defined)"
                                 : " (it reaches another critical point: NOT well defined)")
            << "\n  rays staying inside S (58) until then: " << n.stay_in_S << " of " << n.directions
            << (n.inside_S() ? "" : " (N is not inside S x R^3 as Corollary 6.1 assumes)") << "\n"
            << "bound (82): |uD| <= " << sci(r.bound.bound_impulse) << " N m s (torque impulse), i.e. |tau_D| <= "
            << sci(r.bound.bound_torque) << " N m\n"
            << "undisturbed closed loop enters N by " << s.enter_by * 100 << "% of T and stays: "
            << (r.undisturbed_enters ? "yes" : "NO") << "\n\n";
  const TextTable t({Column::left_aligned("class", 11), Column::right_aligned("cases", 6),
                     Column::right_aligned("empirical |tau|", 16), Column::right_aligned("ratio", 12),
                     Column::left_aligned("", 0), Column::left_aligned("worst case", 0)});
  std::cout << t.header();
  for (const auto& c : r.classes) {
    const double ratio = c.empirical_torque / r.bound.bound_torque;
    std::cout << t.row({c.name, std::to_string(c.cases), sci(c.empirical_torque, 3), sci(ratio, 2), "", c.worst});
  }
  std::cout << "\nratio = empirical / bound: > 1 the bound is conservative by that factor; < 1 the bound (82) is violated "
               "(a disturbance below it kept the errors out of N).\n";
  if (!a.json.empty()) out.stage(a.json, json_text(tolerance_json(r, s), pb));
  out.commit();
  if (!a.json.empty()) std::cout << "wrote " << a.json << "\n";
  return 0;
}

}  // namespace

void add_tolerance(CLI::App& app, Commands& c) {
  auto a = std::make_shared<ToleranceArgs>();
  auto* cmd = app.add_subcommand("tolerance", "the disturbance bound of eq (82) against the tolerance the closed loop shows");
  add_problem_options(cmd, a->problem, false);
  cmd->add_option("--s-max", a->s_max, "s_max of the neighbourhood N (81)")->required()->check(finite_number());
  cmd->add_option("--psi-max", a->psi_max, "Psi_max of N (81), < 1")->required()->check(finite_number());
  cmd->add_option("--random-runs", a->random_runs, "Monte Carlo runs (seeds seed, seed+1, ...)")
      ->check(integer_in(1, 1000000));
  cmd->add_option("--seed", a->seed, "first seed of the random disturbances (0 .. 2^63 - 1)")
      ->check(integer_in(0, 9223372036854775807LL));
  cmd->add_option("--threads", a->threads, "threads (0: all cores; at most 4 x the cores)")->check(thread_range());
  cmd->add_option("--json", a->json, "write the result as JSON");
  c.add(cmd, [a] { return run(*a); });
}

}  // namespace ftstune
